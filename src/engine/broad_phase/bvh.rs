//! Broad phase through Parry's `Bvh` (SAH binned build, dual-tree self traversal).
use super::{fill_aabbs, within_skin, BroadPhase};
use crate::Vec3;
use parry3d_f64::bounding_volume::Aabb;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy, BvhWorkspace};
use rayon::prelude::*;

/// Parry's bounding-volume hierarchy over the inflated particle spheres.
#[derive(Default)]
pub struct ParryBvh {
    bvh: Option<Bvh>,
    workspace: BvhWorkspace,
    aabbs: Vec<Aabb>,
}

impl BroadPhase for ParryBvh {
    fn name(&self) -> &'static str {
        "parry"
    }

    fn build(&mut self, pos: &[Vec3], radius: &[f64], skin: f64) {
        fill_aabbs(&mut self.aabbs, pos, radius, skin);
        self.bvh = Some(Bvh::from_leaves(BvhBuildStrategy::Binned, &self.aabbs));
    }

    fn pairs(&mut self, pos: &[Vec3], radius: &[f64], skin: f64, out: &mut Vec<(u32, u32)>) {
        out.clear();
        let Some(bvh) = &self.bvh else { return };
        let raw = if rayon::current_num_threads() > 1 {
            bvh.traverse_bvtt_single_tree_parallel::<false>()
        } else {
            let mut v = Vec::new();
            bvh.traverse_bvtt_single_tree::<false>(&mut self.workspace, &mut |a, b| v.push((a, b)));
            v
        };
        let mut kept: Vec<(u32, u32)> = raw
            .into_par_iter()
            .map(|(a, b)| (a.min(b), a.max(b)))
            .filter(|&(a, b)| within_skin(pos, radius, skin, a as usize, b as usize))
            .collect();
        kept.par_sort_unstable();
        *out = kept;
    }

    fn query_aabb(&self, aabb: &Aabb, out: &mut Vec<u32>) {
        out.clear();
        if let Some(bvh) = &self.bvh {
            out.extend(bvh.intersect_aabb(aabb));
            out.sort_unstable();
        }
    }
}

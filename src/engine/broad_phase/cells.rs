//! Hand-written broad phase: a uniform grid of cells at least one interaction range wide.
use super::{fill_aabbs, within_skin, BroadPhase};
use crate::Vec3;
use parry3d_f64::bounding_volume::{Aabb, BoundingVolume};
use rayon::prelude::*;

/// Uniform cell list. Particles are sorted by cell; each cell is tested against itself and
/// its 13 forward neighbours, so every pair is seen once.
#[derive(Default)]
pub struct CellList {
    origin: Vec3,
    cell: f64,
    dims: [usize; 3],
    /// `start[c]..start[c+1]` indexes `sorted` for cell c.
    start: Vec<u32>,
    /// Particle ids ordered by cell, ascending within a cell.
    sorted: Vec<u32>,
    /// Inflated AABBs by particle id (for AABB queries).
    aabbs: Vec<Aabb>,
}

impl CellList {
    fn coord(&self, p: &Vec3) -> [usize; 3] {
        let f =
            |x: f64, o: f64, n: usize| (((x - o) / self.cell).floor().max(0.0) as usize).min(n - 1);
        [
            f(p.x, self.origin.x, self.dims[0]),
            f(p.y, self.origin.y, self.dims[1]),
            f(p.z, self.origin.z, self.dims[2]),
        ]
    }
    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }
}

impl BroadPhase for CellList {
    fn name(&self) -> &'static str {
        "cells"
    }

    fn build(&mut self, pos: &[Vec3], radius: &[f64], skin: f64) {
        fill_aabbs(&mut self.aabbs, pos, radius, skin);
        if pos.is_empty() {
            self.dims = [1, 1, 1];
            self.start = vec![0, 0];
            self.sorted.clear();
            return;
        }
        let rmax = radius.iter().copied().fold(0.0, f64::max);
        self.cell = (2.0 * rmax + skin).max(1e-12);
        let mut lo = pos[0];
        let mut hi = pos[0];
        for p in pos {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        self.origin = lo;
        let n = |a: f64, b: f64| (((b - a) / self.cell).floor() as usize + 1).clamp(1, 1 << 10);
        self.dims = [n(lo.x, hi.x), n(lo.y, hi.y), n(lo.z, hi.z)];
        let ncell = self.dims.iter().product::<usize>();
        let cell_of: Vec<u32> = pos
            .iter()
            .map(|p| self.index(self.coord(p)) as u32)
            .collect();
        let mut count = vec![0u32; ncell + 1];
        for &c in &cell_of {
            count[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            count[c + 1] += count[c];
        }
        self.start = count.clone();
        self.sorted = vec![0; pos.len()];
        let mut fill = count;
        for (i, &c) in cell_of.iter().enumerate() {
            self.sorted[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
    }

    fn pairs(&mut self, pos: &[Vec3], radius: &[f64], skin: f64, out: &mut Vec<(u32, u32)>) {
        out.clear();
        if pos.is_empty() {
            return;
        }
        let [nx, ny, nz] = self.dims;
        // forward half of the 26 neighbours plus the cell itself
        let mut offsets = Vec::with_capacity(13);
        for dz in -1i64..=1 {
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    if (dz, dy, dx) > (0, 0, 0) {
                        offsets.push((dx, dy, dz));
                    }
                }
            }
        }
        let this = &*self;
        let mut found: Vec<(u32, u32)> = (0..nx * ny * nz)
            .into_par_iter()
            .with_min_len(64)
            .flat_map_iter(|c| {
                let (x, y, z) = (c % nx, (c / nx) % ny, c / (nx * ny));
                let own = &this.sorted[this.start[c] as usize..this.start[c + 1] as usize];
                let mut local = Vec::new();
                for (k, &a) in own.iter().enumerate() {
                    for &b in &own[k + 1..] {
                        if within_skin(pos, radius, skin, a as usize, b as usize) {
                            local.push((a.min(b), a.max(b)));
                        }
                    }
                }
                for &(dx, dy, dz) in &offsets {
                    let (xx, yy, zz) = (x as i64 + dx, y as i64 + dy, z as i64 + dz);
                    if xx < 0
                        || yy < 0
                        || zz < 0
                        || xx >= nx as i64
                        || yy >= ny as i64
                        || zz >= nz as i64
                    {
                        continue;
                    }
                    let o = this.index([xx as usize, yy as usize, zz as usize]);
                    let other = &this.sorted[this.start[o] as usize..this.start[o + 1] as usize];
                    for &a in own {
                        for &b in other {
                            if within_skin(pos, radius, skin, a as usize, b as usize) {
                                local.push((a.min(b), a.max(b)));
                            }
                        }
                    }
                }
                local
            })
            .collect();
        found.par_sort_unstable();
        *out = found;
    }

    fn query_aabb(&self, aabb: &Aabb, out: &mut Vec<u32>) {
        out.clear();
        if self.sorted.is_empty() {
            return;
        }
        let lo = Vec3::new(aabb.mins.x, aabb.mins.y, aabb.mins.z)
            .sup(&(self.origin - Vec3::repeat(self.cell)));
        let hi_lim = self.origin
            + Vec3::new(
                self.dims[0] as f64,
                self.dims[1] as f64,
                self.dims[2] as f64,
            ) * self.cell
            + Vec3::repeat(self.cell);
        let hi = Vec3::new(aabb.maxs.x, aabb.maxs.y, aabb.maxs.z).inf(&hi_lim);
        if lo.x > hi.x || lo.y > hi.y || lo.z > hi.z {
            return;
        }
        // an inflated sphere reaches at most half a cell beyond its own cell
        let grow = Vec3::repeat(0.5 * self.cell);
        let a = self.coord(&(lo - grow));
        let b = self.coord(&(hi + grow));
        for z in a[2]..=b[2] {
            for y in a[1]..=b[1] {
                for x in a[0]..=b[0] {
                    let c = self.index([x, y, z]);
                    for &p in &self.sorted[self.start[c] as usize..self.start[c + 1] as usize] {
                        if self.aabbs[p as usize].intersects(aabb) {
                            out.push(p);
                        }
                    }
                }
            }
        }
        out.sort_unstable();
    }
}

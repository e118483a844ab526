//! Verlet neighbour lists and the contact history they carry.
//!
//! The lists hold every particle pair and particle-wall pair that can come into contact before
//! the skin is used up. They are rebuilt only when some particle has moved more than half the
//! skin (or a particle and a wall together more than the whole skin) since the last build.
//! History lives in the list slots, keyed by the ordered pair `(i, j)` (`i < j`) or
//! `(particle, wall)`: a rebuild carries it across by a merge of the two sorted lists, so a
//! contact keeps its shear spring whatever the broad phase does. The slot's last output goes
//! with it: a slot holds history only while its output says it is in contact, which lets the
//! force stage skip the history of slots that stay apart.
use super::broad_phase::BroadPhase;
use super::walls::{WallSet, SEAM_TOLERANCE};
use crate::Vec3;
use contact::History;
use parry3d_f64::bounding_volume::BoundingVolume;

/// What one sphere-wall slot exerts, as the last force stage left it: the only part of a slot
/// the gather reads, kept apart from [`SlotContact`].
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SlotForce {
    /// Force on the first body (particle i) (N).
    pub force: Vec3,
    /// Moment on the first body (N m).
    pub torque_1: Vec3,
    /// Moment on the second body (particle j; for a wall, about the wall origin) (N m).
    pub torque_2: Vec3,
}

/// What one sphere-sphere slot exerts, as the last force stage left it, for the gather of its
/// second particle: the force on the first particle (the second receives its opposite) and the
/// moment on the second. The first particle's share is summed while its slots are evaluated
/// (they lie together in the list), so only this half of a slot's output goes through memory
/// to the gather's scattered reads: 48 bytes a slot.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PairForce {
    /// Force on the first particle (N).
    pub force: Vec3,
    /// Moment on the second particle (N m).
    pub torque_2: Vec3,
}

/// How one contact slot touched at the last force stage.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SlotContact {
    /// Overlap (m); 0 when the slot is not in contact.
    pub overlap: f64,
    /// Normal force magnitude (N).
    pub normal: f64,
    /// Squared tangential force magnitude (N^2); see [`SlotContact::tangential`].
    pub tangential_sq: f64,
    /// Normal tangent stiffness (N/m).
    pub stiffness: f64,
}

impl SlotContact {
    /// Tangential force magnitude (N).
    pub fn tangential(&self) -> f64 {
        self.tangential_sq.sqrt()
    }
}

/// Verlet lists of particle pairs and particle-wall pairs.
#[derive(Default, Clone, serde::Serialize, serde::Deserialize)]
pub struct Neighbours {
    /// Skin distance (m).
    pub skin: f64,
    /// First particle of each pair slot (sorted with `j`).
    pub pi: Vec<u32>,
    /// Second particle of each pair slot (`pi < pj`).
    pub pj: Vec<u32>,
    /// Stored shear force of each pair slot (the `ft` of its [`History`]).
    pub pair_shear: Vec<Vec3>,
    /// Stored rolling moment of each pair slot (the `mr` of its [`History`]), apart from the
    /// shear force so that a model without rolling resistance never moves it through memory.
    pub pair_rolling: Vec<Vec3>,
    /// Force and second particle's moment of each pair slot.
    pub pair_force: Vec<PairForce>,
    /// Contact state of each pair slot.
    pub pair_contact: Vec<SlotContact>,
    /// `i_start[p]..i_start[p+1]`: pair slots whose first particle is p.
    pub i_start: Vec<u32>,
    /// Pair slots ordered by second particle, ascending slot within a particle.
    pub j_slots: Vec<u32>,
    /// `j_start[p]..j_start[p+1]` indexes `j_slots` for particle p.
    pub j_start: Vec<u32>,
    /// Particle of each wall slot (sorted with `ww`).
    pub wp: Vec<u32>,
    /// Wall of each wall slot.
    pub ww: Vec<u16>,
    /// History of each wall slot.
    pub wall_history: Vec<History>,
    /// Force and moments of each wall slot.
    pub wall_force: Vec<SlotForce>,
    /// Contact state of each wall slot.
    pub wall_contact: Vec<SlotContact>,
    /// `w_start[p]..w_start[p+1]`: wall slots of particle p.
    pub w_start: Vec<u32>,
    /// Whether a wall slot's particle was, at the last build, within its radius plus the skin
    /// of a wall adjacent to the slot's wall: only those slots can meet a seam before the
    /// next build, so only they test whether an adjacent wall covers their contact.
    #[serde(default)]
    pub wall_seam: Vec<bool>,
    /// Positions at the last build.
    ref_pos: Vec<Vec3>,
    /// Radii at the last build.
    ref_radius: Vec<f64>,
    /// Wall origins at the last build.
    ref_walls: Vec<Vec3>,
    /// Number of builds so far.
    pub builds: u64,
}

/// Bytes the lists hold, by what they grow with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ListBytes {
    /// Per-particle arrays (positions and radii at the last build, slot starts).
    pub per_particle: usize,
    /// Sphere-sphere slots (both particles, the j order, history, output).
    pub pairs: usize,
    /// Sphere-wall slots.
    pub walls: usize,
}

impl Neighbours {
    /// Bytes the lists hold (lengths times element sizes). The destructuring names every
    /// field, so a field added to the struct must be counted here.
    pub fn bytes(&self) -> ListBytes {
        use super::slice_bytes as b;
        let Neighbours {
            skin: _,
            pi,
            pj,
            pair_shear,
            pair_rolling,
            pair_force,
            pair_contact,
            i_start,
            j_slots,
            j_start,
            wp,
            ww,
            wall_history,
            wall_force,
            wall_contact,
            w_start,
            wall_seam,
            ref_pos,
            ref_radius,
            ref_walls,
            builds: _,
        } = self;
        ListBytes {
            per_particle: b(ref_pos) + b(ref_radius) + b(i_start) + b(j_start) + b(w_start),
            pairs: b(pi)
                + b(pj)
                + b(j_slots)
                + b(pair_shear)
                + b(pair_rolling)
                + b(pair_force)
                + b(pair_contact),
            walls: b(wp)
                + b(ww)
                + b(wall_history)
                + b(wall_force)
                + b(wall_contact)
                + b(wall_seam)
                + b(ref_walls),
        }
    }

    /// Empty lists with the given skin.
    pub fn new(skin: f64) -> Self {
        Self {
            skin,
            ..Default::default()
        }
    }

    /// Whether the lists must be rebuilt for the current positions.
    pub fn stale(&self, pos: &[Vec3], radius: &[f64], walls: &WallSet) -> bool {
        if self.ref_pos.len() != pos.len() || self.ref_walls.len() != walls.len() {
            return true;
        }
        // a growing radius uses up the skin like a displacement
        let grow = radius
            .iter()
            .zip(&self.ref_radius)
            .map(|(r, r0)| r - r0)
            .fold(0.0, f64::max);
        use rayon::prelude::*;
        let dmax2 = pos
            .par_iter()
            .zip(&self.ref_pos)
            .with_min_len(super::grain(pos.len(), pos.len(), 4096))
            .map(|(a, b)| (a - b).norm_squared())
            .reduce(|| 0.0, f64::max);
        let dmax = dmax2.sqrt();
        let wmax = walls
            .walls
            .iter()
            .zip(&self.ref_walls)
            .map(|(w, r)| (w.origin() - r).norm())
            .fold(0.0, f64::max);
        let dmax = dmax + grow;
        2.0 * dmax > self.skin || dmax + wmax > self.skin
    }

    /// Rebuild both lists, carrying history over.
    pub fn rebuild(
        &mut self,
        bp: &mut dyn BroadPhase,
        pos: &[Vec3],
        radius: &[f64],
        walls: &WallSet,
    ) {
        let n = pos.len();
        bp.build(pos, radius, self.skin);
        let mut pairs = Vec::new();
        bp.pairs(pos, radius, self.skin, &mut pairs);
        self.merge_pairs(&pairs, n);

        // particle-wall candidates: Bvh/cell query with the wall's AABB, then Parry's exact
        // contact query with the skin as prediction distance
        let mut wall_pairs: Vec<(u32, u16)> = Vec::new();
        let mut hits = Vec::new();
        for (w, wall) in walls.walls.iter().enumerate() {
            let aabb = wall.shape.compute_aabb(&wall.pose).loosened(self.skin);
            bp.query_aabb(&aabb, &mut hits);
            for &p in &hits {
                let c = pos[p as usize];
                if wall.touch(&c, radius[p as usize], self.skin).is_some() {
                    wall_pairs.push((p, w as u16));
                }
            }
        }
        wall_pairs.sort_unstable();
        self.merge_walls(&wall_pairs, n);
        self.wall_seam = wall_pairs
            .iter()
            .map(|&(p, w)| {
                let c = pos[p as usize];
                let reach = radius[p as usize] + self.skin + 2.0 * SEAM_TOLERANCE;
                walls.walls[w as usize].adjacent.iter().any(|a| {
                    let a = walls.get(*a);
                    let local = a
                        .pose
                        .inverse_transform_point(parry3d_f64::math::Vector::new(c.x, c.y, c.z));
                    a.shape.distance_to_local_point(local, true) <= reach
                })
            })
            .collect();

        self.ref_pos.clear();
        self.ref_pos.extend_from_slice(pos);
        self.ref_radius.clear();
        self.ref_radius.extend_from_slice(radius);
        self.ref_walls = walls.walls.iter().map(|w| w.origin()).collect();
        self.builds += 1;
    }

    fn merge_pairs(&mut self, pairs: &[(u32, u32)], n: usize) {
        let from = carried(|k| (self.pi[k], self.pj[k]), self.pi.len(), pairs);
        self.pi = pairs.iter().map(|p| p.0).collect();
        self.pj = pairs.iter().map(|p| p.1).collect();
        self.pair_shear = carry(&from, &self.pair_shear);
        self.pair_rolling = carry(&from, &self.pair_rolling);
        self.pair_force = carry(&from, &self.pair_force);
        self.pair_contact = carry(&from, &self.pair_contact);
        self.i_start = starts(&self.pi, n);
        // slots grouped by second particle, ascending slot index inside each group
        let mut count = vec![0u32; n + 1];
        for &j in &self.pj {
            count[j as usize + 1] += 1;
        }
        for p in 0..n {
            count[p + 1] += count[p];
        }
        self.j_start = count.clone();
        self.j_slots = vec![0; pairs.len()];
        for (s, &j) in self.pj.iter().enumerate() {
            self.j_slots[count[j as usize] as usize] = s as u32;
            count[j as usize] += 1;
        }
    }

    fn merge_walls(&mut self, pairs: &[(u32, u16)], n: usize) {
        let from = carried(|k| (self.wp[k], self.ww[k]), self.wp.len(), pairs);
        self.wp = pairs.iter().map(|p| p.0).collect();
        self.ww = pairs.iter().map(|p| p.1).collect();
        self.wall_history = carry(&from, &self.wall_history);
        self.wall_force = carry(&from, &self.wall_force);
        self.wall_contact = carry(&from, &self.wall_contact);
        self.w_start = starts(&self.wp, n);
    }

    /// Forget every stored shear force and rolling moment (used between preparation stages).
    pub fn clear_history(&mut self) {
        self.pair_shear.fill(Vec3::zeros());
        self.pair_rolling.fill(Vec3::zeros());
        self.wall_history
            .iter_mut()
            .for_each(|h| *h = History::default());
    }

    /// Force a rebuild at the next step.
    pub fn invalidate(&mut self) {
        self.ref_pos.clear();
    }
}

/// For each new slot, the old slot with the same key (both key lists sorted), or none for a
/// new pair: its history and last output go with it.
fn carried<K: Ord + Copy>(
    old_key: impl Fn(usize) -> K,
    old_len: usize,
    keys: &[K],
) -> Vec<Option<usize>> {
    let mut k = 0;
    keys.iter()
        .map(|&key| {
            while k < old_len && old_key(k) < key {
                k += 1;
            }
            (k < old_len && old_key(k) == key).then_some(k)
        })
        .collect()
}

/// One per-slot array carried into the new slots ([`carried`]); new pairs start empty.
fn carry<T: Copy + Default>(from: &[Option<usize>], old: &[T]) -> Vec<T> {
    from.iter()
        .map(|k| k.map_or_else(T::default, |k| old[k]))
        .collect()
}

/// CSR starts of a sorted key list over `n` keys.
fn starts(keys: &[u32], n: usize) -> Vec<u32> {
    let mut s = vec![0u32; n + 1];
    for &k in keys {
        s[k as usize + 1] += 1;
    }
    for p in 0..n {
        s[p + 1] += s[p];
    }
    s
}

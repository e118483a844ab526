//! Random sequential placement of spheres at a fraction of their final radius, without
//! overlap, inside the specimen region (seed protocol step 1).
use super::Grain;
use crate::error::{bail, Result};
use crate::Vec3;
use rand::{Rng, SeedableRng};
use std::collections::HashMap;

/// Where the specimen is generated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Region {
    /// Vertical cylinder about the z axis.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Bottom (m).
        z0: f64,
        /// Top (m).
        z1: f64,
    },
    /// Square box |x|, |y| <= half.
    Box {
        /// Half the side (m).
        half: f64,
        /// Bottom (m).
        z0: f64,
        /// Top (m).
        z1: f64,
    },
}

impl Region {
    /// Volume (m^3).
    pub fn volume(&self) -> f64 {
        match *self {
            Region::Cylinder { radius, z0, z1 } => {
                std::f64::consts::PI * radius * radius * (z1 - z0)
            }
            Region::Box { half, z0, z1 } => 4.0 * half * half * (z1 - z0),
        }
    }
    fn sample(&self, r: f64, rng: &mut impl Rng) -> Option<Vec3> {
        match *self {
            Region::Cylinder { radius, z0, z1 } => {
                let rr = radius - r;
                if rr <= 0.0 || z1 - z0 <= 2.0 * r {
                    return None;
                }
                loop {
                    let (x, y) = (rng.gen_range(-rr..rr), rng.gen_range(-rr..rr));
                    if x * x + y * y <= rr * rr {
                        return Some(Vec3::new(x, y, rng.gen_range(z0 + r..z1 - r)));
                    }
                }
            }
            Region::Box { half, z0, z1 } => {
                let h = half - r;
                if h <= 0.0 || z1 - z0 <= 2.0 * r {
                    return None;
                }
                Some(Vec3::new(
                    rng.gen_range(-h..h),
                    rng.gen_range(-h..h),
                    rng.gen_range(z0 + r..z1 - r),
                ))
            }
        }
    }
}

/// Positions for `grains` with radii scaled by `fraction`, placed largest first. Fails with
/// a clear message when the region cannot hold them.
pub fn place(grains: &[Grain], fraction: f64, region: Region, seed: u64) -> Result<Vec<Vec3>> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed ^ 0x5eed_91ace);
    let rmax = grains.iter().map(|g| g.radius).fold(0.0, f64::max) * fraction;
    let cell = 2.0 * rmax;
    let mut grid: HashMap<(i64, i64, i64), Vec<usize>> = HashMap::new();
    let key = |p: &Vec3| {
        (
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        )
    };
    let mut order: Vec<usize> = (0..grains.len()).collect();
    order.sort_by(|a, b| grains[*b].radius.total_cmp(&grains[*a].radius));
    let mut pos = vec![Vec3::zeros(); grains.len()];
    let mut placed = vec![false; grains.len()];
    let fill = super::solid_volume(grains) * fraction.powi(3) / region.volume();
    for &i in &order {
        let r = grains[i].radius * fraction;
        let mut ok = false;
        for _ in 0..20_000 {
            let Some(p) = region.sample(r, &mut rng) else {
                bail!(
                    "the device is too small for a sphere of radius {:.4e} m",
                    grains[i].radius
                );
            };
            let (kx, ky, kz) = key(&p);
            let mut free = true;
            'search: for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(list) = grid.get(&(kx + dx, ky + dy, kz + dz)) {
                            for &j in list {
                                let rj = grains[j].radius * fraction;
                                if (pos[j] - p).norm() < r + rj {
                                    free = false;
                                    break 'search;
                                }
                            }
                        }
                    }
                }
            }
            if free {
                pos[i] = p;
                placed[i] = true;
                grid.entry(key(&p)).or_default().push(i);
                ok = true;
                break;
            }
        }
        if !ok {
            bail!(
                "cannot place {} spheres at {:.0} % of their radius in the device: the solids would fill {:.0} % of \
                 its volume at that size (lower preparation.initial_radius_fraction or enlarge the device)",
                grains.len(),
                100.0 * fraction,
                100.0 * fill
            );
        }
    }
    Ok(pos)
}

//! Measurement spheres (seed 2.27-2.32, 4.5-4.10; SPEC section 7): what a probe inside the
//! specimen would see.
//!
//! A region is a sphere fixed in space. In it:
//! - porosity n = 1 - V_mat / V_reg, V_mat = the volume of every body inside it (bodies cut by
//!   the region boundary count with the lens they share with it) less the overlap volume of
//!   every contact whose point lies inside; e = n / (1 - n);
//! - stress sigma_ij = -(1/V_reg) sum_c f_i l_j over contacts whose point lies inside
//!   (compression positive), f the force on the first body, l its branch vector;
//! - strain rate: the least-squares velocity gradient L of the bodies with centres inside
//!   (v_p - v_mean = L (x_p - x_mean)); the strain rate is -(L + L^T)/2, compression positive;
//! - coordination Z = mean number of contacts of the bodies with centres inside;
//! - fabric Phi_ij = mean n_i n_j over the contacts inside, and the same over the strong
//!   contacts: those whose force magnitude is one standard deviation above the mean of the
//!   region's contacts (the seed's definition, 4.5).
//!
//! [`Derived`] turns a sample into the seed's figures: principal stresses, the angles of the
//! major principal axes of stress and strain rate to the vertical plane YZ, the Mohr-plane
//! angles, phi_mob, K_x, K_y and pore pressure ratios from sigma'_zz and from p'.
use crate::engine::{Neighbours, World};
use crate::Vec3;
use nalgebra::{Matrix3, SymmetricEigen};
use std::f64::consts::PI;

/// A spherical measurement region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasurementSphere {
    /// Centre (m).
    pub centre: Vec3,
    /// Radius (m).
    pub radius: f64,
}

impl MeasurementSphere {
    /// Volume (m^3).
    pub fn volume(&self) -> f64 {
        4.0 / 3.0 * PI * self.radius.powi(3)
    }
    /// Whether a point lies inside.
    pub fn contains(&self, p: &Vec3) -> bool {
        (p - self.centre).norm_squared() <= self.radius * self.radius
    }
}

/// Volume of a sphere of radius `r` whose centre lies `d` from the centre of a sphere of radius
/// `big_r` that lies inside the latter: the whole sphere, the lens of the two, or nothing.
pub fn lens_volume(big_r: f64, r: f64, d: f64) -> f64 {
    let (small, large) = if r <= big_r { (r, big_r) } else { (big_r, r) };
    if d >= big_r + r {
        return 0.0;
    }
    if d <= large - small {
        return 4.0 / 3.0 * PI * small.powi(3);
    }
    PI * (big_r + r - d).powi(2)
        * (d * d + 2.0 * d * r - 3.0 * r * r + 2.0 * d * big_r + 6.0 * r * big_r
            - 3.0 * big_r * big_r)
        / (12.0 * d)
}

/// Volume of the cap of height `h` cut from a sphere of radius `r` (a sphere-wall overlap).
pub fn cap_volume(r: f64, h: f64) -> f64 {
    let h = h.clamp(0.0, 2.0 * r);
    PI * h * h * (3.0 * r - h) / 3.0
}

/// One active contact, as the region measurements need it.
#[derive(Debug, Clone, Copy)]
pub struct Contact {
    /// First body (a particle).
    pub i: usize,
    /// Second particle, or `None` for a wall.
    pub j: Option<usize>,
    /// Contact point (m).
    pub point: Vec3,
    /// Unit normal from the first body towards the second.
    pub normal: Vec3,
    /// Branch vector from the first centre to the second centre (to the contact point for a
    /// wall) (m).
    pub branch: Vec3,
    /// Force on the first body (N).
    pub force: Vec3,
    /// Normal force magnitude (N).
    pub normal_force: f64,
    /// Volume the two bodies share (m^3).
    pub overlap_volume: f64,
}

/// Every contact of the world with a positive overlap, pairs first (list order), then walls.
pub fn contacts(world: &World, nb: &Neighbours) -> Vec<Contact> {
    let p = &world.particles;
    let mut out = Vec::new();
    for (k, (o, c)) in nb.pair_force.iter().zip(&nb.pair_contact).enumerate() {
        if c.overlap <= 0.0 {
            continue;
        }
        let (i, j) = (nb.pi[k] as usize, nb.pj[k] as usize);
        let l = p.pos[j] - p.pos[i];
        let d = l.norm();
        let n = l / d;
        out.push(Contact {
            i,
            j: Some(j),
            point: p.pos[i] + n * (p.radius[i] - 0.5 * c.overlap),
            normal: n,
            branch: l,
            force: o.force,
            normal_force: c.normal,
            overlap_volume: lens_volume(p.radius[i], p.radius[j], d),
        });
    }
    for (k, (o, c)) in nb.wall_force.iter().zip(&nb.wall_contact).enumerate() {
        if c.overlap <= 0.0 {
            continue;
        }
        let i = nb.wp[k] as usize;
        let Some(n) = world.walls.normal_towards(nb.ww[k], p.pos[i], p.radius[i]) else {
            continue;
        };
        let l = n * (p.radius[i] - 0.5 * c.overlap);
        out.push(Contact {
            i,
            j: None,
            point: p.pos[i] + l,
            normal: n,
            branch: l,
            force: o.force,
            normal_force: c.normal,
            overlap_volume: cap_volume(p.radius[i], c.overlap),
        });
    }
    out
}

/// Sum of -f l^T over the contacts whose point satisfies `inside` (N m): the stress times the
/// volume.
pub fn stress_sum(contacts: &[Contact], inside: impl Fn(&Vec3) -> bool) -> Matrix3<f64> {
    let mut s = Matrix3::zeros();
    for c in contacts {
        if inside(&c.point) {
            s -= c.force * c.branch.transpose();
        }
    }
    s
}

/// The bodies a region sees: positions, velocities, radii.
#[derive(Clone, Copy)]
pub struct Bodies<'a> {
    /// Centres (m).
    pub pos: &'a [Vec3],
    /// Velocities (m/s).
    pub vel: &'a [Vec3],
    /// Radii (m).
    pub radius: &'a [f64],
}

/// What one region holds at one moment.
#[derive(Debug, Clone, Copy)]
pub struct RegionSample {
    /// Porosity.
    pub porosity: f64,
    /// Void ratio.
    pub void_ratio: f64,
    /// Stress (Pa), compression positive; symmetric part of the contact sum.
    pub stress: Matrix3<f64>,
    /// Strain rate (1/s), compression positive.
    pub strain_rate: Matrix3<f64>,
    /// Mean contacts per body with its centre inside.
    pub coordination: f64,
    /// Fabric tensor of all contacts inside.
    pub fabric: Matrix3<f64>,
    /// Fabric tensor of the contacts carrying more than the mean normal force.
    pub fabric_strong: Matrix3<f64>,
    /// Bodies with their centre inside.
    pub particles: usize,
    /// Contacts with their point inside.
    pub contacts: usize,
}

/// Measure one region.
pub fn measure(region: &MeasurementSphere, bodies: Bodies, contacts: &[Contact]) -> RegionSample {
    let r2 = region.radius;
    // solid volume, with cut bodies' lenses; bodies with centres inside
    let mut solid = 0.0;
    let mut inside = Vec::new();
    for (k, x) in bodies.pos.iter().enumerate() {
        let d = (x - region.centre).norm();
        let r = bodies.radius[k];
        if d < r2 + r {
            solid += lens_volume(r2, r, d);
        }
        if d <= r2 {
            inside.push(k);
        }
    }
    let mut per_body = vec![0u32; bodies.pos.len()];
    let mut stress = Matrix3::zeros();
    let mut fabric = Matrix3::zeros();
    let mut n_in = 0usize;
    let (mut f_sum, mut f2_sum) = (0.0, 0.0);
    for c in contacts {
        per_body[c.i] += 1;
        if let Some(j) = c.j {
            per_body[j] += 1;
        }
        if !region.contains(&c.point) {
            continue;
        }
        solid -= c.overlap_volume;
        stress -= c.force * c.branch.transpose();
        fabric += c.normal * c.normal.transpose();
        let f = c.force.norm();
        f_sum += f;
        f2_sum += f * f;
        n_in += 1;
    }
    let mut strong = Matrix3::zeros();
    let mut n_strong = 0usize;
    if n_in > 0 {
        fabric /= n_in as f64;
        let mean = f_sum / n_in as f64;
        let sd = (f2_sum / n_in as f64 - mean * mean).max(0.0).sqrt();
        for c in contacts {
            if c.force.norm() > mean + sd && region.contains(&c.point) {
                strong += c.normal * c.normal.transpose();
                n_strong += 1;
            }
        }
        if n_strong > 0 {
            strong /= n_strong as f64;
        }
    }
    let v = region.volume();
    let stress = 0.5 * (stress + stress.transpose()) / v;
    let porosity = 1.0 - solid / v;
    let coordination = if inside.is_empty() {
        0.0
    } else {
        inside.iter().map(|&k| per_body[k] as f64).sum::<f64>() / inside.len() as f64
    };
    let l = velocity_gradient(bodies.pos, bodies.vel, &inside);
    RegionSample {
        porosity,
        void_ratio: porosity / (1.0 - porosity),
        stress,
        strain_rate: -0.5 * (l + l.transpose()),
        coordination,
        fabric,
        fabric_strong: strong,
        particles: inside.len(),
        contacts: n_in,
    }
}

/// Least-squares velocity gradient L of the bodies `ids` (seed 2.30-2.32): the L that
/// minimises sum |(v_p - v_mean) - L (x_p - x_mean)|^2. Zero when the bodies do not span
/// three dimensions.
pub fn velocity_gradient(pos: &[Vec3], vel: &[Vec3], ids: &[usize]) -> Matrix3<f64> {
    if ids.len() < 4 {
        return Matrix3::zeros();
    }
    let n = ids.len() as f64;
    let xm = ids.iter().map(|&k| pos[k]).sum::<Vec3>() / n;
    let vm = ids.iter().map(|&k| vel[k]).sum::<Vec3>() / n;
    let mut a = Matrix3::zeros();
    let mut b = Matrix3::zeros();
    for &k in ids {
        let dx = pos[k] - xm;
        let dv = vel[k] - vm;
        a += dx * dx.transpose();
        b += dv * dx.transpose();
    }
    match a.try_inverse() {
        Some(ai) => b * ai,
        None => Matrix3::zeros(),
    }
}

/// Eigenvalues, largest first, with their unit eigenvectors.
pub fn principal(m: &Matrix3<f64>) -> ([f64; 3], [Vec3; 3]) {
    let e = SymmetricEigen::new(0.5 * (m + m.transpose()));
    let mut order = [0usize, 1, 2];
    order.sort_by(|a, b| e.eigenvalues[*b].total_cmp(&e.eigenvalues[*a]));
    let vals = order.map(|k| e.eigenvalues[k]);
    let vecs = order.map(|k| e.eigenvectors.column(k).into_owned());
    (vals, vecs)
}

/// Signed angle (degrees) between a direction and the vertical plane YZ, taken for the
/// direction pointing up: positive when it leans towards +x.
pub fn angle_to_yz_deg(v: &Vec3) -> f64 {
    let v = if v.z < 0.0 { -v } else { *v };
    (v.x / v.norm()).clamp(-1.0, 1.0).asin().to_degrees()
}

/// The seed's figures from one region sample.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Derived {
    /// Principal stresses, major first (Pa).
    pub principal: [f64; 3],
    /// Angle of the major principal stress axis to the plane YZ (degrees).
    pub theta_sigma_deg: f64,
    /// Angle of the major principal strain-rate axis to the plane YZ (degrees).
    pub theta_eps_deg: f64,
    /// Fabric eigenvalues, largest first.
    pub phi: [f64; 3],
    /// Strong-contact fabric eigenvalues, largest first.
    pub phi_strong: [f64; 3],
    /// asin(tau_zx / sigma'_zz) (degrees).
    pub alpha_h_deg: f64,
    /// atan(tau_zx / sigma'_zz) (degrees).
    pub beta_h_deg: f64,
    /// asin(tau_xz / sigma'_xx) (degrees).
    pub alpha_v_deg: f64,
    /// atan(tau_xz / sigma'_xx) (degrees).
    pub beta_v_deg: f64,
    /// Mobilised friction angle asin((s1 - s3) / (s1 + s3)) (degrees).
    pub phi_mob_deg: f64,
    /// sigma'_xx / sigma'_zz.
    pub kx: f64,
    /// sigma'_yy / sigma'_zz.
    pub ky: f64,
    /// (K_x + K_y) / 2.
    pub k_avg: f64,
    /// (sigma'_zz0 - sigma'_zz) / sigma'_zz0.
    pub ru_zz: f64,
    /// (p'0 - p') / p'0.
    pub ru_p: f64,
}

fn ratio(a: f64, b: f64) -> f64 {
    if b.abs() > 0.0 {
        a / b
    } else {
        0.0
    }
}

/// Mean stress p' of a stress tensor (Pa).
pub fn mean_stress(s: &Matrix3<f64>) -> f64 {
    s.trace() / 3.0
}

impl Derived {
    /// From a sample and the region's sigma'_zz and p' at the start of shear (Pa).
    pub fn new(s: &RegionSample, szz0: f64, p0: f64) -> Self {
        let st = &s.stress;
        let (sig, dirs) = principal(st);
        let (_, eps_dirs) = principal(&s.strain_rate);
        let (phi, _) = principal(&s.fabric);
        let (phi_strong, _) = principal(&s.fabric_strong);
        let (sxx, szz, sxz) = (st[(0, 0)], st[(2, 2)], st[(0, 2)]);
        let asin = |x: f64| x.clamp(-1.0, 1.0).asin().to_degrees();
        let kx = ratio(sxx, szz);
        let ky = ratio(st[(1, 1)], szz);
        Derived {
            principal: sig,
            theta_sigma_deg: angle_to_yz_deg(&dirs[0]),
            theta_eps_deg: if s.strain_rate.norm() > 0.0 {
                angle_to_yz_deg(&eps_dirs[0])
            } else {
                0.0
            },
            phi,
            phi_strong,
            alpha_h_deg: asin(ratio(sxz, szz)),
            beta_h_deg: ratio(sxz, szz).atan().to_degrees(),
            alpha_v_deg: asin(ratio(sxz, sxx)),
            beta_v_deg: ratio(sxz, sxx).atan().to_degrees(),
            phi_mob_deg: asin(ratio(sig[0] - sig[2], sig[0] + sig[2])),
            kx,
            ky,
            k_avg: 0.5 * (kx + ky),
            ru_zz: ratio(szz0 - szz, szz0),
            ru_p: ratio(p0 - mean_stress(st), p0),
        }
    }
}

/// Non-uniformity of a quantity over regions: 100 (max - min) / |mean| (%); 0 for fewer than
/// two values or a zero mean.
pub fn non_uniformity(values: &[f64]) -> f64 {
    if values.len() < 2 {
        return 0.0;
    }
    let max = values.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let min = values.iter().cloned().fold(f64::INFINITY, f64::min);
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    if mean.abs() > 0.0 {
        100.0 * (max - min) / mean.abs()
    } else {
        0.0
    }
}

/// Where the measurement spheres go (scenario section `[measurement]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// Diameter of MS1, the central sphere, in D50.
    pub ms1_diameter_d50: f64,
    /// Diameter of MS2-MS13 in D50.
    pub ms_diameter_d50: f64,
    /// Least gap between a sphere and any ring or cap, in D50.
    pub clearance_d50: f64,
    /// Radius of the inner circle of MS2-MS5 as a fraction of the outer circle's (MS6-MS13).
    pub inner_circle_fraction: f64,
}

impl Default for Layout {
    fn default() -> Self {
        Self {
            ms1_diameter_d50: 8.0,
            ms_diameter_d50: 4.0,
            clearance_d50: 1.0,
            inner_circle_fraction: 0.5,
        }
    }
}

/// The thirteen measurement spheres of a cylinder of radius `radius` between `z_bottom` and
/// `z_top` around the axis through `axis` (x, y):
/// - MS1 on the axis at mid-height, diameter `ms1_diameter_d50` D50;
/// - MS2-MS5 at mid-height on a circle at 0, 90, 180 and 270 degrees from +x (the shear
///   direction), MS6-MS13 on an outer circle at 22.5 + 45 k degrees, all of diameter
///   `ms_diameter_d50` D50; the outer circle keeps `clearance_d50` D50 from the rings.
///
/// A sphere that would come closer than the clearance to a cap or ring shrinks until it fits,
/// so small devices get smaller spheres in the same pattern.
pub fn layout(
    l: &Layout,
    d50: f64,
    axis: (f64, f64),
    radius: f64,
    z_bottom: f64,
    z_top: f64,
) -> Vec<MeasurementSphere> {
    let gap = l.clearance_d50 * d50;
    let zc = 0.5 * (z_bottom + z_top);
    let half_h = 0.5 * (z_top - z_bottom) - gap;
    let r1 = (0.5 * l.ms1_diameter_d50 * d50)
        .min(half_h)
        .min(radius - gap);
    // the outer circle's spheres fit between the axis and the rings: rho + r <= radius - gap,
    // and r <= rho sin(22.5 deg) keeps neighbours on the circle apart
    let s = (PI / 8.0).sin();
    let r = (0.5 * l.ms_diameter_d50 * d50)
        .min(half_h)
        .min((radius - gap) * s / (1.0 + s));
    let rho = radius - gap - r;
    let mut out = vec![MeasurementSphere {
        centre: Vec3::new(axis.0, axis.1, zc),
        radius: r1.max(0.0),
    }];
    for k in 0..4 {
        let a = k as f64 * PI / 2.0;
        let q = l.inner_circle_fraction * rho;
        out.push(MeasurementSphere {
            centre: Vec3::new(axis.0 + q * a.cos(), axis.1 + q * a.sin(), zc),
            radius: r.max(0.0),
        });
    }
    for k in 0..8 {
        let a = PI / 8.0 + k as f64 * PI / 4.0;
        out.push(MeasurementSphere {
            centre: Vec3::new(axis.0 + rho * a.cos(), axis.1 + rho * a.sin(), zc),
            radius: r.max(0.0),
        });
    }
    out
}

/// Volume-weighted median diameter of a set of radii (m).
pub fn d50(radius: &[f64]) -> f64 {
    let mut r: Vec<f64> = radius.to_vec();
    r.sort_by(f64::total_cmp);
    let total: f64 = r.iter().map(|x| x.powi(3)).sum();
    let mut acc = 0.0;
    for x in &r {
        acc += x.powi(3);
        if acc >= 0.5 * total {
            return 2.0 * x;
        }
    }
    2.0 * r.last().copied().unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Volume of the intersection by slicing: every slice across the axis is a pair of
    /// concentric discs, so the shared area is the smaller one.
    fn sliced(big_r: f64, r: f64, d: f64) -> f64 {
        let n = 200_000;
        let (a, b) = (-big_r, big_r);
        let h = (b - a) / n as f64;
        (0..n)
            .map(|k| {
                let x = a + (k as f64 + 0.5) * h;
                let s1 = big_r * big_r - x * x;
                let s2 = r * r - (x - d) * (x - d);
                PI * s1.min(s2).max(0.0) * h
            })
            .sum()
    }

    #[test]
    fn lens_volume_matches_slicing() {
        for (big_r, r, d) in [
            (1.0, 0.3, 0.9),
            (1.0, 0.3, 1.2),
            (1.0, 0.3, 0.71),
            (1.0, 1.0, 1.0),
            (0.5, 0.8, 0.6),
            (1.0, 0.3, 0.2),
        ] {
            let exact = lens_volume(big_r, r, d);
            let num = sliced(big_r, r, d);
            assert!(
                (exact - num).abs() <= 1e-6 * num.max(1e-12),
                "R {big_r} r {r} d {d}: {exact} vs {num}"
            );
        }
        assert_eq!(lens_volume(1.0, 0.3, 1.3), 0.0);
        // continuous where a sphere starts to leave the region
        let inside = lens_volume(1.0, 0.3, 0.7 - 1e-9);
        let cut = lens_volume(1.0, 0.3, 0.7 + 1e-9);
        assert!((inside - cut).abs() < 1e-8 * inside);
        // a cap is the lens with a half-space: h = 2r gives the whole sphere
        assert!((cap_volume(0.3, 0.6) - 4.0 / 3.0 * PI * 0.027).abs() < 1e-15);
    }

    #[test]
    fn layout_keeps_clear_of_rings_and_caps() {
        let l = Layout::default();
        for (radius, h) in [(0.15375, 0.108), (0.06985, 0.048)] {
            let d50 = 0.009525;
            let ms = layout(&l, d50, (0.0, 0.0), radius, 0.01, 0.01 + h);
            assert_eq!(ms.len(), 13);
            for m in &ms {
                let rho = (m.centre.x.powi(2) + m.centre.y.powi(2)).sqrt();
                assert!(rho + m.radius <= radius - d50 + 1e-12);
                assert!(m.centre.z - m.radius >= 0.01 + d50 - 1e-12);
                assert!(m.centre.z + m.radius <= 0.01 + h - d50 + 1e-12);
                assert!(m.radius > 0.0);
            }
            // symmetric: the centres average to the axis
            let mean = ms.iter().map(|m| m.centre).sum::<Vec3>() / 13.0;
            assert!(mean.x.abs() < 1e-12 && mean.y.abs() < 1e-12);
        }
        // the full-size steel device keeps the seed's 8 D50 for MS1
        let ms = layout(&l, 0.009525, (0.0, 0.0), 0.15375, 0.0, 0.108);
        assert!((ms[0].radius - 4.0 * 0.009525).abs() < 1e-12);
    }

    #[test]
    fn non_uniformity_and_d50() {
        assert!((non_uniformity(&[1.0, 2.0, 3.0]) - 100.0).abs() < 1e-12);
        assert_eq!(non_uniformity(&[1.0]), 0.0);
        // one big sphere holds 8/9 of the volume
        assert_eq!(d50(&[1.0, 0.5]), 2.0);
    }
}

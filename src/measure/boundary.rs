//! Boundary channels, as the laboratory measures them (SPEC sections 1 and 7).
//!
//! - tau: the horizontal force needed to move the bottom cap (with any ring fixed to it),
//!   over the cross-section area;
//! - sigma'_v: the normal force on the top cap over the area;
//! - gamma: bottom-cap displacement over the height at the end of consolidation;
//! - r_u = (sigma'_v0 - sigma'_v) / sigma'_v0;
//! - K = sigma'_r / sigma'_v, with sigma'_r the rings' summed normal forces over the lateral area;
//! - the "actual" strain: minus the slope of ux against z through the free rings only (the
//!   bottom cap moves in +x, so a positive strain has ux falling with height).
use crate::device::Device;
use crate::engine::{Neighbours, WallId, World};

/// One sample of the boundary channels.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Channels {
    /// Shear strain (%).
    pub gamma_pct: f64,
    /// Shear stress at the bottom cap (kPa).
    pub tau_kpa: f64,
    /// Shear stress at the top cap (kPa).
    pub tau_top_kpa: f64,
    /// Vertical effective stress (kPa).
    pub sigma_v_kpa: f64,
    /// Pore pressure ratio.
    pub ru: f64,
    /// Lateral stress ratio sigma'_r / sigma'_v.
    pub k: f64,
    /// Shear strain from the free rings' profile (%).
    pub gamma_actual_pct: f64,
    /// Void ratio of the specimen between the caps.
    pub void_ratio: f64,
    /// Height between the cap faces (m).
    pub height_m: f64,
}

/// What a channel computation needs to remember from the start of shear.
#[derive(Debug, Clone, Copy)]
pub struct Reference {
    /// Height at the end of consolidation (m).
    pub height_m: f64,
    /// sigma'_v at the end of consolidation (kPa).
    pub sigma_v0_kpa: f64,
    /// Bottom-cap x position at the start of shear (m).
    pub x0_m: f64,
    /// Solid volume (m^3).
    pub solid_volume_m3: f64,
}

/// z of the bottom cap's face and of the top cap's face (m).
pub fn cap_faces(world: &World, device: &Device) -> (f64, f64) {
    let [bottom, top] = device.caps();
    let face = |cap: WallId, up: bool| {
        let w = world.walls.get(cap);
        let half = w.shape.compute_local_aabb().half_extents().z;
        w.origin().z + if up { half } else { -half }
    };
    (face(bottom, true), face(top, false))
}

/// Height between the cap faces (m).
pub fn height(world: &World, device: &Device) -> f64 {
    let (b, t) = cap_faces(world, device);
    t - b
}

/// Void ratio of the space between the caps (cross-section area x height).
pub fn void_ratio(world: &World, device: &Device, solid_volume: f64) -> f64 {
    device.area_m2 * height(world, device) / solid_volume - 1.0
}

/// Sample the channels now.
pub fn sample(world: &World, device: &Device, _nb: &Neighbours, r: &Reference) -> Channels {
    let b = &device.bodies.bodies;
    let a = device.area_m2;
    let bottom = &b[device.bottom_cap];
    let top = &b[device.top_cap];
    let tau = -bottom.force.x / a / 1e3;
    let tau_top = top.force.x / a / 1e3;
    let sigma_v = top.force.z / a / 1e3;
    let h = height(world, device);
    let gamma = (world.walls.get(device.caps()[0]).origin().x - r.x0_m) / r.height_m * 100.0;
    // ring pressure: every wall that is not a cap
    let mut normal = 0.0;
    for (i, w) in world.walls.walls.iter().enumerate() {
        if !device.is_cap(WallId(i as u16)) {
            normal += w.normal_sum;
        }
    }
    let lateral_area = 2.0 * std::f64::consts::PI * device.half_width_m * h;
    let sigma_r = normal / lateral_area / 1e3;
    // regression of ux on z through the free rings
    let (bz, _) = cap_faces(world, device);
    let pts: Vec<(f64, f64)> = device
        .lateral
        .iter()
        .flat_map(|id| b[*id].walls.iter())
        .map(|w| {
            let wall = world.walls.get(*w);
            (wall.origin().z - bz, wall.origin().x)
        })
        .collect();
    let slope = regression_slope(&pts);
    Channels {
        gamma_pct: gamma,
        tau_kpa: tau,
        tau_top_kpa: tau_top,
        sigma_v_kpa: sigma_v,
        ru: (r.sigma_v0_kpa - sigma_v) / r.sigma_v0_kpa,
        k: if sigma_v.abs() > 0.0 {
            sigma_r / sigma_v
        } else {
            0.0
        },
        // the bottom cap moves +x: rings lower down move further, so ux falls with z
        gamma_actual_pct: -slope * 100.0,
        void_ratio: device.area_m2 * h / r.solid_volume_m3 - 1.0,
        height_m: h,
    }
}

/// Least-squares slope of y on x (0 for fewer than two distinct x).
pub fn regression_slope(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return 0.0;
    }
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if sxx > 0.0 {
        sxy / sxx
    } else {
        0.0
    }
}

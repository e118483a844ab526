//! Stress-controlled cyclic shear (seed 5.2): the bottom cap's servo towards +-CSR
//! sigma'_v0, reversed at each peak, the cycles and their progress, liquefaction.
use super::shear_state::{ShearLoop, ShearSetup};
use crate::device::{Device, Drive, Servo, ServoLaw};
use crate::engine::{Engine, World};
use crate::measure::boundary::Channels;
use crate::scenario::shear::ShearSpec;

/// The fraction of a stress-controlled cycle done at stress ratio `r` (tau / sigma'_v0 over
/// CSR) heading up (`phase` > 0) or down: the first cycle is the path 0 -> +1 -> -1 (3 units
/// long), the others -1 -> +1 -> -1 (4 units).
pub(super) fn cycle_fraction(first: bool, phase: f64, r: f64) -> f64 {
    let r = r.clamp(-1.0, 1.0);
    let (start, length) = if first { (0.0, 3.0) } else { (-1.0, 4.0) };
    let travelled = if phase > 0.0 {
        (r - start).max(0.0)
    } else {
        (1.0 - start) + (1.0 - r)
    };
    (travelled / length).min(1.0)
}

/// The bottom cap's stress servo towards +-CSR sigma'_v0 (cyclic shear).
pub(super) fn set_cyclic_target(
    sh: &ShearSpec,
    device: &mut Device,
    sigma_v0: f64,
    csr: f64,
    sign: f64,
) {
    let target = sign * csr * sigma_v0 * 1e3 * device.area_m2;
    let bottom = device.bottom_cap;
    device.bodies.bodies[bottom].drive[0] = Drive::Servo(
        Servo::new(
            target,
            -1.0,
            ServoLaw::Pfc {
                alpha: sh.servo_gain,
            },
            sh.velocity_m_s,
            1e5,
        )
        .with_dashpots(sh.servo_dashpots),
    );
}

/// Cyclic shear: reverse the bottom cap's servo at +-CSR, count the cycles and their
/// progress, note liquefaction.
pub(super) fn follow_cycle(
    sh: &ShearSpec,
    setup: &ShearSetup,
    device: &mut Device,
    ls: &mut ShearLoop,
    ch: &Channels,
) {
    let g = ch.gamma_pct;
    let ratio = ch.tau_kpa / ls.sigma_v0;
    if ls.phase > 0.0 && ratio >= setup.csr {
        ls.phase = -1.0;
        set_cyclic_target(sh, device, ls.sigma_v0, setup.csr, -1.0);
    } else if ls.phase < 0.0 && ratio <= -setup.csr {
        ls.phase = 1.0;
        ls.cycle += 1;
        ls.cycle_progress = 0.0;
        set_cyclic_target(sh, device, ls.sigma_v0, setup.csr, 1.0);
    }
    let done = cycle_fraction(ls.cycle == 0, ls.phase, ratio / setup.csr);
    ls.cycle_progress = ls.cycle_progress.max(done);
    if g.abs() >= sh.liquefaction_strain_pct && ls.liquefied.is_none() {
        ls.liquefied = Some(ls.cycle + 1);
    }
}

/// A note when the bottom cap's contacts, at the end of cyclic shear, give the dashpot share
/// of its stress servo's loop gain beyond what a servo on PFC's scale stands at its gain (the
/// cap then chatters at its speed limit, as the consolidation's does).
pub(super) fn cyclic_chatter(world: &World, device: &Device, engine: &Engine) -> Option<String> {
    super::servo_chatter(
        (world, device, engine),
        (device.bottom_cap, 0),
        "cyclic shear: the bottom cap contacts' dashpots give its stress servo's loop gain",
        "shear.servo_dashpots",
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn cycle_fraction_follows_the_stress_path() {
        let f = super::cycle_fraction;
        assert_eq!(f(true, 1.0, 0.0), 0.0);
        assert!((f(true, 1.0, 0.5) - 0.5 / 3.0).abs() < 1e-12);
        assert!((f(true, -1.0, 1.0) - 1.0 / 3.0).abs() < 1e-12);
        assert!((f(true, -1.0, -1.0) - 1.0).abs() < 1e-12);
        assert!((f(false, 1.0, -1.0)).abs() < 1e-12);
        assert!((f(false, -1.0, 0.0) - 0.75).abs() < 1e-12);
    }
}

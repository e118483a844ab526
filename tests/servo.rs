//! The servos of the device against their dashpot bound: the consolidation servo on PFC's
//! scale and on the scale that counts the cap contacts' dashpots, its step budget, and the
//! cyclic stress servo on the bottom cap.
use crate::protocol::quick;

#[test]
fn a_cap_that_meets_a_settling_packing_late_gets_its_budget_from_the_meeting() {
    // with rough box walls the lab box's packing of seed 1001 settles so slowly that the cap
    // of a springs-only servo at 0.05 m/s only carries the first increment's 100 kPa near the
    // end of its 100,000 steps; counted from the start, the run stopped at 66.7 kPa
    let r = quick(
        "shear_box/lab-box",
        &[
            "--seed",
            "1001",
            "--set",
            "device.ring_friction=0.1",
            "--set",
            "consolidation.servo_dashpots=false",
            "--set",
            "consolidation.max_speed_m_s=0.05",
        ],
    );
    let sv0 = r.summary["sigma_v0_kpa"].as_f64().unwrap();
    assert!((sv0 - 200.0).abs() < 10.0, "sigma'_v0 {sv0} kPa");
    let warnings = r.summary["warnings"].to_string();
    assert!(
        warnings.contains("increment 1 ended at") && !warnings.contains("after 100000 steps"),
        "{warnings}"
    );
}

/// Strong contact dashpots (damping ratio 0.1 in place of the restitution) on the lab box: a consolidation servo
/// on PFC's scale, the springs only, overshoots every step (the dashpots add c / (k dt), about
/// three times the springs, to its loop gain) and runs every increment to its step budget
/// short of the target, and says so, naming the key; one whose scale counts the dashpots
/// consolidates to sigma'_v0.
/// The cyclic stress servo on the bottom cap has the consolidation servo's bound: at a gain
/// of 0.8 on PFC's scale (the default is 0.05), with the lab box's dashpots and sheared at
/// the consolidation's 1e-6 s (the share c / (k dt) falls as the step grows: at the box's own
/// 1.75e-6 s it is under the bound), its loop gain's dashpot share is past (2 - 0.8) / 1.6 = 0.75 and the cap's speed swings between its limit
/// and a fraction of it every few steps (with damping ratio 0.1: share 3.5, the cap force's
/// swing growing from +-7 to +-22 N in 70 steps); the run says so and names the key,
/// and a servo that counts the dashpots is not warned about.
#[test]
fn a_cyclic_servo_past_its_dashpot_bound_is_named() {
    let [counted, springs] = with_and_without(
        "shear.servo_dashpots",
        &[
            "shear.mode=cyclic",
            "shear.csr=0.1",
            "shear.max_cycles=1",
            "shear.servo_gain=0.8",
            "shear.dt_s=1e-6",
        ],
    )
    .map(|s| s["warnings"].to_string());
    let cure = "set shear.servo_dashpots = true";
    assert!(
        springs.contains("cyclic shear: the bottom cap"),
        "{springs}"
    );
    assert!(springs.contains(cure), "{springs}");
    assert!(!counted.contains(cure), "{counted}");
}

#[test]
fn a_servo_that_counts_the_dashpots_consolidates_through_them() {
    let [counted, springs] = with_and_without(
        "consolidation.servo_dashpots",
        &[
            "contact.restitution=",
            "contact.normal_damping_ratio=0.1",
            "contact.shear_damping_ratio=0.1",
            "shear.target_strain_pct=0.05",
        ],
    )
    .map(|s| {
        (
            s["sigma_v0_kpa"].as_f64().unwrap(),
            s["steps"].as_u64().unwrap(),
            s["warnings"].to_string(),
        )
    });
    assert!((counted.0 / 200.0 - 1.0).abs() < 0.02, "{counted:?}");
    assert!(
        !counted.2.contains("consolidation increment"),
        "{counted:?}"
    );
    assert!(springs.0 < 0.95 * 200.0, "{springs:?}");
    assert!(springs.2.contains("after 100000 steps"), "{springs:?}");
    // the run says why and names the key that cures it
    let cure = "set consolidation.servo_dashpots = true";
    assert!(springs.2.contains(cure), "{springs:?}");
    assert!(!counted.2.contains(cure), "{counted:?}");
    assert!(2 * counted.1 < springs.1, "{counted:?} {springs:?}");
}

/// The lab box with `sets`, run at once with the servo switch `key` on and off: the two
/// summaries, the one with the switch on first.
fn with_and_without(key: &str, sets: &[&str]) -> [serde_json::Value; 2] {
    let run = |on: bool| {
        let servo = format!("{key}={on}");
        let mut args = Vec::new();
        for s in sets.iter().copied().chain([servo.as_str()]) {
            args.extend(["--set", s]);
        }
        quick("shear_box/lab-box", &args).summary.clone()
    };
    std::thread::scope(|s| {
        let on = s.spawn(|| run(true));
        let off = s.spawn(|| run(false));
        [on.join().unwrap(), off.join().unwrap()]
    })
}

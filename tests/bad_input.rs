//! Malformed simple-shear scenarios and TST tables: each is refused with a non-zero exit, a
//! message naming the key, file or line, no panic, and no output that looks complete.
use crate::common::*;

#[test]
fn malformed_shear_scenarios_are_refused_with_the_culprit_named() {
    let t = tmp();
    let good = std::fs::read_to_string(root().join("scenarios/quick/steel/A-1.toml")).unwrap();
    let cases = shear_cases(&good);
    assert!(cases.len() >= 19);
    for (name, text, needle) in cases {
        assert_ne!(text, good, "{name}: the case must change the file");
        let p = write(t.path(), name, &text);
        let out = t.path().join(format!("out-{name}"));
        expect_error(
            &[
                "run",
                p.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--quiet",
            ],
            needle,
        );
        assert!(
            !out.join("summary.json").exists(),
            "{name} left a complete-looking output"
        );
    }
}

/// The quick A-1 file `good` broken one way a case: the file's name, its text, and what the
/// error must say.
fn shear_cases(good: &str) -> Vec<(&'static str, String, &'static str)> {
    let mut cases = specimen_and_device_cases(good);
    cases.extend(protocol_cases(good));
    cases
}

/// The specimen's, the device's and the simulation's cases of [`shear_cases`].
fn specimen_and_device_cases(good: &str) -> Vec<(&'static str, String, &'static str)> {
    vec![
        (
            "no-consolidation.toml",
            good.replace("[consolidation]", "[consolidation_typo]"),
            "consolidation",
        ),
        (
            "device-type.toml",
            good.replace("type = \"stacked_ring\"", "type = \"torsion\""),
            "torsion",
        ),
        (
            "rings.toml",
            good.replace("rings = 8", "rings = 0"),
            "rings",
        ),
        (
            "rings-huge.toml",
            good.replace("rings = 8", "rings = 2000000000"),
            "device.stacked_ring.rings = 2000000000 must be between 1 and 10000",
        ),
        (
            "count-huge.toml",
            good.replace("count = 1000", "count = 9000000000"),
            "specimen.count = 9000000000 exceeds the largest specimen",
        ),
        (
            "ms-diameter.toml",
            format!("{good}\n[measurement]\nms_diameter_d50 = -1.0\n"),
            "measurement.ms_diameter_d50 = -1 must be a positive number of D50",
        ),
        (
            "checkpoint-interval.toml",
            good.replace("dt_s = 1e-06", "dt_s = 1e-06\ncheckpoint_interval_s = 0.0"),
            "simulation.checkpoint_interval_s = 0 must be a positive number of seconds",
        ),
        (
            "free-only-key.toml",
            good.replace("dt_s = 1e-06", "dt_s = 1e-06\nend_time_s = 1.0"),
            "simulation.end_time_s belongs to a kind = \"free\" scenario, not to kind = \"simple_shear\"",
        ),
        (
            "free-only-damping.toml",
            good.replace("dt_s = 1e-06", "dt_s = 1e-06\nlocal_damping = 0.1"),
            "preparation.local_damping",
        ),
        (
            "guard-speed.toml",
            good.replace("dt_s = 1e-06", "dt_s = 1e-06\nmax_speed_m_s = -1.0"),
            "simulation.max_speed_m_s = -1 must be a positive speed",
        ),
        (
            "ring-mass.toml",
            good.replace("ring_mass_kg = 0.2653", "ring_mass_kg = -1.0"),
            "ring_mass_kg",
        ),
        (
            "density.toml",
            good.replace("density_kg_m3 = 7830", "density_kg_m3 = -7830"),
            "density",
        ),
        (
            "diameter.toml",
            good.replace("diameter_m = 0.009525", "diameter_m = -0.009525"),
            "diameter_m",
        ),
        (
            "count.toml",
            good.replace("count = 1000", "count = 90000"),
            "add rings",
        ),
    ]
}

/// The protocol's and the effects' cases of [`shear_cases`].
fn protocol_cases(good: &str) -> Vec<(&'static str, String, &'static str)> {
    vec![
        (
            "mode.toml",
            good.replace("mode = \"monotonic\"", "mode = \"wobble\""),
            "wobble",
        ),
        (
            "csr.toml",
            good.replace("mode = \"monotonic\"", "mode = \"cyclic\""),
            "csr",
        ),
        (
            "sigma.toml",
            good.replace("sigma_v_kpa = 400", "sigma_v_kpa = -400"),
            "sigma_v_kpa",
        ),
        (
            "effect.toml",
            format!("{good}\n[effects.moon_gravity]\nenabled = true\n"),
            "moon_gravity",
        ),
        (
            "effect-range.toml",
            format!("{good}\n[effects.vertical_compliance]\nstiffness_n_m = -1.0\n"),
            "outside",
        ),
        (
            "effect-key.toml",
            format!("{good}\n[effects.vertical_compliance]\ngrip = 0.3\n"),
            "grip",
        ),
        (
            // a knob has one name, its scenario key: the old effect name says which
            "effect-knob.toml",
            format!("{good}\n[effects.cap_friction]\nmu = 0.4\n"),
            "write device.cap_friction = 0.4 in the scenario",
        ),
        (
            // the dashpots have one name too: the damping ratios in place of the restitution
            "effect-dashpots.toml",
            format!("{good}\n[effects.viscous_damping]\nbeta = 0.1\n"),
            "remove contact.restitution, write contact.normal_damping_ratio = 0.1 and contact.shear_damping_ratio = 0.1 in the scenario (on the command line, --set contact.restitution= --set contact.normal_damping_ratio=0.1",
        ),
        (
            "dt.toml",
            good.replace("dt_s = 1e-06", "dt_s = 5e-06"),
            "critical timestep",
        ),
        (
            "shear-dt.toml",
            good.replace("dt_s = 1.75e-6", "dt_s = -1e-06"),
            "shear.dt_s = -0.000001 must be a positive time",
        ),
        (
            // grains lighter in shear than in the specimen shorten the stable step: checked
            // at the scenario's step too
            "shear-lighter.toml",
            good.replace("dt_s = 1.75e-6", "density_scaling = 1")
                .replace("dt_s = 1e-06", "dt_s = 3e-06\ndensity_scaling = 4"),
            "simulation.dt_s = 3.0000e-6 s exceeds the stable limit 1.7978e-6 s (0.35 x the critical timestep 5.1367e-6 s)",
        ),
        (
            "shear-density-scaling.toml",
            good.replace("dt_s = 1.75e-6", "dt_s = 1.75e-6\ndensity_scaling = 0.5"),
            "shear.density_scaling = 0.5 must be >= 1",
        ),
        (
            // the shear stage's own timestep is checked like the scenario's
            "shear-dt-critical.toml",
            good.replace("dt_s = 1.75e-6", "dt_s = 5e-06"),
            "shear.dt_s = 5.0000e-6 s exceeds the stable limit",
        ),
        (
            "nu.toml",
            good.replacen("poisson_ratio = 0.28", "poisson_ratio = 0.7", 1),
            "poisson_ratio",
        ),
        (
            "cap-friction.toml",
            good.replace("cap_friction = 0.125", "cap_friction = 3.0"),
            "device.cap_friction = 3 must be in [0, 2]",
        ),
        (
            "friction.toml",
            good.replace("friction = 0.096", "friction = -0.1"),
            "friction",
        ),
        (
            "material.toml",
            good.replace("cap_material = \"aluminium\"", "cap_material = \"wood\""),
            "wood",
        ),
        (
            "type.toml",
            good.replace("rings = 8", "rings = \"eight\""),
            "rings",
        ),
        (
            "tst.toml",
            good.replace("type = \"monodisperse\"", "type = \"tst\""),
            "tst_table",
        ),
    ]
}

#[test]
fn a_tst_table_with_bad_rows_is_refused_by_line() {
    let t = tmp();
    let table = write(
        t.path(),
        "bad-tst.csv",
        "d1_mm,d2_mm,aspect_ratio,sphericity\n12,10,1.2,0.7\n12,10,0.8,0.7\n",
    );
    let good = std::fs::read_to_string(root().join("scenarios/quick/gravel/mono-100kPa-Dr49.toml"))
        .unwrap();
    let text = good.replace(
        "\"../../gravel/tst-synthetic.csv\"",
        &format!("{:?}", table.to_str().unwrap()),
    );
    let p = write(t.path(), "gravel.toml", &text);
    expect_error(
        &[
            "run",
            p.to_str().unwrap(),
            "--out",
            t.path().join("o").to_str().unwrap(),
            "--quiet",
        ],
        "line 3",
    );
    expect_error(
        &[
            "run",
            p.to_str().unwrap(),
            "--out",
            t.path().join("o2").to_str().unwrap(),
            "--quiet",
        ],
        "bad-tst.csv",
    );
}

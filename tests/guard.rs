//! The runaway guard: a blown-up run stops with a diagnostic naming the body, the contact,
//! the stage and the likely cause, and keeps the last good checkpoint.
use crate::common::*;

const IMPACT: &str = r#"
kind = "free"
[simulation]
dt_s = 1e-8
end_time_s = 2e-5
output_interval_s = 1e-6
max_speed_m_s = 5000.0
[contact]
normal = "hertz"
friction = 0.0
[[materials]]
name = "steel"
shear_modulus_pa = 78.1e9
poisson_ratio = 0.28
density_kg_m3 = 7830
[[spheres]]
position_m = [-0.006, 0.0, 0.0]
radius_m = 0.005
material = "steel"
velocity_m_s = [VEL, 0.0, 0.0]
[[spheres]]
position_m = [0.006, 0.0, 0.0]
radius_m = 0.005
material = "steel"
velocity_m_s = [-VEL, 0.0, 0.0]
"#;

#[test]
fn an_impact_too_violent_for_the_model_is_stopped_at_the_contact() {
    let t = tmp();
    // 2 x 1500 m/s closing: Hertz theory gives a peak overlap of about 70 % of the radius
    let p = write(t.path(), "impact.toml", &IMPACT.replace("VEL", "1500.0"));
    let out = t.path().join("out");
    let o = sheardem(&["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("particle 0 overlaps particle 1") && err.contains("limit 50.0 %"),
        "{err}"
    );
    assert!(err.contains("timestep too large"), "{err}");
    // no output looks complete
    assert!(!out.join("summary.json").exists());
    // a gentle impact with the same model passes
    let p = write(t.path(), "gentle.toml", &IMPACT.replace("VEL", "1.0"));
    sheardem_ok(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        t.path().join("gentle").to_str().unwrap(),
        "--quiet",
    ]);
}

#[test]
fn a_particle_too_fast_is_a_runaway() {
    let t = tmp();
    let text = IMPACT
        .replace("VEL", "80.0")
        .replace("max_speed_m_s = 5000.0", "max_speed_m_s = 50.0");
    let p = write(t.path(), "fast.toml", &text);
    expect_error(
        &[
            "run",
            p.to_str().unwrap(),
            "--out",
            t.path().join("o").to_str().unwrap(),
        ],
        "moves at 80.000 m/s (limit 50.000 m/s; total kinetic energy",
    );
    // the limits are checked
    let p = write(
        t.path(),
        "bad.toml",
        &IMPACT
            .replace("VEL", "1.0")
            .replace("max_speed_m_s = 5000.0", "max_overlap_fraction = 1.5"),
    );
    expect_error(
        &[
            "run",
            p.to_str().unwrap(),
            "--out",
            t.path().join("b").to_str().unwrap(),
        ],
        "simulation.max_overlap_fraction = 1.5 must be in (0, 1]",
    );
}

const BOX: &str = "scenarios/quick/shear_box/steel-box.toml";

#[test]
fn a_runaway_in_shear_keeps_the_consolidated_checkpoint_for_a_resume() {
    let t = tmp();
    let out = t.path().join("run");
    let o = sheardem(&[
        "run",
        BOX,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--set",
        "shear.velocity_m_s=100.0",
        "--set",
        "shear.target_strain_pct=100",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("the shear stage stopped"), "{err}");
    assert!(
        err.contains("moves at") && err.contains("--resume"),
        "{err}"
    );
    assert!(out.join("checkpoints/consolidated.ckpt").exists());
    assert!(!out.join("summary.json").exists());
    // the shear settings are not part of the checkpoint's identity: fix them and resume
    let o = sheardem(&[
        "run",
        BOX,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--resume",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["stopped_because"], "target_strain");
    // a change that makes another specimen is refused
    expect_error(
        &[
            "run",
            BOX,
            "--out",
            out.to_str().unwrap(),
            "--resume",
            "--set",
            "preparation.friction=0.2",
        ],
        "written for another scenario",
    );
}

#[test]
fn a_runaway_in_preparation_names_the_stage() {
    let t = tmp();
    expect_error(
        &[
            "run",
            BOX,
            "--out",
            t.path().join("p").to_str().unwrap(),
            "--set",
            "simulation.max_overlap_fraction=0.001",
        ],
        "the preparation (radius expansion) stage stopped: particle",
    );
}

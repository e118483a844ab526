//! The free-form scenario kind through the command line: Hertz impact, energy conservation,
//! thread-count determinism, and refusal of bad input.
use crate::common::*;
use contact::stability::HertzImpact;
use contact::Material;

#[test]
fn analytic_head_on_impact_matches_hertz() {
    let t = tmp();
    let out = t.path().join("impact");
    sheardem_ok(&[
        "run",
        "scenarios/verification/hertz-impact.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    let contacts = read_csv(&out.join("contacts.csv"));
    assert!(!contacts.is_empty());
    let peak_overlap = contacts
        .iter()
        .map(|r| f(r, "overlap_m"))
        .fold(0.0, f64::max);
    let peak_force = contacts.iter().map(|r| f(r, "fn_n")).fold(0.0, f64::max);
    let dt = 1e-8;
    // contact lasts from the first to the last snapshot with overlap, plus one output step
    let t0 = f(&contacts[0], "time_s");
    let t1 = f(contacts.last().unwrap(), "time_s");
    let duration = t1 - t0 + dt;

    let steel = Material::from_shear_modulus(78.1e9, 0.28, 7830.0).unwrap();
    let r: f64 = 0.0047625;
    let m = 7830.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let th = HertzImpact::new(
        m / 2.0,
        r / 2.0,
        Material::effective_youngs(&steel, &steel),
        1.0,
    );
    close("peak overlap", peak_overlap, th.peak_overlap, 0.01);
    close("peak force", peak_force, th.peak_force, 0.01);
    close("contact duration", duration, th.duration, 0.01);

    // the spheres rebound with their initial speeds (elastic, frictionless)
    let parts = read_csv(&out.join("particles.csv"));
    let last: Vec<_> = parts.iter().rev().take(2).collect();
    for p in last {
        assert!((f(p, "vx_m_s").abs() - 0.5).abs() < 1e-4, "{:?}", p);
    }
}

/// 100 spheres in a box of six frictionless planes, elastic Hertz contacts, no gravity.
fn cloud_scenario(seed: u64, end_time: f64, threads_note: &str) -> String {
    let mut s = format!(
        "# {threads_note}\nkind = \"free\"\n[simulation]\ndt_s = 2e-7\nend_time_s = {end_time:e}\noutput_interval_s = {end_time:e}\n\
         [contact]\nnormal = \"hertz\"\nfriction = 0.0\n\
         [[materials]]\nname = \"glass\"\nyoungs_modulus_pa = 1e8\npoisson_ratio = 0.25\ndensity_kg_m3 = 2500\n"
    );
    let l = 0.05;
    for (name, p, n) in [
        ("x0", [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ("x1", [l, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        ("y0", [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ("y1", [0.0, l, 0.0], [0.0, -1.0, 0.0]),
        ("z0", [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ("z1", [0.0, 0.0, l], [0.0, 0.0, -1.0]),
    ] {
        s += &format!(
            "[[walls]]\nname = \"{name}\"\npoint_m = {p:?}\nnormal = {n:?}\nmaterial = \"glass\"\n"
        );
    }
    // spheres on a jittered 5x5x4 lattice with random velocities (xorshift)
    let mut x = seed.wrapping_mul(0x9E3779B97F4A7C15) | 1;
    let mut rnd = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    for k in 0..100 {
        let (i, j, m) = (k % 5, (k / 5) % 5, k / 25);
        let r = 0.003 + 0.001 * rnd();
        let c = [
            0.006 + 0.0095 * i as f64 + 0.0005 * rnd(),
            0.006 + 0.0095 * j as f64 + 0.0005 * rnd(),
            0.006 + 0.0125 * m as f64 + 0.0005 * rnd(),
        ];
        let v = [rnd() - 0.5, rnd() - 0.5, rnd() - 0.5];
        s += &format!(
            "[[spheres]]\nposition_m = [{:e}, {:e}, {:e}]\nradius_m = {r:e}\nmaterial = \"glass\"\nvelocity_m_s = [{:e}, {:e}, {:e}]\n",
            c[0], c[1], c[2], v[0], v[1], v[2]
        );
    }
    s
}

#[test]
fn analytic_elastic_cloud_conserves_energy_over_1e5_steps() {
    let t = tmp();
    let sc = write(t.path(), "cloud.toml", &cloud_scenario(7, 0.02, "energy"));
    let out = t.path().join("out");
    let json = sheardem_ok(&[
        "run",
        sc.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
        "--set",
        "simulation.output_interval_s=1e-3",
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["steps"].as_u64(), Some(100_000));
    let (e0, e1) = (
        v["energy_initial_j"].as_f64().unwrap(),
        v["energy_final_j"].as_f64().unwrap(),
    );
    let drift = (e1 - e0).abs() / e0;
    // measured: 2.6e-8 relative drift over 1e5 steps (velocity Verlet is symplectic); the
    // bound leaves room for rounding while a first-order integrator drifts by percent
    assert!(drift < 1e-6, "relative energy drift {drift:e}");
    // the spheres did collide: sphere-sphere and sphere-wall contacts in many snapshots
    let contacts = read_csv(&out.join("contacts.csv"));
    let mut times: Vec<String> = contacts
        .iter()
        .filter(|r| !r["j"].starts_with("wall:"))
        .map(|r| r["time_s"].clone())
        .collect();
    times.dedup();
    assert!(
        times.len() >= 5,
        "sphere contacts in only {} snapshots",
        times.len()
    );
    assert!(contacts.iter().any(|r| r["j"].starts_with("wall:")));
}

#[test]
fn outputs_are_identical_for_any_threads_broad_phase_and_skin() {
    let t = tmp();
    let sc = write(
        t.path(),
        "cloud.toml",
        &cloud_scenario(11, 0.004, "determinism"),
    );
    let mut outputs = Vec::new();
    // the last run's skin is a tenth of the default (0.1 x the smallest diameter): its lists
    // hold fewer slots apart and are rebuilt far more often
    let runs = [
        ("1", "parry", None),
        ("2", "parry", None),
        ("2", "cells", None),
        ("2", "parry", Some("6e-5")),
    ];
    let mut builds = Vec::new();
    for (k, (threads, bp, skin)) in runs.into_iter().enumerate() {
        let out = t.path().join(format!("out-{k}"));
        let mut args = vec![
            "run".to_string(),
            sc.to_str().unwrap().to_string(),
            "--out".into(),
            out.to_str().unwrap().into(),
            "--threads".into(),
            threads.into(),
            "--set".into(),
            format!("simulation.broadphase={bp}"),
            "--set".into(),
            "simulation.output_interval_s=1e-4".into(),
        ];
        if let Some(s) = skin {
            args.extend(["--set".into(), format!("simulation.skin_m={s}")]);
        }
        let args: Vec<&str> = args.iter().map(|a| a.as_str()).collect();
        sheardem_ok(&args);
        let summary: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
        builds.push(
            summary["neighbour_builds"]
                .as_u64()
                .expect("neighbour_builds"),
        );
        outputs.push((
            std::fs::read(out.join("particles.csv")).unwrap(),
            std::fs::read(out.join("contacts.csv")).unwrap(),
        ));
    }
    assert!(outputs[0].1.len() > 100, "the test needs contacts");
    assert!(outputs[0] == outputs[1], "1 and 2 threads differ");
    assert!(outputs[1] == outputs[2], "parry and cells differ");
    assert!(
        outputs[1] == outputs[3],
        "a thinner skin changes the results"
    );
    let (a, b) = (builds[1], builds[3]);
    assert!(
        b > 2 * a,
        "the thin skin should rebuild more often: {a} and {b} builds"
    );
}

#[test]
fn bad_input_is_refused_with_the_culprit_named() {
    let t = tmp();
    let good =
        std::fs::read_to_string(root().join("scenarios/verification/hertz-impact.toml")).unwrap();
    let cases = [
        (
            "syntax.toml",
            good.replace("dt_s = 1e-8", "dt_s = = 1e-8"),
            "invalid TOML",
        ),
        (
            "unknown.toml",
            good.replace("dt_s = 1e-8", "dt_s = 1e-8\ntimestep = 3"),
            "timestep",
        ),
        (
            "radius.toml",
            good.replacen("radius_m = 0.0047625", "radius_m = -0.001", 1),
            "radius_m",
        ),
        (
            "nu.toml",
            good.replace("poisson_ratio = 0.28", "poisson_ratio = 0.5"),
            "poisson_ratio",
        ),
        (
            "dt.toml",
            good.replace("dt_s = 1e-8", "dt_s = 1e-5"),
            "critical timestep",
        ),
        (
            "material.toml",
            good.replacen("material = \"steel\"", "material = \"brass\"", 1),
            "brass",
        ),
        (
            "friction.toml",
            good.replace("friction = 0.0", "friction = -0.2"),
            "friction",
        ),
        (
            "type.toml",
            good.replace("dt_s = 1e-8", "dt_s = \"fast\""),
            "dt_s",
        ),
        (
            "kind.toml",
            good.replace("kind = \"free\"", "kind = \"wobbly\""),
            "wobbly",
        ),
    ];
    for (name, text, needle) in cases {
        let p = write(t.path(), name, &text);
        let out = t.path().join(format!("out-{name}"));
        expect_error(
            &["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()],
            needle,
        );
        assert!(
            !out.join("particles.csv").exists(),
            "{name} left output behind"
        );
    }
    // a simple-shear key in a free-form problem, and an unknown key, through --set
    for (set, needle) in [
        (
            "simulation.density_scaling=10",
            "simulation.density_scaling belongs to a kind = \"simple_shear\" scenario, not to kind = \"free\"",
        ),
        ("simulation.bogus=1", "bogus"),
    ] {
        let out = t.path().join("out-set");
        expect_error(
            &[
                "run",
                "scenarios/verification/hertz-impact.toml",
                "--out",
                out.to_str().unwrap(),
                "--set",
                set,
            ],
            needle,
        );
    }
}

#[test]
fn existing_output_is_not_overwritten_without_force() {
    let t = tmp();
    let out = t.path().join("o");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "x").unwrap();
    let args = [
        "run",
        "scenarios/verification/hertz-impact.toml",
        "--out",
        out.to_str().unwrap(),
    ];
    expect_error(&args, "--force");
    let mut forced = args.to_vec();
    forced.push("--force");
    sheardem_ok(&forced);
    assert!(out.join("contacts.csv").exists());
}

#[test]
fn analytic_sphere_on_a_floor_rests_at_the_hertz_overlap() {
    // scenarios/verification/sphere-on-floor.toml: after the bounces die out the sphere
    // carries its weight, m g = (4/3) E* sqrt(R) delta^1.5, E* of steel on aluminium
    let t = tmp();
    let out = t.path().join("floor");
    sheardem_ok(&[
        "run",
        "scenarios/verification/sphere-on-floor.toml",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    let contacts = read_csv(&out.join("contacts.csv"));
    let last = contacts.last().expect("the sphere rests on the floor");
    assert_eq!(last["j"], "wall:floor");
    let steel = Material::from_shear_modulus(78.1e9, 0.28, 7830.0).unwrap();
    let alu = Material::from_shear_modulus(25.9e9, 0.33, 2700.0).unwrap();
    let e_star = Material::effective_youngs(&steel, &alu);
    let r: f64 = 0.0047625;
    let weight = 7830.0 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * 9.81;
    let delta = (weight / (4.0 / 3.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
    let (overlap, fn_n) = (f(last, "overlap_m"), f(last, "fn_n"));
    println!("overlap {overlap:.6e} m (Hertz {delta:.6e}), normal force {fn_n:.6e} N (weight {weight:.6e})");
    close("overlap", overlap, delta, 1e-6);
    close("fn_n", fn_n, weight, 1e-6);
    // it rolls without slipping: no tangential force is needed
    assert!(f(last, "ft_n") < 1e-9 * weight, "{last:?}");
}

/// `contact.restitution` means what it says with the default no-tension clamp: a sphere that
/// meets a floor at 0.2 m/s (no gravity) leaves at e times that, for a linear and a Hertz
/// spring. With the clamp left out of the inversion, 0.4 rebounded at 0.472.
#[test]
fn analytic_sphere_wall_rebound_meets_the_restitution() {
    let t = tmp();
    for (normal, extra) in [("linear", "k_n_n_m = 2e6\n"), ("hertz", "")] {
        for e in [0.2, 0.4, 0.6] {
            let file = t.path().join(format!("rebound-{normal}-{e}.toml"));
            std::fs::write(
                &file,
                format!(
                    r#"kind = "free"
title = "rebound"
[simulation]
dt_s = 1e-8
end_time_s = 4e-4
output_interval_s = 4e-4
[contact]
normal = "{normal}"
{extra}friction = 0.0
restitution = {e}
[[materials]]
name = "steel"
shear_modulus_pa = 78.1e9
poisson_ratio = 0.28
density_kg_m3 = 7830
[[spheres]]
position_m = [0.0, 0.0, 0.004775]
radius_m = 0.0047625
material = "steel"
velocity_m_s = [0.0, 0.0, -0.2]
[[walls]]
name = "floor"
point_m = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
material = "steel"
"#
                ),
            )
            .unwrap();
            let out = t.path().join(format!("out-{normal}-{e}"));
            sheardem_ok(&[
                "run",
                file.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--quiet",
            ]);
            let parts = read_csv(&out.join("particles.csv"));
            let vz = f(parts.last().unwrap(), "vz_m_s");
            let measured = vz / 0.2;
            println!("{normal}: restitution {e}, rebound {measured:.5} (tolerance 0.2 %)");
            close("measured", measured, e, 2e-3);
        }
    }
}

//! Contact laws against analytical results.
use contact::stability::HertzImpact;
use contact::*;

fn steel() -> Material {
    Material::from_shear_modulus(78.1e9, 0.28, 7830.0).unwrap()
}
fn aluminium() -> Material {
    Material::from_shear_modulus(25.9e9, 0.33, 2700.0).unwrap()
}

fn hertz_mindlin(a: &Material, b: &Material, mu: f64, damping: Dashpot) -> ContactModel {
    ContactModel {
        normal: NormalModel::Hertz(Hertz::between(a, b)),
        damping,
        tangential: TangentialModel::Mindlin(Mindlin::between(a, b, mu).unwrap()),
        rolling: RollingModel::None,
        no_tension: true,
    }
}

fn kin(overlap: f64, r: f64, m: f64, v_rel: Vec3) -> Kinematics {
    Kinematics {
        normal: Vec3::z(),
        overlap,
        radius_eff: r,
        mass_eff: m,
        v_rel,
        w_rel: Vec3::zeros(),
        mu_r: 0.0,
    }
}

/// Head-on impact of a reduced body (mass m_eff) at speed v, integrated by velocity Verlet.
/// Returns (peak overlap, peak force, duration, rebound speed).
fn impact(model: &ContactModel, m_eff: f64, r_eff: f64, v: f64, dt: f64) -> (f64, f64, f64, f64) {
    // relative coordinate: overlap delta, approach speed u = d(delta)/dt
    let mut delta = 0.0;
    let mut u = v;
    let mut h = History::default();
    let mut f = 0.0;
    let (mut peak_d, mut peak_f, mut t) = (0.0f64, 0.0f64, 0.0);
    loop {
        u -= 0.5 * dt * f / m_eff;
        delta += u * dt;
        t += dt;
        f = if delta > 0.0 {
            let k = kin(delta, r_eff, m_eff, Vec3::new(0.0, 0.0, -u));
            model.evaluate(&k, dt, &mut h).normal
        } else {
            0.0
        };
        u -= 0.5 * dt * f / m_eff;
        peak_d = peak_d.max(delta);
        peak_f = peak_f.max(f);
        if delta <= 0.0 {
            // interpolate the crossing of delta = 0 inside the last step
            let back = -delta / u.abs().max(1e-300);
            return (peak_d, peak_f, t - back, -u);
        }
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Assert `measured` within relative `tol` of `expected`, printing both and the tolerance
/// (`cargo test -- --nocapture` shows the evidence).
fn close(what: &str, measured: f64, expected: f64, tol: f64) {
    let r = rel(measured, expected);
    println!(
        "{what}: measured {measured:.6e}, expected {expected:.6e}, relative error {r:.2e} (tolerance {tol:.0e})"
    );
    assert!(
        r < tol,
        "{what}: measured {measured:e}, expected {expected:e}, relative error {r:.3e} above the tolerance {tol:e}"
    );
}

#[test]
fn analytic_hertz_sphere_sphere_impact() {
    let s = steel();
    let r: f64 = 4.7625e-3;
    let m = s.density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let (m_eff, r_eff) = (m / 2.0, r / 2.0);
    let v = 0.5;
    let model = hertz_mindlin(&s, &s, 0.0, Dashpot::NONE);
    let e_star = Material::effective_youngs(&s, &s);
    let th = HertzImpact::new(m_eff, r_eff, e_star, v);
    let (d, f, tc, vout) = impact(&model, m_eff, r_eff, v, th.duration / 2000.0);
    close("peak overlap", d, th.peak_overlap, 0.01);
    close("peak force", f, th.peak_force, 0.01);
    close("contact duration", tc, th.duration, 0.01);
    close("rebound speed", vout, v, 1e-3);
    // sanity of the closed form itself: a factor sqrt(2) in E* moves the peak overlap by 13 %
    let off = HertzImpact::new(m_eff, r_eff, e_star * 2f64.sqrt(), v);
    assert!(rel(off.peak_overlap, d) > 0.1);
}

#[test]
fn analytic_hertz_sphere_wall_impact() {
    let (s, w) = (steel(), aluminium());
    let r: f64 = 4.7625e-3;
    let m = s.density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let v = 1.2;
    let model = hertz_mindlin(&s, &w, 0.0, Dashpot::NONE);
    let e_star = Material::effective_youngs(&s, &w);
    let th = HertzImpact::new(m, r, e_star, v);
    let (d, f, tc, _) = impact(&model, m, r, v, th.duration / 2000.0);
    close("peak overlap", d, th.peak_overlap, 0.01);
    close("peak force", f, th.peak_force, 0.01);
    close("contact duration", tc, th.duration, 0.01);
    // E* of the unlike pair differs from the like pair: the wall material matters
    assert!(rel(e_star, Material::effective_youngs(&s, &s)) > 0.3);
}

#[test]
fn analytic_linear_dashpot_restitution() {
    let m = 1e-3;
    let k = 1e6;
    for e in [0.3, 0.5, 0.9] {
        let beta = Dashpot::ratio_for_restitution_linear(e).unwrap();
        close(
            "closed-form restitution",
            Dashpot::restitution_linear(beta),
            e,
            1e-12,
        );
        let mut model = ContactModel {
            normal: NormalModel::Linear(LinearSpring::new(k).unwrap()),
            damping: Dashpot::new(beta, 0.0).unwrap(),
            tangential: TangentialModel::Linear(LinearShear::new(k, 0.0).unwrap()),
            rolling: RollingModel::None,
            no_tension: false,
        };
        let period = std::f64::consts::PI * (m / k).sqrt();
        let (_, _, _, vout) = impact(&model, m, 1e-3, 1.0, period / 20000.0);
        close("rebound speed", vout, e, 2e-3);
        // with the no-tension clamp the dashpot cannot pull back at the end: the rebound is faster
        model.no_tension = true;
        let (_, _, _, vclamp) = impact(&model, m, 1e-3, 1.0, period / 20000.0);
        assert!(vclamp > vout);
    }
}

#[test]
fn peer_liggghts_hertz_dashpot_convention() {
    let s = steel();
    let r: f64 = 4.7625e-3;
    let m = s.density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) / 2.0;
    let beta = Dashpot::ratio_for_restitution_hertz(0.9).unwrap();
    let model = hertz_mindlin(&s, &s, 0.0, Dashpot::new(beta, beta).unwrap());
    let th = HertzImpact::new(m, r / 2.0, Material::effective_youngs(&s, &s), 0.5);
    for v in [0.05, 0.5, 2.0] {
        let (_, _, _, vout) = impact(&model, m, r / 2.0, v, th.duration / 4000.0);
        // Tsuji's form gives a restitution that does not depend on the speed
        assert!((vout / v - 0.9).abs() < 0.01, "v = {v}: e = {}", vout / v);
    }
}

/// A sphere-wall impact rebounds at the restitution asked for, for both springs, with the
/// no-tension clamp and without it, at any speed. Measured by a velocity-Verlet impact in
/// SI units, independent of the dimensionless solver the ratio comes from. Before the clamp
/// was inverted, 0.2, 0.4 and 0.6 rebounded at 0.325, 0.472 and 0.632 with the clamp on.
#[test]
fn analytic_restitution_with_and_without_the_clamp() {
    let (s, w) = (steel(), aluminium());
    let r: f64 = 4.7625e-3;
    let m = s.density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let k = 2e6;
    for (spring, no_tension) in [
        (Spring::Linear, true),
        (Spring::Linear, false),
        (Spring::Hertz, true),
        (Spring::Hertz, false),
    ] {
        for e in [0.2, 0.4, 0.6, 0.9] {
            let beta = Dashpot::ratio_for_restitution(e, spring, no_tension).unwrap();
            let mut model = hertz_mindlin(&s, &w, 0.0, Dashpot::new(beta, 0.0).unwrap());
            model.no_tension = no_tension;
            if spring == Spring::Linear {
                model.normal = NormalModel::Linear(LinearSpring::new(k).unwrap());
            }
            for v in [0.05, 1.5] {
                let duration = match spring {
                    Spring::Linear => std::f64::consts::PI * (m / k).sqrt(),
                    Spring::Hertz => {
                        HertzImpact::new(m, r, Material::effective_youngs(&s, &w), v).duration
                    }
                };
                let (_, _, _, vout) = impact(&model, m, r, v, duration / 20000.0);
                let measured = vout / v;
                close("restitution", measured, e, 2e-3);
            }
        }
    }
}

/// Linear spring, critical damping, the clamp on: delta = t exp(-t) in units of the natural
/// frequency and the entry speed, the force delta + 2 delta' falls to zero at t = 2, where the
/// speed is -exp(-2). No smaller restitution can be asked for with the clamp.
#[test]
fn analytic_clamped_critical_damping_rebounds_at_exp_minus_two() {
    let floor = Dashpot::restitution(1.0, Spring::Linear, true);
    close(
        "lowest restitution under the clamp",
        floor,
        (-2.0f64).exp(),
        1e-6,
    );
    let err = Dashpot::ratio_for_restitution(0.1, Spring::Linear, true).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("restitution = 0.1") && text.contains("0.1353"),
        "{text}"
    );
    // without the clamp it is reached
    let beta = Dashpot::ratio_for_restitution(0.1, Spring::Linear, false).unwrap();
    close(
        "closed-form restitution",
        Dashpot::restitution_linear(beta),
        0.1,
        1e-12,
    );
}

#[test]
fn analytic_mindlin_to_hertz_stiffness_ratio() {
    for nu in [0.0, 0.28, 0.33, 0.45] {
        let mat = Material::from_shear_modulus(78.1e9, nu, 7830.0).unwrap();
        let model = hertz_mindlin(&mat, &mat, 0.5, Dashpot::NONE);
        let nr = model.normal.response(1e-6, 2e-3);
        let ratio = model.tangential.stiffness(&nr) / nr.stiffness;
        let expected = 2.0 * (1.0 - nu) / (2.0 - nu);
        close("Mindlin / Hertz stiffness ratio", ratio, expected, 1e-12);
    }
}

#[test]
fn analytic_tangential_spring_then_coulomb_limit() {
    let s = steel();
    let model = hertz_mindlin(&s, &s, 0.3, Dashpot::NONE);
    let (delta, r, m) = (1e-6, 2e-3, 1e-3);
    let nr = model.normal.response(delta, r);
    let ks = model.tangential.stiffness(&nr);
    let (v, dt) = (1e-2, 1e-8);
    let k = kin(delta, r, m, Vec3::new(v, 0.0, 0.0));
    let mut h = History::default();
    let mut work = 0.0;
    let mut slid = 0.0;
    for step in 1..=20000 {
        let c = model.evaluate(&k, dt, &mut h);
        assert!(c.tangential.norm() <= 0.3 * c.normal_elastic * (1.0 + 1e-12));
        if !c.sliding {
            // elastic part: force grows linearly with the tangential displacement
            close(
                "shear force while sticking",
                c.tangential.x,
                ks * v * dt * step as f64,
                1e-9,
            );
        } else {
            slid += v * dt;
        }
        // work done on the contact by the imposed sliding (force on body 2 is -tangential)
        work += c.tangential.x * v * dt;
    }
    assert!(slid > 0.0);
    let fmax = 0.3 * nr.force;
    let stored = fmax * fmax / (2.0 * ks);
    // total work = stored spring energy + mu F_n * slid distance
    let dissipated = work - stored;
    close(
        "energy dissipated in sliding",
        dissipated,
        fmax * slid,
        2e-3,
    );
}

#[test]
fn analytic_stored_shear_force_rotates_with_the_contact() {
    let s = steel();
    let model = hertz_mindlin(&s, &s, 1.0, Dashpot::NONE);
    let mut k = kin(1e-6, 2e-3, 1e-3, Vec3::new(1e-3, 0.0, 0.0));
    let mut h = History::default();
    for _ in 0..10 {
        model.evaluate(&k, 1e-7, &mut h);
    }
    let before = h.ft.norm();
    // rotate the contact rigidly by 30 degrees about y, no further sliding
    let a = 30f64.to_radians();
    k.normal = Vec3::new(a.sin(), 0.0, a.cos());
    k.v_rel = Vec3::zeros();
    let c = model.evaluate(&k, 1e-7, &mut h);
    assert!(c.tangential.dot(&k.normal).abs() < 1e-12 * before);
    close(
        "shear force after rotation",
        c.tangential.norm(),
        before,
        1e-12,
    );
}

#[test]
fn analytic_rolling_moment_caps_at_mu_r_r_fn() {
    let (k_n, mu_r, r) = (7.5e6, 0.1, 5e-3);
    let model = ContactModel {
        normal: NormalModel::Linear(LinearSpring::new(k_n).unwrap()),
        damping: Dashpot::NONE,
        tangential: TangentialModel::Linear(LinearShear::new(k_n, 0.365).unwrap()),
        rolling: RollingModel::Spring(RollingSpring),
        no_tension: true,
    };
    let delta = 1e-5;
    let mut k = kin(delta, r, 1e-3, Vec3::zeros());
    k.mu_r = mu_r;
    k.w_rel = Vec3::new(0.0, 0.2, 0.7); // y: bend; z: twist about the normal, ignored
    let dt = 1e-6;
    let mut h = History::default();
    let kr = k_n * r * r;
    let limit = mu_r * r * k_n * delta;
    let mut capped = false;
    for step in 1..=2000 {
        let c = model.evaluate(&k, dt, &mut h);
        assert_eq!(
            c.rolling_moment.z, 0.0,
            "twist must not load the bend spring"
        );
        let elastic = kr * 0.2 * dt * step as f64;
        if elastic < limit {
            close("rolling moment, elastic", c.rolling_moment.y, elastic, 1e-9);
        } else {
            capped = true;
            close(
                "rolling moment at its limit",
                c.rolling_moment.y,
                limit,
                1e-12,
            );
        }
    }
    assert!(capped);
}

#[test]
fn analytic_local_damping_opposes_motion() {
    let f = Vec3::new(2.0, -4.0, 1.0);
    let v = Vec3::new(1.0, 1.0, 0.0);
    let d = body::local_damping(f, v, 0.1);
    assert_eq!(d, Vec3::new(1.8, -4.4, 1.0));
}

#[test]
fn bad_parameters_are_refused() {
    assert!(Material::new(200e9, 0.5, 7800.0).is_err());
    assert!(Material::new(-1.0, 0.3, 7800.0).is_err());
    assert!(Material::new(200e9, 0.3, 0.0).is_err());
    assert!(LinearSpring::new(-5.0).is_err());
    assert!(LinearShear::new(1.0, -0.1).is_err());
    assert!(Dashpot::new(1.5, 0.0).is_err());
    let msg = Material::new(200e9, 0.6, 7800.0).unwrap_err().to_string();
    assert!(msg.contains("poisson_ratio"), "{msg}");
}

//! What sheardem computes from a committed run for each of the seed's rows. A quantity the
//! run cannot give (a monotonic number of a cyclic test, MS1 without measurement spheres, a
//! test that ended before the strain asked for) is `None`; a cyclic test that never
//! liquefied has cycles to liquefaction `+inf`.
//!
//! Boundary values come from shear.csv (the caps' forces, as the laboratory measures them),
//! core values from MS1's rows. Definitions, as read from the seed:
//! - mobilized friction angle atan(tau / sigma'_v) at the boundary; the phase transformation
//!   is where sigma'_v is least, the peak is the largest tau up to it, the ultimate state the
//!   last row of a test that reached 10 %;
//! - the ring profile error: RMS over the free rings (those moving with neither cap) of
//!   (ring ux - ideal ux) / cap ux, the ideal falling linearly from the bottom cap's
//!   displacement to zero at the top cap, at the output row nearest the strain named;
//! - strain hardening after 3.75 %: the boundary's tau / sigma'_v at the last row of a test
//!   that reached 10 % over its value at the first row at or past 3.75 %, less one;
//! - softening after the peak: the largest fall of the boundary's tau below the largest tau
//!   before it, over that largest tau, up to the phase transformation (0 for a curve that
//!   only rises to it).
use super::RunData;
use crate::report::Table;

/// Every quantity [`compute`] knows.
pub const KNOWN: [&str; 21] = [
    "phi_peak_deg",
    "phi_pt_deg",
    "phi_ultimate_deg",
    "ru_final",
    "boundary_tau_peak_deficit",
    "boundary_stress_ratio_deficit",
    "boundary_ru_excess",
    "ms1_tau0_kpa",
    "ms1_kx_over_ky_start",
    "ms1_kx_over_ky_10pct",
    "ms1_z_start",
    "ms1_z_ratio_10pct",
    "cycles_to_liquefaction",
    "ru_at_liquefaction",
    "ru_after_10_cycles",
    "gamma_max_after_10_cycles_pct",
    "ring_profile_error_0.5pct",
    "ring_profile_error_3.75pct",
    "ring_movement_after_0.5pct",
    "stress_ratio_hardening_after_3.75pct",
    "tau_softening_after_peak",
];

/// The strain a test must reach for its "at 10 %" numbers (%).
const TEN_PCT: f64 = 9.5;

/// `quantity` of `run`, or `None` where the run cannot give it.
pub fn compute(quantity: &str, run: &RunData) -> Option<f64> {
    let s = &run.shear;
    let monotonic = s.col("cycle").iter().all(|c| *c == 0.0) && !cyclic(run);
    match quantity {
        "phi_peak_deg" | "phi_pt_deg" | "phi_ultimate_deg" if monotonic => {
            friction_angle(s, quantity)
        }
        "ru_final" if monotonic && reached(s, TEN_PCT) => s.col("ru").last().copied(),
        "boundary_tau_peak_deficit" if monotonic => {
            let b = max_abs(s.col("tau_kpa"))?;
            let m = max_abs(run.ms1.col("sxz_kpa"))?;
            Some(1.0 - b / m)
        }
        "boundary_stress_ratio_deficit" if monotonic => {
            let b = max_ratio(s.col("tau_kpa"), s.col("sigma_v_kpa"))?;
            let m = max_ratio(run.ms1.col("sxz_kpa"), run.ms1.col("szz_kpa"))?;
            Some(1.0 - b / m)
        }
        "boundary_ru_excess" if monotonic && reached(s, TEN_PCT) => {
            let b = s.col("ru").last()?.abs();
            let m = run.ms1.col("ru_zz").last()?.abs();
            Some(b / m - 1.0)
        }
        "ms1_tau0_kpa" if monotonic => Some(run.ms1.col("sxz_kpa").first()?.abs()),
        "ms1_kx_over_ky_start" if monotonic => kx_over_ky(&run.ms1, 0),
        "ms1_kx_over_ky_10pct" if monotonic && reached(s, TEN_PCT) => {
            kx_over_ky(&run.ms1, run.ms1.rows.checked_sub(1)?)
        }
        "ms1_z_start" if monotonic => run.ms1.col("coordination").first().copied(),
        "ms1_z_ratio_10pct" if monotonic && reached(s, TEN_PCT) => {
            let z = run.ms1.col("coordination");
            Some(z.last()? / z.first()?)
        }
        "cycles_to_liquefaction" if cyclic(run) => Some(
            run.summary["cycles_to_liquefaction"]
                .as_f64()
                .unwrap_or(f64::INFINITY),
        ),
        "ru_at_liquefaction" if cyclic(run) => {
            let g = s.col("gamma_pct");
            let i = g.iter().position(|x| x.abs() >= 3.75)?;
            s.col("ru").get(i).copied()
        }
        "ru_after_10_cycles" if cyclic(run) => {
            let i = s.col("cycle").iter().position(|c| *c >= 10.0)?;
            s.col("ru").get(i).copied()
        }
        "gamma_max_after_10_cycles_pct" if cyclic(run) => {
            let c = s.col("cycle");
            c.iter().position(|c| *c >= 10.0)?;
            let g = s.col("gamma_pct").iter().zip(c);
            Some(
                g.filter(|(_, c)| **c < 10.0)
                    .map(|(g, _)| g.abs())
                    .fold(0.0, f64::max),
            )
        }
        "ring_profile_error_0.5pct" => ring_profile_error(run, 0.5),
        "ring_profile_error_3.75pct" => ring_profile_error(run, 3.75),
        "ring_movement_after_0.5pct" => ring_movement(run, 0.5, 3.75),
        "stress_ratio_hardening_after_3.75pct" if monotonic && reached(s, TEN_PCT) => {
            let (g, tau, sv) = (s.col("gamma_pct"), s.col("tau_kpa"), s.col("sigma_v_kpa"));
            let i = g.iter().position(|x| *x >= 3.75)?;
            let ratio = |k: usize| (sv[k] > 0.0).then(|| tau[k].abs() / sv[k]);
            Some(ratio(g.len() - 1)? / ratio(i)? - 1.0)
        }
        "tau_softening_after_peak" if monotonic => softening(s),
        _ => None,
    }
}

/// The largest fall of tau below its running peak, over that peak, up to the phase
/// transformation (the row of least sigma'_v).
fn softening(s: &Table) -> Option<f64> {
    let tau = s.col("tau_kpa");
    let (sheared, _) = up_to_phase_transformation(s)?;
    let mut peak = 0.0f64;
    let mut fall = 0.0f64;
    for &i in &sheared {
        peak = peak.max(tau[i]);
        if peak > 0.0 {
            fall = fall.max((peak - tau[i]) / peak);
        }
    }
    Some(fall)
}

/// Whether the run is a cyclic test: its summary says so (`shear_mode`); a summary written
/// before it carried the mode is read by its cycles and its scenario's name.
fn cyclic(run: &RunData) -> bool {
    match run.summary["shear_mode"].as_str() {
        Some(mode) => mode == "cyclic",
        None => {
            run.summary["cycles_to_liquefaction"].is_number()
                || run.shear.col("cycle").iter().any(|c| *c > 0.0)
                || run.provenance.scenario.contains("cyclic")
        }
    }
}

fn reached(s: &Table, gamma: f64) -> bool {
    s.col("gamma_pct").last().is_some_and(|g| *g >= gamma)
}

fn max_abs(x: &[f64]) -> Option<f64> {
    let m = x.iter().map(|v| v.abs()).fold(f64::NAN, f64::max);
    (m > 0.0).then_some(m)
}

/// The largest |a| / b over rows where b > 0.
fn max_ratio(a: &[f64], b: &[f64]) -> Option<f64> {
    let pairs = a.iter().zip(b).filter(|(_, b)| **b > 0.0);
    let m = pairs.map(|(a, b)| a.abs() / b).fold(f64::NAN, f64::max);
    m.is_finite().then_some(m)
}

fn kx_over_ky(ms1: &Table, i: usize) -> Option<f64> {
    let (kx, ky) = (ms1.col("kx").get(i)?, ms1.col("ky").get(i)?);
    (*ky > 0.0).then(|| kx / ky)
}

/// The sheared rows (strain and sigma'_v above zero) up to the phase transformation, the
/// row of least sigma'_v, and that row.
fn up_to_phase_transformation(s: &Table) -> Option<(Vec<usize>, usize)> {
    let (g, sv) = (s.col("gamma_pct"), s.col("sigma_v_kpa"));
    let sheared = (0..g.len()).filter(|i| g[*i] > 0.0 && sv[*i] > 0.0);
    let pt = sheared.clone().min_by(|a, b| sv[*a].total_cmp(&sv[*b]))?;
    Some((sheared.filter(|i| *i <= pt).collect(), pt))
}

/// Boundary friction angle at the peak, the phase transformation or the ultimate state.
fn friction_angle(s: &Table, which: &str) -> Option<f64> {
    let (g, tau, sv) = (s.col("gamma_pct"), s.col("tau_kpa"), s.col("sigma_v_kpa"));
    let phi = |i: usize| (tau[i] / sv[i]).atan().to_degrees();
    let (sheared, pt) = up_to_phase_transformation(s)?;
    match which {
        "phi_pt_deg" => Some(phi(pt)),
        "phi_peak_deg" => {
            let peak = sheared
                .iter()
                .max_by(|a, b| tau[**a].total_cmp(&tau[**b]))?;
            Some(phi(*peak))
        }
        _ => reached(s, TEN_PCT).then(|| phi(g.len() - 1)),
    }
}

/// The ring profile's RMS departure from ideal simple shear at the output row nearest
/// `gamma` (%), over the cap's displacement.
fn ring_profile_error(run: &RunData, gamma: f64) -> Option<f64> {
    let ThinRings { h_mm, u_cap, rings } = thin_rings_at(run, gamma)?;
    let sum: f64 = rings
        .iter()
        .map(|(z, ux)| ((ux - u_cap * (1.0 - z / h_mm)) / u_cap).powi(2))
        .sum();
    (!rings.is_empty()).then(|| (sum / rings.len() as f64).sqrt())
}

/// How far the thin rings move from strain `from` to strain `to` (%), over the cap's
/// displacement between them: the RMS over the rings, 0 for a profile frozen in place, 1
/// for rings that follow the cap.
fn ring_movement(run: &RunData, from: f64, to: f64) -> Option<f64> {
    let (a, b) = (thin_rings_at(run, from)?, thin_rings_at(run, to)?);
    if a.rings.len() != b.rings.len() || a.rings.is_empty() {
        return None;
    }
    let du = b.u_cap - a.u_cap;
    let sum: f64 = a
        .rings
        .iter()
        .zip(&b.rings)
        .map(|(p, q)| ((q.1 - p.1) / du).powi(2))
        .sum();
    Some((sum / a.rings.len() as f64).sqrt())
}

/// The rings at one output row of `rings.csv`.
struct ThinRings {
    /// The specimen's height (mm).
    h_mm: f64,
    /// The cap's displacement there (mm).
    u_cap: f64,
    /// The rings that do not move with a cap: (z, ux) in mm, bottom up.
    rings: Vec<(f64, f64)>,
}

/// The rings at the ring output row nearest strain `gamma` (%), within a tenth of it.
fn thin_rings_at(run: &RunData, gamma: f64) -> Option<ThinRings> {
    let r = &run.rings;
    let h_mm = run.summary["height_m"].as_f64()? * 1e3;
    let g = r.col("gamma_pct");
    let near = g
        .iter()
        .copied()
        .min_by(|a, b| (a - gamma).abs().total_cmp(&(b - gamma).abs()))?;
    if (near - gamma).abs() > 0.1 * gamma {
        return None;
    }
    let u_cap = near / 100.0 * h_mm;
    let rings = (0..g.len())
        .filter(|i| g[*i] == near)
        .map(|i| (r.col("z_mm")[i], r.col("ux_mm")[i]))
        .filter(|(_, ux)| !(*ux == 0.0 || ((ux - u_cap) / u_cap).abs() < 1e-6))
        .collect();
    Some(ThinRings { h_mm, u_cap, rings })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validation::Provenance;
    use std::collections::BTreeMap;

    fn table(cols: &[(&str, Vec<f64>)]) -> Table {
        let rows = cols[0].1.len();
        let cols: BTreeMap<String, Vec<f64>> = cols
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect();
        Table { cols, rows }
    }

    fn run(shear: Table, rings: Table, ms1: Table) -> RunData {
        RunData {
            name: "t".into(),
            provenance: Provenance {
                scenario: "gravel/mono-100kPa-Dr49".into(),
                seed: 1,
                command: String::new(),
                date: String::new(),
                machine: String::new(),
                wall_s: 0.0,
            },
            summary: serde_json::json!({"height_m": 0.1, "cycles_to_liquefaction": null}),
            shear,
            rings,
            ms1,
        }
    }

    /// A loose curve: tau peaks at 1 %, sigma'_v is least at 4 %, the test ends at 10 %.
    #[test]
    fn friction_angles_at_peak_phase_transformation_and_ultimate() {
        let g = vec![0.0, 1.0, 4.0, 10.0];
        let tau = vec![0.0, 20.0, 15.0, 60.0];
        let sv = vec![100.0, 90.0, 30.0, 100.0];
        let s = table(&[
            ("gamma_pct", g),
            ("tau_kpa", tau),
            ("sigma_v_kpa", sv),
            ("cycle", vec![0.0; 4]),
            ("ru", vec![0.0, 0.1, 0.7, 0.0]),
        ]);
        let r = run(s, Table::default(), Table::default());
        let deg = |x: f64| x.atan().to_degrees();
        assert!((compute("phi_peak_deg", &r).unwrap() - deg(20.0 / 90.0)).abs() < 1e-12);
        assert!((compute("phi_pt_deg", &r).unwrap() - deg(0.5)).abs() < 1e-12);
        assert!((compute("phi_ultimate_deg", &r).unwrap() - deg(0.6)).abs() < 1e-12);
        assert_eq!(compute("cycles_to_liquefaction", &r), None);
        assert_eq!(compute("ms1_z_start", &r), None);
        // tau falls from its peak of 20 to 15 before sigma'_v's least: a quarter
        assert!((compute("tau_softening_after_peak", &r).unwrap() - 0.25).abs() < 1e-12);
    }

    /// A curve that only hardens has no softening; a fall after the phase transformation
    /// is not softening.
    #[test]
    fn softening_counts_only_falls_before_the_phase_transformation() {
        let g = vec![0.0, 1.0, 2.0, 4.0, 6.0];
        let sv = vec![100.0, 80.0, 70.0, 90.0, 120.0];
        let curve = |tau: Vec<f64>| {
            let s = table(&[
                ("gamma_pct", g.clone()),
                ("tau_kpa", tau),
                ("sigma_v_kpa", sv.clone()),
                ("cycle", vec![0.0; 5]),
            ]);
            compute(
                "tau_softening_after_peak",
                &run(s, Table::default(), Table::default()),
            )
        };
        assert_eq!(curve(vec![0.0, 10.0, 20.0, 30.0, 40.0]), Some(0.0));
        assert_eq!(curve(vec![0.0, 10.0, 20.0, 30.0, 5.0]), Some(0.0));
        assert!((curve(vec![0.0, 40.0, 30.0, 50.0, 60.0]).unwrap() - 0.25).abs() < 1e-12);
    }

    /// Ideal simple shear gives no error; rings that stay put give the whole displacement.
    #[test]
    fn ring_profile_error_is_zero_for_ideal_shear() {
        let h = 100.0; // mm
        let u = 0.5; // cap displacement at 0.5 %
        let z = [10.0, 30.0, 50.0, 70.0, 90.0];
        let ideal: Vec<f64> = z.iter().map(|z| u * (1.0 - z / h)).collect();
        let rings = |ux: Vec<f64>| {
            table(&[
                ("gamma_pct", vec![0.5; 5]),
                ("z_mm", z.to_vec()),
                ("ux_mm", ux),
            ])
        };
        let r = run(Table::default(), rings(ideal), Table::default());
        assert!(compute("ring_profile_error_0.5pct", &r).unwrap() < 1e-12);
        let lagging: Vec<f64> = z.iter().map(|z| 0.5 * u * (1.0 - z / h)).collect();
        let r = run(Table::default(), rings(lagging), Table::default());
        let e = compute("ring_profile_error_0.5pct", &r).unwrap();
        let expected = (z.iter().map(|z| (0.5 * (1.0 - z / h)).powi(2)).sum::<f64>() / 5.0).sqrt();
        assert!((e - expected).abs() < 1e-12, "{e} vs {expected}");
        assert_eq!(compute("ring_profile_error_3.75pct", &r), None);
    }

    /// Rings frozen after 0.5 % move 0 of the cap's further displacement; rings moving as one
    /// stack by half of it, 0.5; rings in ideal simple shear, the RMS of 1 - z/h.
    #[test]
    fn ring_movement_is_the_rings_share_of_the_caps_further_displacement() {
        let h = 100.0; // mm: the cap is at 0.5 and 3.75 mm at 0.5 and 3.75 %
        let z = [10.0, 30.0, 50.0, 70.0, 90.0];
        let ideal = |u: f64| z.iter().map(|z| u * (1.0 - z / h)).collect::<Vec<_>>();
        let movement = |later: Vec<f64>| {
            let mut ux = ideal(0.5);
            ux.extend(later);
            let rings = table(&[
                ("gamma_pct", [vec![0.5; 5], vec![3.75; 5]].concat()),
                ("z_mm", [z, z].concat()),
                ("ux_mm", ux),
            ]);
            compute(
                "ring_movement_after_0.5pct",
                &run(Table::default(), rings, Table::default()),
            )
            .unwrap()
        };
        assert!(movement(ideal(0.5)).abs() < 1e-12);
        let stack: Vec<f64> = ideal(0.5).iter().map(|u| u + 0.5 * 3.25).collect();
        assert!((movement(stack) - 0.5).abs() < 1e-12);
        let rms = (z.iter().map(|z| (1.0 - z / h).powi(2)).sum::<f64>() / 5.0).sqrt();
        assert!((movement(ideal(3.75)) - rms).abs() < 1e-12);
        // a run without the later row gives nothing
        let rings = table(&[
            ("gamma_pct", vec![0.5; 5]),
            ("z_mm", z.to_vec()),
            ("ux_mm", ideal(0.5)),
        ]);
        let r = run(Table::default(), rings, Table::default());
        assert_eq!(compute("ring_movement_after_0.5pct", &r), None);
    }
}

//! Errors of the measurement that no physical effect describes, set beside the catalogue.
//!
//! A specimen height measured wrong scales every logged strain; a vertical load cell that
//! reads high adds a constant to sigma'_v. Neither is physics, yet an effect may mimic
//! either on the channels compared (a soft cap stretches the stress-strain curve much as a
//! strain scale does). Before an effect is named as missing, each distortion is fitted to
//! the scenario as it is on the ensemble's first packings, its one parameter by a grid and a
//! golden section on the mean error of the measurements undone by it: no run is needed. A
//! distortion that matches the data as well as the best effect, packing by packing, is named
//! beside it, and the effect is not claimed.
//!
//! A distortion is judged on the packings it was fitted on, where a candidate effect stands on
//! each packing at the value the others choose (`ensemble_runs`). That favours the distortion,
//! and is meant to: a distortion never makes a claim, it only keeps one back, so leaning its
//! way errs towards claiming nothing. Judged at held-out values instead, on a stacked-ring
//! draw with nothing hidden (docs/tutorial.md), a strain scale's share fell from 0.39 to 0.25,
//! below the friction schedule's 0.35, which was then claimed.
use super::compare::compare;
use super::measured::Measured;
use super::probe::{Scored, Study};
use super::ranking::Ranked;
use serde::Serialize;

/// A distortion of the measurements fitted to the scenario as it is.
#[derive(Debug, Clone, Serialize)]
pub struct Distortion {
    /// `strain_scale` (the logged strain over the true one) or `load_cell_offset_kpa` (what
    /// the vertical load cell reads above the truth).
    pub name: String,
    /// Its fitted value.
    pub value: f64,
    /// What it would mean in the laboratory, in words.
    pub meaning: String,
    /// The error of the measurements undone by it against the scenario as it is, on each of
    /// the ensemble's first packings (the model's first).
    pub errors: Vec<f64>,
    /// The share of the scenario's mean error on those packings it removes above the scatter
    /// between packings (as a candidate's `explained`).
    pub explained: f64,
}

/// How the measurements are undone by a distortion of a given value.
type Undo = fn(&Measured, f64) -> Measured;

/// The strain scales searched: a specimen height measured up to a third short or half tall.
/// One fitted at either end removes nothing (see [`fitted`]).
pub const STRAIN_SCALES: (f64, f64) = (2.0 / 3.0, 1.5);

/// The load-cell offsets searched, as a share of sigma'_v0 either way.
pub const OFFSET_SHARE: f64 = 0.3;

fn undo_strain_scale(m: &Measured, s: f64) -> Measured {
    let mut out = m.clone();
    for x in &mut out.samples {
        x.gamma_pct /= s;
    }
    for r in &mut out.rings {
        r.gamma_pct /= s;
    }
    out
}

fn undo_load_cell_offset(m: &Measured, c: f64) -> Measured {
    let mut out = m.clone();
    for x in &mut out.samples {
        x.sigma_v_kpa -= c;
    }
    if let Some(s0) = out.meta.sigma_v0_kpa.as_mut() {
        *s0 -= c;
    }
    out
}

/// The mean error of `m` undone by `value` against each of `packings`, and each.
fn errors_of(study: &Study, packings: &[Scored], undo: Undo, value: f64) -> (f64, Vec<f64>) {
    let m = undo(&study.measured, value);
    let e: Vec<f64> = packings
        .iter()
        .map(|p| compare(&m, &study.as_simulated(p)).error)
        .collect();
    (e.iter().sum::<f64>() / e.len().max(1) as f64, e)
}

/// The value in `[lo, hi]` with the least mean error of the measurements undone by it.
fn fit(study: &Study, packings: &[Scored], undo: Undo, lo: f64, hi: f64) -> f64 {
    minimise(|x: f64| errors_of(study, packings, undo, x).0, lo, hi)
}

/// The minimum of `f` on `[lo, hi]`: the best of a grid of 41, refined by a golden section
/// between its neighbours (kept only where it improves on the grid's best).
fn minimise(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let n = 40;
    let grid: Vec<f64> = (0..=n)
        .map(|i| lo + (hi - lo) * i as f64 / n as f64)
        .collect();
    let best = (0..=n)
        .map(|i| (i, f(grid[i])))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(0, |b| b.0);
    let (mut a, mut b) = (grid[best.saturating_sub(1)], grid[(best + 1).min(n)]);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..30 {
        if fc < fd {
            (b, d, fd) = (d, c, fc);
            c = b - g * (b - a);
            fc = f(c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    let x = 0.5 * (a + b);
    if f(x) <= f(grid[best]) {
        x
    } else {
        grid[best]
    }
}

/// Each distortion fitted to the scenario as it is on `packings` (the model's first;
/// `scatter` the scatter between them), inside its range ([`STRAIN_SCALES`],
/// [`OFFSET_SHARE`]); one fitted at the range's end removes nothing. Cyclic tests keep their
/// strain amplitude by control, so only the offset is fitted there.
pub fn fitted(study: &Study, packings: &[Scored], scatter: f64) -> Vec<Distortion> {
    if packings.is_empty() || study.measured.samples.is_empty() {
        return Vec::new();
    }
    let s0 = study.measured.sigma_v0();
    let mut kinds: Vec<(&str, Undo, f64, f64)> = Vec::new();
    if !study.measured.is_cyclic() {
        kinds.push((
            "strain_scale",
            undo_strain_scale,
            STRAIN_SCALES.0,
            STRAIN_SCALES.1,
        ));
    }
    kinds.push((
        "load_cell_offset_kpa",
        undo_load_cell_offset,
        -OFFSET_SHARE * s0,
        OFFSET_SHARE * s0,
    ));
    // the scenario as it is against the measurements as logged
    let e0 = errors_of(study, packings, |m, _| m.clone(), 0.0).0;
    kinds
        .into_iter()
        .map(|(name, undo, lo, hi)| {
            let value = fit(study, packings, undo, lo, hi);
            let (e, errors) = errors_of(study, packings, undo, value);
            // a fit at the end of the range asks more of the instrument than it could be
            // off by: what it removes is the shape of the misfit, not a distortion
            let at_end = (value - lo).min(hi - value) < 0.01 * (hi - lo);
            let explained = if at_end {
                0.0
            } else {
                super::ranking::share_removed(e0, e, scatter)
            };
            let meaning = match name {
                "strain_scale" => format!(
                    "the logged strain {value:.3} times the true one: a specimen height measured {:.0} % {}",
                    100.0 * (1.0 / value - 1.0).abs(),
                    if value > 1.0 { "short" } else { "tall" }
                ),
                _ => format!(
                    "the vertical load cell reading {:.1} kPa {}",
                    value.abs(),
                    if value > 0.0 { "high" } else { "low" }
                ),
            };
            let meaning = if at_end {
                format!("{meaning} (the end of the range searched: no distortion a laboratory makes)")
            } else {
                meaning
            };
            Distortion {
                name: name.into(),
                value,
                meaning,
                errors,
                explained,
            }
        })
        .collect()
}

/// Of `distortions`, the one that removes most of the error, where it removes at least
/// `share` of it.
pub fn strongest<'a>(
    distortions: impl IntoIterator<Item = &'a Distortion>,
    share: f64,
) -> Option<&'a Distortion> {
    distortions
        .into_iter()
        .filter(|d| d.explained >= share)
        .max_by(|a, b| a.explained.total_cmp(&b.explained))
}

/// The distortion that matches the measurements as well as candidate `top` (judged on the
/// ensemble, whose first packings the distortions were fitted on): the [`strongest`] of
/// those not behind `top` beyond what the packings allow (the paired t-test of
/// [`super::ensemble::ahead`] on the packings both ran on).
pub fn rival<'a>(
    top: &Ranked,
    distortions: &'a [Distortion],
    share: f64,
) -> Option<&'a Distortion> {
    let not_behind = |d: &&Distortion| {
        let n = d.errors.len().min(top.ensemble_errors.len());
        if n == 0 {
            return d.explained >= top.explained;
        }
        !super::ensemble::ahead(&top.ensemble_errors[..n], &d.errors[..n])
    };
    strongest(distortions.iter().filter(not_behind), share)
}

#[cfg(test)]
mod tests {
    use super::{minimise, undo_load_cell_offset, undo_strain_scale, STRAIN_SCALES};
    use crate::lab::compare::compare;
    use crate::lab::measured::{Measured, Metadata, Sample};

    fn logged() -> Measured {
        Measured {
            samples: (0..4)
                .map(|i| Sample {
                    time_s: None,
                    cycle: 0,
                    gamma_pct: 1.2 * i as f64,
                    tau_kpa: 10.0 * i as f64,
                    sigma_v_kpa: 120.0,
                    ru: None,
                    k: None,
                })
                .collect(),
            rings: Vec::new(),
            meta: Metadata {
                sigma_v0_kpa: Some(120.0),
                ..Metadata::default()
            },
        }
    }

    #[test]
    fn a_distortion_undone_gives_the_true_record_back() {
        let m = undo_strain_scale(&logged(), 1.2);
        assert!((m.samples[3].gamma_pct - 3.0).abs() < 1e-12);
        assert_eq!(m.samples[3].tau_kpa, 30.0);
        let m = undo_load_cell_offset(&logged(), 20.0);
        assert_eq!(m.samples[2].sigma_v_kpa, 100.0);
        assert_eq!(m.meta.sigma_v0_kpa, Some(100.0));
        // r_u from sigma'_v is unchanged by an offset read in sigma'_v0 too
        assert_eq!(m.ru(&m.samples[2]), 0.0);
    }

    #[test]
    fn a_known_distortion_is_fitted_back_through_compare() {
        // the true record, then logged with its strain 1.2 times too large and a load cell
        // 15 kPa high: undoing each by the value the minimiser finds gives the truth back
        let mut truth = logged();
        for (i, x) in truth.samples.iter_mut().enumerate() {
            x.tau_kpa = 30.0 * (1.0 - (-(i as f64) / 1.5).exp());
            x.sigma_v_kpa = 120.0 - 8.0 * i as f64;
        }
        let mut scaled = truth.clone();
        for x in &mut scaled.samples {
            x.gamma_pct *= 1.2;
        }
        let s = minimise(
            |v| compare(&undo_strain_scale(&scaled, v), &truth).error,
            STRAIN_SCALES.0,
            STRAIN_SCALES.1,
        );
        // a wrong sense (1/1.2 = 0.833) or a sqrt(1.2) would miss by far more
        assert!((s - 1.2).abs() < 0.01, "{s}");
        let offset = undo_load_cell_offset(&truth, -15.0);
        let c = minimise(
            |v| compare(&undo_load_cell_offset(&offset, v), &truth).error,
            -36.0,
            36.0,
        );
        assert!((c - 15.0).abs() < 0.1, "{c}");
    }

    #[test]
    fn the_minimum_is_found_between_the_grid_points_and_at_an_end() {
        let x = minimise(|x| (x - 1.234_567).powi(2), 0.5, 2.0);
        assert!((x - 1.234_567).abs() < 1e-6, "{x}");
        // off by a grid step of the 41 (0.0375) would fail: the golden section refines
        let x = minimise(|x| (x - 0.71).abs(), 0.5, 2.0);
        assert!((x - 0.71).abs() < 1e-4, "{x}");
        // a minimum beyond the range: its end
        let x = minimise(|x| (x - 5.0).powi(2), 0.5, 2.0);
        assert!((x - 2.0).abs() < 1e-9, "{x}");
    }

    #[test]
    fn a_rival_is_the_strongest_distortion_not_behind_the_effect_packing_by_packing() {
        use super::{rival, strongest, Distortion};
        let d = |name: &str, explained: f64, errors: Vec<f64>| Distortion {
            name: name.into(),
            value: 1.0,
            meaning: name.into(),
            errors,
            explained,
        };
        let top = crate::lab::ranking::Ranked {
            effect: "e".into(),
            explained: 0.5,
            estimate: Default::default(),
            why: String::new(),
            error: 0.1,
            ensemble_errors: vec![0.10, 0.11, 0.09],
            spread_misfit: None,
            log_density: None,
        };
        // the stronger one lies behind the effect on every packing by far more than their
        // spread; the weaker matches it
        let behind = d("behind", 0.6, vec![0.20, 0.22, 0.21]);
        let level = d("level", 0.45, vec![0.10, 0.12, 0.09]);
        let weak = d("weak", 0.2, vec![0.10, 0.11, 0.09]);
        let all = [behind, level, weak];
        assert_eq!(
            strongest(&all, 0.3).map(|d| d.name.as_str()),
            Some("behind")
        );
        assert_eq!(strongest(&all, 0.7).map(|d| d.name.as_str()), None);
        assert_eq!(
            rival(&top, &all, 0.3).map(|d| d.name.as_str()),
            Some("level")
        );
        // below the claim share nothing rivals
        assert!(rival(&top, &all, 0.5).is_none());
    }
}

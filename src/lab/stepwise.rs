//! More than one effect missing at once: diagnose, add the effect the diagnosis names at its
//! estimate, diagnose the rest again on top of it, and stop when the evidence stops rising.
//!
//! Each step is a whole diagnosis of the scenario with the effects named so far (its
//! baseline is the model with them, on the same packing seeds), so every later effect is
//! judged by what it adds on top of the earlier ones, on the ensemble, as the first was.
use super::diagnose::{diagnose, Diagnosis, CLAIM_SHARE};
use super::ensemble::borne_out;
use super::probe::Study;
use super::ranking::Ranked;
use crate::error::{Context, Result};
use serde::Serialize;
use std::collections::BTreeMap;

/// One effect a step named.
#[derive(Debug, Clone, Serialize)]
pub struct Named {
    /// Effect.
    pub effect: String,
    /// Its estimate in that step.
    pub estimate: BTreeMap<String, f64>,
    /// The scenario keys that add it at the estimate, as `--set` overrides.
    pub overrides: Vec<String>,
    /// Share of that step's baseline error it removes.
    pub explained: f64,
    /// The step's baseline log density (the effects named before it) and its own, on the
    /// step's ensemble.
    pub log_density: [Option<f64>; 2],
}

/// What the steps after the first found.
#[derive(Debug, Clone, Serialize)]
pub struct Stepwise {
    /// Effects asked for at most.
    pub asked: usize,
    /// The effects named, in order; the first is the first diagnosis' claim.
    pub named: Vec<Named>,
    /// The diagnoses on top of the effects named before each (the first diagnosis is the
    /// top level's).
    pub on_top: Vec<Diagnosis>,
    /// In words.
    pub verdict: String,
}

/// The candidate a diagnosis names as missing: the first judged, removing at least
/// [`CLAIM_SHARE`] of an error above the scatter between packings, and borne out by the
/// ensemble (`ensemble::borne_out`: lowering the error packing by packing, and raising the
/// log density of the measurements above the scenario's as it is where they lie inside its
/// spread, and not favoured as much by one of the scenario's own packings taken as the
/// measurements).
pub fn claimed(d: &Diagnosis) -> Option<&Ranked> {
    if d.baseline_error <= d.scatter {
        return None;
    }
    let r = d.ranking.first()?;
    let rivalled = super::distortion::rival(r, &d.distortions, CLAIM_SHARE).is_some();
    (r.explained >= CLAIM_SHARE && borne_out(r, &d.ensemble) && !rivalled).then_some(r)
}

/// Go on from `first` (the diagnosis of `study`) for up to `asked` effects in all:
/// `on_top(overrides, folder)` makes the study of the scenario with `overrides` added (the
/// effects named so far at their estimates) in a sub-folder of that name
/// (`on-top-of-A+B`), whose diagnosis is the next step.
pub fn go_on(
    study: &Study,
    first: &Diagnosis,
    asked: usize,
    mut on_top: impl FnMut(&[String], &str) -> Result<Study>,
) -> Result<Stepwise> {
    let mut named: Vec<Named> = Vec::new();
    let mut steps: Vec<Diagnosis> = Vec::new();
    let mut overrides: Vec<String> = Vec::new();
    loop {
        let d = steps.last().unwrap_or(first);
        let Some(r) = claimed(d) else { break };
        // each step's study is told what the steps before named (a knob lives in the
        // scenario's keys, not its [effects]), so it probes none of them again; one named
        // twice would revise its estimate and name nothing new
        if named.iter().any(|n| n.effect == r.effect) {
            break;
        }
        let info = study
            .catalogue
            .info(&r.effect)
            .with_context(|| format!("unknown effect `{}`", r.effect))?;
        let added = info.scenario_overrides(&r.estimate);
        named.push(Named {
            effect: r.effect.clone(),
            estimate: r.estimate.clone(),
            overrides: added.clone(),
            explained: r.explained,
            log_density: [d.ensemble.baseline_log_density, r.log_density],
        });
        if named.len() >= asked {
            break;
        }
        overrides.extend(added);
        let folder = format!("on-top-of-{}", names(&named).replace(" and ", "+"));
        let mut next = on_top(&overrides, &folder)
            .with_context(|| format!("the model with {}", names(&named)))?;
        next.named = named.iter().map(|n| n.effect.clone()).collect();
        steps.push(
            diagnose(&next)
                .with_context(|| format!("the diagnosis on top of {}", names(&named)))?,
        );
    }
    let verdict = in_words(&named, &steps, asked);
    Ok(Stepwise {
        asked,
        named,
        on_top: steps,
        verdict,
    })
}

fn names(named: &[Named]) -> String {
    let n: Vec<&str> = named.iter().map(|n| n.effect.as_str()).collect();
    n.join(" and ")
}

/// The steps in a sentence: each effect named, and why the search stopped.
fn in_words(named: &[Named], steps: &[Diagnosis], asked: usize) -> String {
    if named.is_empty() {
        return "no effect is named: the first diagnosis claims none".into();
    }
    let each: Vec<String> = named
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let ld = match n.log_density {
                [Some(a), Some(b)] => format!(", log density {a:.2} -> {b:.2}"),
                _ => String::new(),
            };
            let of = if i == 0 {
                "of the error"
            } else {
                "of what is left"
            };
            format!(
                "{} (removes {:.0} % {of}{ld})",
                n.effect,
                100.0 * n.explained
            )
        })
        .collect();
    let why = if named.len() >= asked {
        format!("{asked} effects asked for")
    } else {
        match steps.last() {
            Some(d) if claimed(d).is_some_and(|r| named.iter().any(|n| n.effect == r.effect)) => {
                format!(
                    "on top of them, the diagnosis names {} again (a revised estimate, not another effect)",
                    claimed(d).map_or("", |r| r.effect.as_str())
                )
            }
            Some(d) if named.len() == 1 => format!("on top of it, {}", d.verdict),
            Some(d) => format!("on top of them, {}", d.verdict),
            None => "nothing more".into(),
        }
    };
    format!("missing: {}; {why}", each.join(", then "))
}

#[cfg(test)]
mod tests {
    use super::{claimed, in_words, Named};
    use crate::lab::diagnose::Diagnosis;
    use crate::lab::ensemble::Judged;
    use crate::lab::ranking::Ranked;

    fn diagnosis(error: f64, scatter: f64, explained: f64, ld: [Option<f64>; 2]) -> Diagnosis {
        on_packings(error, scatter, explained, ld, vec![0.1; 3], None)
    }

    fn on_packings(
        error: f64,
        scatter: f64,
        explained: f64,
        ld: [Option<f64>; 2],
        errors: Vec<f64>,
        spread_misfit: Option<f64>,
    ) -> Diagnosis {
        Diagnosis {
            baseline_error: error,
            scatter,
            ranking: vec![Ranked {
                effect: "e".into(),
                explained,
                estimate: Default::default(),
                why: String::new(),
                error: error * (1.0 - explained),
                ensemble_errors: errors,
                spread_misfit,
                log_density: ld[1],
            }],
            unexplained: Vec::new(),
            ensemble: Judged {
                baseline_errors: vec![error; 3],
                packings: vec![1, 2, 3],
                baseline_spread_misfit: None,
                packing_misfits: Vec::new(),
                baseline_log_density: ld[0],
                grew_for: Vec::new(),
                undecided: Vec::new(),
                like_nothing_missing: None,
            },
            distortions: Vec::new(),
            verdict: String::new(),
            host_fails: Vec::new(),
            failed_runs: Vec::new(),
            reused_runs: 0,
            cluster: None,
        }
    }

    #[test]
    fn a_step_names_an_effect_only_where_its_evidence_rises() {
        let up = [Some(1.0), Some(2.0)];
        assert!(claimed(&diagnosis(0.3, 0.1, 0.5, up)).is_some());
        // within the scatter, or removing too little, or lowering the density: nothing
        assert!(claimed(&diagnosis(0.09, 0.1, 0.5, up)).is_none());
        assert!(claimed(&diagnosis(0.3, 0.1, 0.29, up)).is_none());
        assert!(claimed(&diagnosis(0.3, 0.1, 0.5, [Some(2.0), Some(1.5)])).is_none());
        // no density (fewer than three packings): the share decides
        assert!(claimed(&diagnosis(0.3, 0.1, 0.5, [None, None])).is_some());
        // one of the scenario's own packings favours it as much as the data: nothing
        let mut alike = diagnosis(0.3, 0.1, 0.5, up);
        alike.ensemble.like_nothing_missing = Some(alike.ranking[0].effect.clone());
        assert!(claimed(&alike).is_none());
        // the test made for another candidate says nothing of this one
        alike.ensemble.like_nothing_missing = Some("another".into());
        assert!(claimed(&alike).is_some());
        // the data far outside the candidate's spread (another effect still missing): its
        // errors, lower on every packing, decide, not its density
        let (down, far) = ([Some(2.0), Some(1.5)], Some(7.7));
        assert!(claimed(&on_packings(0.3, 0.1, 0.5, down, vec![0.1; 3], far)).is_some());
        // lower on average but higher on one packing: not borne out, whatever its density
        let erratic = vec![0.05, 0.05, 0.4];
        assert!(claimed(&on_packings(0.3, 0.1, 0.5, up, erratic.clone(), far)).is_none());
        assert!(claimed(&on_packings(0.3, 0.1, 0.5, up, erratic, Some(2.0))).is_none());
    }

    #[test]
    fn an_error_of_the_measurement_as_good_as_the_effect_keeps_it_unclaimed() {
        use crate::lab::distortion::Distortion;
        let up = [Some(1.0), Some(2.0)];
        let with = |errors: Vec<f64>, explained: f64| {
            let mut d = diagnosis(0.3, 0.1, 0.5, up);
            d.distortions = vec![Distortion {
                name: "strain_scale".into(),
                value: 1.2,
                meaning: String::new(),
                errors,
                explained,
            }];
            d
        };
        // as low as the effect's on every packing: the effect is not claimed
        assert!(claimed(&with(vec![0.1, 0.11, 0.09], 0.5)).is_none());
        // a little higher on some packings, lower on another: the packings cannot tell
        assert!(claimed(&with(vec![0.15, 0.08, 0.14], 0.4)).is_none());
        // behind the effect on every packing beyond their spread: claimed
        assert!(claimed(&with(vec![0.2, 0.21, 0.19], 0.33)).is_some());
        // removing too little to be a claim of its own: claimed
        assert!(claimed(&with(vec![0.1, 0.1, 0.1], 0.2)).is_some());
    }

    #[test]
    fn a_knob_named_again_is_said_to_be_revised_not_added() {
        let first = Named {
            effect: "e".into(),
            estimate: Default::default(),
            overrides: Vec::new(),
            explained: 0.5,
            log_density: [Some(1.0), Some(2.0)],
        };
        let again = diagnosis(0.3, 0.1, 0.5, [Some(2.0), Some(2.5)]);
        let v = in_words(&[first], &[again], 2);
        assert!(v.contains("names e again"), "{v}");
        assert!(
            v.starts_with("missing: e (removes 50 % of the error"),
            "{v}"
        );
    }
}

//! Diagnose's verdict in words: the effect named, the pair the ensemble cannot tell apart,
//! data outside every candidate's spread, or the misfit nothing in the catalogue explains.
use super::distortion::{rival, strongest, Distortion};
use super::ensemble::{not_borne_out, Judged};
use super::probe::Scored;
use super::ranking::Ranked;
use super::spread;

/// The share of the baseline error the first candidate must remove for the diagnosis to
/// name it as missing; below it, the verdict describes the unexplained misfit instead.
pub const CLAIM_SHARE: f64 = 0.3;

/// Where the baseline fails when nothing explains it well, and the verdict in words: the
/// pair the ensemble cannot tell apart named together, and data that no candidate comes near
/// on the ensemble (see [`outside`]) said to lie outside every candidate's spread.
pub(crate) fn verdict(
    ranking: &[Ranked],
    base: &Scored,
    scatter: f64,
    ensemble: &Judged,
    distortions: &[Distortion],
) -> (Vec<String>, String) {
    let e0 = base.error;
    let top = ranking.first().map_or(0.0, |r| r.explained);
    let rivalled = ranking
        .first()
        .and_then(|r| rival(r, distortions, CLAIM_SHARE));
    let unexplained: Vec<String> = if top < CLAIM_SHARE {
        base.comparison
            .fails_at
            .iter()
            .map(|f| f.note.clone())
            .collect()
    } else {
        Vec::new()
    };
    let verdict = match ranking.first() {
        _ if e0 <= scatter => format!(
            "the model as it is matches the measurements within the scatter between packings (error {e0:.3}, scatter {scatter:.3}): no effect is needed"
        ),
        Some(r) if r.explained >= CLAIM_SHARE && rivalled.is_some() => {
            let d = rivalled.expect("matched");
            format!(
                "cannot decide between {} (removes {:.0} % of the error) and an error of the measurement, {} (removes {:.0} % on the first {} packings): no effect is claimed; check the measurement first",
                r.effect,
                100.0 * r.explained,
                d.meaning,
                100.0 * d.explained,
                d.errors.len()
            )
        }
        Some(r) if r.explained >= CLAIM_SHARE => {
            let rivals: Vec<&str> = ensemble
                .undecided
                .iter()
                .filter(|p| p[0] == r.effect)
                .map(|p| p[1].as_str())
                .collect();
            let mut v = if rivals.is_empty() {
                format!(
                    "most likely missing: {} (removes {:.0} % of the error)",
                    r.effect,
                    100.0 * r.explained
                )
            } else {
                format!(
                    "most likely missing: {} (removes {:.0} % of the error), but the {} packings cannot tell it apart from {}",
                    r.effect,
                    100.0 * r.explained,
                    ensemble.packings.len(),
                    rivals.join(" or ")
                )
            };
            if let Some(why) = not_borne_out(r, ensemble) {
                v.push_str(&format!("; but the ensemble does not bear it out: {why}"));
            }
            if let Some(why) = outside(r, scatter) {
                v.push_str(&format!(
                    "; even so the data lie outside every candidate's spread ({why})"
                ));
            }
            v
        }
        Some(r) => format!(
            "no effect in the catalogue explains the error well (best: {}, {:.0} %){}; the unexplained misfit: {}{}",
            r.effect,
            100.0 * r.explained,
            match outside(r, scatter) {
                Some(why) => format!(": the data lie outside every candidate's spread (the best: {why})"),
                None => String::new(),
            },
            if unexplained.is_empty() { "spread over the whole test".to_string() } else { unexplained.join("; ") },
            match strongest(distortions, CLAIM_SHARE) {
                Some(d) => format!(
                    "; an error of the measurement matches it: {} (removes {:.0} % on the first {} packings)",
                    d.meaning,
                    100.0 * d.explained,
                    d.errors.len()
                ),
                None => String::new(),
            }
        ),
        None => "every catalogue effect is already in the scenario".into(),
    };
    (unexplained, verdict)
}

/// Why the data lie outside the best candidate's spread, when they do: the measurements
/// more than [`spread::OUTSIDE`] spreads of its ensemble from its mean response
/// (`spread::misfit`), or, where the ensemble gave no spread, its mean error on the packings
/// at least twice the scatter between packings.
fn outside(r: &Ranked, scatter: f64) -> Option<String> {
    let e = &r.ensemble_errors;
    let m = e.iter().sum::<f64>() / e.len().max(1) as f64;
    match r.spread_misfit {
        Some(z) => (z > spread::OUTSIDE).then(|| {
            format!(
                "{z:.1} of its ensemble's spreads from its mean response, its mean error on the packings {m:.3}"
            )
        }),
        None => (!e.is_empty() && m >= 2.0 * scatter).then(|| {
            format!("its mean error on the packings {m:.3}, the scatter between packings {scatter:.3}")
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::{outside, Ranked};

    fn judged(errors: Vec<f64>, spread_misfit: Option<f64>) -> Ranked {
        Ranked {
            effect: "e".into(),
            explained: 0.5,
            estimate: Default::default(),
            why: String::new(),
            error: 0.1,
            ensemble_errors: errors,
            spread_misfit,
            log_density: None,
        }
    }

    #[test]
    fn the_data_lie_outside_a_spread_only_past_three_of_them() {
        let scatter = 0.1;
        // the spread decides where there is one, whatever the mean error says
        assert!(outside(&judged(vec![0.5, 0.5, 0.5], Some(2.9)), scatter).is_none());
        let why = outside(&judged(vec![0.05, 0.05, 0.05], Some(3.2)), scatter).unwrap();
        assert!(why.contains("3.2 of its ensemble's spreads"), "{why}");
        // without a spread: twice the scatter in mean error
        assert!(outside(&judged(vec![0.19, 0.19], None), scatter).is_none());
        assert!(outside(&judged(vec![0.21, 0.21], None), scatter).is_some());
        // nothing judged on the ensemble: nothing said
        assert!(outside(&judged(Vec::new(), None), scatter).is_none());
    }

    /// A first candidate that removes 50 % of the error on average, but not packing by
    /// packing, is named with the ensemble's doubt beside it; one that does is named plainly.
    #[test]
    fn a_first_candidate_the_ensemble_does_not_bear_out_is_named_with_its_doubt() {
        use super::verdict;
        use crate::lab::ensemble::Judged;
        let base = crate::lab::probe::Scored {
            error: 0.3,
            comparison: crate::lab::compare::compare(&series(), &series()),
            samples: Vec::new(),
            rings: Vec::new(),
        };
        let ensemble = Judged {
            baseline_errors: vec![0.3, 0.3, 0.3],
            packings: vec![1, 2, 3],
            ..Judged::default()
        };
        let say = |errors: Vec<f64>| verdict(&[judged(errors, None)], &base, 0.1, &ensemble, &[]).1;
        let doubt = say(vec![0.05, 0.05, 0.35]);
        assert!(
            doubt.starts_with("most likely missing: e")
                && doubt.contains("the ensemble does not bear it out"),
            "{doubt}"
        );
        let plain = say(vec![0.14, 0.15, 0.16]);
        assert!(!plain.contains("bear it out"), "{plain}");
        assert!(!plain.contains("nothing missing"), "{plain}");
        // data one of the scenario's own packings could have made: named, not claimed
        let alike = Judged {
            like_nothing_missing: Some("e".into()),
            ..ensemble.clone()
        };
        let v = verdict(
            &[judged(vec![0.14, 0.15, 0.16], None)],
            &base,
            0.1,
            &alike,
            &[],
        )
        .1;
        assert!(
            v.starts_with("most likely missing: e")
                && v.contains(
                    "does not bear it out: data with nothing missing could look like these"
                ),
            "{v}"
        );
        // a strain scale that matches the data as well names no effect
        let scale = crate::lab::distortion::Distortion {
            name: "strain_scale".into(),
            value: 1.2,
            meaning: "the logged strain 1.200 times the true one".into(),
            errors: vec![0.15, 0.14, 0.16],
            explained: 0.5,
        };
        let judged_plain = judged(vec![0.14, 0.15, 0.16], None);
        let v = verdict(&[judged_plain], &base, 0.1, &ensemble, &[scale]).1;
        assert!(
            v.starts_with("cannot decide between e")
                && v.contains("the logged strain 1.200 times")
                && v.contains("no effect is claimed"),
            "{v}"
        );
    }

    fn series() -> crate::lab::measured::Measured {
        crate::lab::measured::Measured {
            samples: (0..5)
                .map(|i| crate::lab::measured::Sample {
                    time_s: None,
                    cycle: 0,
                    gamma_pct: i as f64,
                    tau_kpa: i as f64,
                    sigma_v_kpa: 100.0,
                    ru: None,
                    k: None,
                })
                .collect(),
            rings: Vec::new(),
            meta: Default::default(),
        }
    }
}

//! Diagnose's last round: the best candidates judged on an ensemble of packings.
//!
//! The probes run on the model's packing only, and a small specimen's response differs
//! between packings as much as an effect does: a candidate can come first there by the luck
//! of one packing. So the best few candidates run once more on the packings that measured
//! the scatter (the same packings for every candidate, so that two candidates differ by the
//! effect only), each packing at the value of the candidate the other packings choose
//! (`ensemble_runs`), and are ranked by how likely the measurements are as one more
//! packing of each: the log predictive density of the data under the candidate's ensemble
//! (`spread::log_density`), which charges both for a mean far from the data and for a spread
//! wide enough to cover anything. The density rewards a spread that covers data no candidate
//! comes near, so a candidate ranks first only if it also lowers the error of the scenario
//! as it is on the same packings beyond what they allow (the paired t-test), where another
//! does (one not yet shown to improve but ahead of the best by its density is grown for, as
//! more packings may show it to improve). Two candidates whose densities differ by less than
//! their jackknife over the packings allows (one-sided, 90 %) cannot be told apart on those
//! packings; the ensemble then grows, two packings a round (every judged candidate and the
//! scenario as it is on each) up to [`MAX_PACKINGS`], so that its size follows the scatter:
//! three packings where the best leads clearly, more where the packings' spread hides the
//! difference. A pair still undecided at the largest ensemble is named in the diagnosis, and
//! so is a pair whose order the measurements' own packing could have made (`mistakable`),
//! and a best whose gain over the scenario as it is one of the scenario's own packings
//! matches (data with nothing missing could look like the measurements).
//! Where the ensemble has fewer than three packings (runs failed) the mean error ranks, with
//! the paired t-test of the errors, packing by packing (the same jackknife of a mean).
use super::compare::Comparison;
use super::ensemble_runs::{candidate_run, on_packings, rows};
use super::mistakable::mistakable;
use super::probe::{Scored, Study, StudyRun};
use super::ranking::{FailedRun, ProbeRun, Ranked};
use super::spread;
use std::collections::{BTreeMap, BTreeSet};

/// How many of the best candidates the ensemble judges. The model's packing alone ranks them
/// for it, and on the lab box a drive friction hidden in a random draw came fourth there and
/// first once judged (docs/tutorial.md); each one more costs its runs on the first packings
/// and on every packing the ensemble grows by.
pub const JUDGED: usize = 4;

/// The most packings the ensemble grows to, the model's among them, while it cannot tell
/// the best candidate from another.
pub const MAX_PACKINGS: usize = 7;

/// Packings added a round while a pair is undecided.
const ADDED: usize = 2;

/// The ensemble's verdict on the best candidates.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Judged {
    /// The scenario as it is on each packing of the ensemble (the model's first).
    pub baseline_errors: Vec<f64>,
    /// The ensemble's packing seeds (the model's first).
    pub packings: Vec<u64>,
    /// How far the measurements lie from the scenario as it is, in units of its ensemble's
    /// spread and the noise (`spread::misfit`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub baseline_spread_misfit: Option<f64>,
    /// The yardstick for it: each packing of the scenario as it is against the others, in the
    /// same units (`spread::packing_misfits`), in the order of `packings`. Measurements no
    /// further than these could be one more packing; on a small host one packing may lie
    /// several spreads from the rest.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub packing_misfits: Vec<f64>,
    /// The log predictive density of the measurements under the scenario as it is on the
    /// ensemble (`spread::log_density`), against which each judged candidate's is its gain.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub baseline_log_density: Option<f64>,
    /// The pairs the first packings could not tell apart, for which the ensemble grew (empty
    /// when the first packings decided).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub grew_for: Vec<[String; 2]>,
    /// Pairs of candidates the ensemble cannot tell apart, the better first.
    pub undecided: Vec<[String; 2]>,
    /// The best candidate, where data with nothing missing could favour it as much as the
    /// measurements do: one of the scenario's own packings, taken as the measurements
    /// against the best's ensemble and the scenario's without it, gains as much from the best
    /// (`mistakable`, the scenario as it is the other candidate). The ensemble then does not
    /// bear it out ([`not_borne_out`]): its evidence is what one more packing of the scenario
    /// gives. None where the measurements lie further than [`spread::OUTSIDE`] spreads from
    /// the scenario's packings.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub like_nothing_missing: Option<String>,
}

/// Each judged candidate's errors (by its index in the ranking), packing by packing in the
/// order of [`Judged::packings`].
type Errors = BTreeMap<usize, Vec<f64>>;

/// What the ensemble's runs gave so far, compared with the measurements packing by packing
/// in the order of [`Judged::packings`]: each judged candidate's (by its index in the
/// ranking) and the scenario as it is.
struct Members {
    candidates: BTreeMap<usize, Vec<Comparison>>,
    base: Vec<Comparison>,
    /// Which values each candidate ran at on the first packings (`ensemble_runs`), in words.
    notes: BTreeMap<usize, String>,
}

impl Members {
    /// The judged candidates' errors, read from their comparisons.
    fn errors(&self) -> Errors {
        self.candidates
            .iter()
            .map(|(&i, c)| (i, c.iter().map(|x| x.error).collect()))
            .collect()
    }

    /// The judged candidates that improve on the scenario as it is ([`improving`]).
    fn improving(&self) -> BTreeSet<usize> {
        improving(
            &self.errors(),
            &self.base.iter().map(|c| c.error).collect::<Vec<_>>(),
        )
    }
}

fn mean(e: &[f64]) -> f64 {
    e.iter().sum::<f64>() / e.len().max(1) as f64
}

/// A candidate's standing on the ensemble, higher better, with its jackknife replicates
/// (the standing with each packing left out in turn).
#[derive(Debug, Clone, PartialEq)]
struct Standing {
    value: f64,
    replicates: Vec<f64>,
}

impl Standing {
    /// The mean error negated, its replicates the means with one packing left out (whose
    /// jackknife is the paired t-test's standard error).
    fn of_errors(e: &[f64]) -> Standing {
        let n = e.len();
        let sum: f64 = e.iter().sum();
        Standing {
            value: -mean(e),
            replicates: if n < 2 {
                Vec::new()
            } else {
                e.iter().map(|x| -(sum - x) / (n - 1) as f64).collect()
            },
        }
    }
}

/// Each judged candidate's standing: its log predictive density where every candidate has
/// one with its replicates (three packings or more), else its mean error.
fn standings(m: &Members) -> BTreeMap<usize, Standing> {
    let density: Option<BTreeMap<usize, Standing>> = m
        .candidates
        .iter()
        .map(|(&i, c)| {
            let members: Vec<&Comparison> = c.iter().collect();
            Some((
                i,
                Standing {
                    value: spread::log_density(&members)?,
                    replicates: spread::log_density_left_out(&members)?,
                },
            ))
        })
        .collect();
    density.unwrap_or_else(|| {
        m.errors()
            .into_iter()
            .map(|(i, e)| (i, Standing::of_errors(&e)))
            .collect()
    })
}

/// The judged candidates (their `errors`, packing by packing) whose errors lie below the scenario's as it is on the same packings
/// (`base`) by more than the packings allow (the paired t-test, one-sided 90 %); every candidate where
/// the test cannot be made (fewer than two packings, or not the baseline's).
///
/// The density alone can put first a candidate whose packings disagree so much that their
/// spread covers the data, though it lowers the error on some packings and raises it on
/// others: the measurements are then likely under it only because nothing is unlikely under
/// it. Such a candidate does not show the data one more packing of it; it shows the packings
/// too unsettled by it to say. So a candidate ranks first only if it improves on the scenario
/// as it is, packing by packing, where any other does.
fn improving(errors: &Errors, base: &[f64]) -> BTreeSet<usize> {
    errors
        .iter()
        .filter(|(_, e)| improves(e, base))
        .map(|(&i, _)| i)
        .collect()
}

/// Whether a candidate's `errors` on the ensemble's packings lie below the scenario's as it
/// is (`base`, the same packings in the same order) by more than the packings allow (the
/// paired t-test, one-sided 90 %); true where the test cannot be made (fewer than two
/// packings, or not the baseline's).
pub fn improves(errors: &[f64], base: &[f64]) -> bool {
    errors.len() != base.len()
        || errors.len() < 2
        || apart(&Standing::of_errors(errors), &Standing::of_errors(base))
}

/// Whether the ensemble bears out candidate `r` against the scenario as it is (`judged`): its
/// errors below the scenario's packing by packing beyond what the packings allow
/// ([`improving`], where that test can be made), its log density above the scenario's
/// where the data lie inside its spread, and no one of the scenario's own packings favouring
/// it as much as the data do ([`Judged::like_nothing_missing`]). Further out ([`spread::OUTSIDE`]) something else is
/// missing too: a candidate that is part of the answer then misses by what is still missing,
/// and its packings, agreeing with each other, make the data less likely than the scenario's
/// wider spread does, so its density is no evidence against it.
pub fn borne_out(r: &Ranked, judged: &Judged) -> bool {
    not_borne_out(r, judged).is_none()
}

/// Why the ensemble does not bear out candidate `r` ([`borne_out`]), in words; `None` where
/// it does.
pub fn not_borne_out(r: &Ranked, judged: &Judged) -> Option<String> {
    if !improves(&r.ensemble_errors, &judged.baseline_errors) {
        return Some(format!(
            "its errors on the {} packings are not lower than the scenario's as it is beyond what the packings allow",
            r.ensemble_errors.len()
        ));
    }
    let inside = r.spread_misfit.is_none_or(|z| z <= spread::OUTSIDE);
    match (r.log_density, judged.baseline_log_density) {
        (Some(l), Some(l0)) if inside && l <= l0 => Some(format!(
            "the data lie inside its spread, yet are no more likely under it than under the scenario as it is (log density {l0:.2} -> {l:.2})"
        )),
        _ if judged.like_nothing_missing.as_ref() == Some(&r.effect) => Some(format!(
            "data with nothing missing could look like these: one of the scenario's own {} packings, taken as the measurements, favours it over the scenario as it is as much as they do",
            judged.packings.len()
        )),
        _ => None,
    }
}

/// `among` best first: those that improve on the scenario as it is (see [`improving`]) by
/// their standing, then the rest by theirs.
fn by_standing(
    s: &BTreeMap<usize, Standing>,
    improve: &BTreeSet<usize>,
    among: &[usize],
) -> Vec<usize> {
    let mut order: Vec<usize> = among.to_vec();
    order.sort_by(|a, b| {
        improve
            .contains(b)
            .cmp(&improve.contains(a))
            .then(s[b].value.total_cmp(&s[a].value))
    });
    order
}

/// Run the best [`JUDGED`] candidates of `ranking` that explain anything on every packing of
/// the ensemble (`seeds`, beside the model's; `baseline` is the scenario as it is on the
/// model's packing and then on each of them): each at its estimate and halfway to its
/// nearest probes (`by_effect`) either side of it, each packing taking the value the others
/// choose, the value chosen on all of them becoming the estimate ([`on_packings`]). Then grow the ensemble while the best cannot be
/// told from another (every judged candidate on each packing added), and rank them first
/// ([`by_standing`]), their share recomputed on the ensemble's means. A value with a failed
/// run on a first packing is left out, and a candidate with no value left keeps its place
/// from the model's packing; a packing added later on which a run fails is left out; each
/// failure is reported.
pub fn judge(
    study: &Study,
    ranking: &mut Vec<Ranked>,
    (seeds, by_effect): (&[u64], &BTreeMap<String, Vec<ProbeRun>>),
    baseline: &[Scored],
    scatter: f64,
    failed: &mut Vec<FailedRun>,
) -> Judged {
    let mut packings = vec![study.model_seed()];
    packings.extend(seeds);
    let mut judged = Judged {
        packings: packings.clone(),
        ..Judged::default()
    };
    let chosen: Vec<usize> = (0..ranking.len())
        .filter(|&i| ranking[i].explained > 0.0)
        .take(JUDGED)
        .collect();
    let mut m = Members {
        candidates: BTreeMap::new(),
        base: baseline.iter().map(|b| b.comparison.clone()).collect(),
        notes: BTreeMap::new(),
    };
    if packings.len() >= 2 && !chosen.is_empty() {
        let e0 = baseline[0].error;
        let ran = on_packings(study, ranking, &chosen, &packings, (by_effect, e0), failed);
        for (i, on) in ran {
            // the value chosen on all the first packings is the estimate the packings added
            // later run at, and the one the diagnosis reports
            ranking[i].estimate = on.estimate;
            m.candidates.insert(i, on.comparisons);
            m.notes.insert(i, on.note);
        }
    }
    // fresh packing seeds for the ensemble to grow by: past the first three of the study's
    // sequence (the model's and the scatter packings, whichever of them ran)
    let mut fresh = study
        .ensemble_seeds(3 + 4 * MAX_PACKINGS)
        .into_iter()
        .skip(3)
        .filter(|s| !packings.contains(s));
    let all: Vec<usize> = m.candidates.keys().copied().collect();
    let mut group = contenders(&standings(&m), &m.improving(), &all);
    for &other in group.iter().skip(1) {
        judged.grew_for.push([
            ranking[group[0]].effect.clone(),
            ranking[other].effect.clone(),
        ]);
    }
    // every judged candidate runs on the packings added, so that all are judged on the same
    // ensemble; it stops growing when the best stands apart from every other
    while group.len() > 1 && judged.packings.len() < MAX_PACKINGS {
        if !grow(study, ranking, &mut fresh, &mut judged, &mut m, failed) {
            break;
        }
        group = contenders(&standings(&m), &m.improving(), &all);
    }
    let errors = m.errors();
    let standing = standings(&m);
    let improve = m.improving();
    judged.baseline_errors = m.base.iter().map(|c| c.error).collect();
    let base: Vec<&Comparison> = m.base.iter().collect();
    judged.baseline_spread_misfit = spread::misfit(&base);
    judged.packing_misfits = spread::packing_misfits(&base).unwrap_or_default();
    judged.baseline_log_density = spread::log_density(&base);
    score(ranking, &m, &errors, &judged, scatter);
    // the judged candidates first, by their standing; the rest as they were
    let order = by_standing(&standing, &improve, &all);
    // pairs the ensemble cannot tell apart: each against the best, among those that improve
    // on the scenario as it is where the best does; apart on the ensemble's packings, and
    // apart for the measurements' own packing too (`mistakable`)
    if let Some(&best) = order.first() {
        for &other in order.iter().skip(1) {
            if improve.contains(&best) && !improve.contains(&other) {
                break;
            }
            let alike = mistakable(&m.candidates[&best], &m.candidates[&other]);
            if alike || !apart(&standing[&best], &standing[&other]) {
                judged
                    .undecided
                    .push([ranking[best].effect.clone(), ranking[other].effect.clone()]);
            }
        }
        // data further than that from the scenario's own packings are no packing of it
        let inside = (judged.baseline_spread_misfit).is_none_or(|z| z <= spread::OUTSIDE);
        if inside && mistakable(&m.candidates[&best], &m.base) {
            judged.like_nothing_missing = Some(ranking[best].effect.clone());
        }
    }
    let first = order.iter().map(|&i| ranking[i].clone());
    let rest = (0..ranking.len())
        .filter(|i| !errors.contains_key(i))
        .map(|i| ranking[i].clone());
    *ranking = first.chain(rest).collect();
    judged
}

/// Each judged candidate's share, reason, errors, spread misfit and log density on the
/// ensemble (`errors` its errors packing by packing, `judged` the scenario's as it is).
fn score(ranking: &mut [Ranked], m: &Members, errors: &Errors, judged: &Judged, scatter: f64) {
    let e0 = mean(&judged.baseline_errors);
    for (&i, e) in errors {
        let r = &mut ranking[i];
        let mean_e = mean(e);
        r.explained = super::ranking::share_removed(e0, mean_e, scatter);
        let members: Vec<&Comparison> = m.candidates[&i].iter().collect();
        r.spread_misfit = spread::misfit(&members);
        r.log_density = spread::log_density(&members);
        let density = match (r.log_density, judged.baseline_log_density) {
            (Some(l), Some(l0)) => format!(", log density {l0:.2} -> {l:.2}"),
            _ => String::new(),
        };
        let values = match m.notes.get(&i) {
            Some(n) if !n.is_empty() => format!(" ({n})"),
            _ => String::new(),
        };
        r.why = format!(
            "on {} packings, at its estimate{values}: error {e0:.3} -> {mean_e:.3} (each {}){density}{}. {}",
            e.len(),
            e.iter()
                .map(|x| format!("{x:.3}"))
                .collect::<Vec<_>>()
                .join(", "),
            r.spread_misfit.map_or(String::new(), |z| format!(
                "; the data lie {z:.1} spreads from its ensemble's mean"
            )),
            r.why
        );
        r.ensemble_errors = e.clone();
    }
}

/// Among candidates `among`, the best (see [`by_standing`]) and those the packings cannot
/// tell from it: as likely by their standing and, where the best improves on the scenario as
/// it is, improving too; or not yet shown to improve but ahead of the best by their standing,
/// which more packings may show to improve. The best alone when every other is apart.
fn contenders(
    s: &BTreeMap<usize, Standing>,
    improve: &BTreeSet<usize>,
    among: &[usize],
) -> Vec<usize> {
    let order = by_standing(s, improve, among);
    let Some(&best) = order.first() else {
        return Vec::new();
    };
    let mut group = vec![best];
    group.extend(order.iter().skip(1).filter(|&o| {
        if improve.contains(&best) && !improve.contains(o) {
            s[o].value > s[&best].value
        } else {
            !apart(&s[&best], &s[o])
        }
    }));
    group
}

/// One round of growth: the scenario as it is and every judged candidate on up to [`ADDED`]
/// fresh packings; a packing on which every run succeeded joins the ensemble (its
/// comparisons appended), one with a failed run is left out and the failure reported.
/// Whether any packing joined.
fn grow(
    study: &Study,
    ranking: &[Ranked],
    fresh: &mut impl Iterator<Item = u64>,
    judged: &mut Judged,
    m: &mut Members,
    failed: &mut Vec<FailedRun>,
) -> bool {
    let room = MAX_PACKINGS - judged.packings.len();
    let seeds: Vec<u64> = fresh.take(ADDED.min(room)).collect();
    let group: Vec<usize> = m.candidates.keys().copied().collect();
    let mut runs = Vec::new();
    for &s in &seeds {
        runs.push(StudyRun::Packing { seed: s });
        runs.extend(group.iter().map(|&i| candidate_run(study, &ranking[i], s)));
    }
    let mut joined = false;
    for (&s, row) in seeds
        .iter()
        .zip(rows(study, &runs, group.len() + 1, failed))
    {
        let Some(row) = row else { continue };
        let mut row = row.into_iter();
        judged.packings.push(s);
        m.base.push(row.next().expect("the scenario as it is"));
        for (i, c) in group.iter().zip(row) {
            m.candidates.get_mut(i).expect("a judged candidate").push(c);
        }
        joined = true;
    }
    joined
}

/// Whether errors `better`, packing by packing, are lower than `worse` beyond what the
/// packings allow ([`apart`] on their mean errors: the paired t-test).
pub(crate) fn ahead(better: &[f64], worse: &[f64]) -> bool {
    apart(&Standing::of_errors(better), &Standing::of_errors(worse))
}

/// Whether the packings put `better` ahead of `worse`: the difference of their standings
/// above its one-sided 90 % bound of zero, its standard error the jackknife's over the
/// packings they share (sqrt((n - 1) / n sum (d_i - mean d)^2) of the replicates'
/// differences d_i; for mean errors, the paired t-test).
fn apart(better: &Standing, worse: &Standing) -> bool {
    let d: Vec<f64> = better
        .replicates
        .iter()
        .zip(&worse.replicates)
        .map(|(a, b)| a - b)
        .collect();
    let n = d.len();
    if n < 2 {
        return false;
    }
    let dm = d.iter().sum::<f64>() / n as f64;
    let se = ((n - 1) as f64 / n as f64 * d.iter().map(|x| (x - dm).powi(2)).sum::<f64>()).sqrt();
    let gap = better.value - worse.value;
    let t = super::student::upper_quantile(n - 1, 0.10);
    gap > 0.0 && gap > t * se
}

#[cfg(test)]
mod tests {
    use super::{apart, by_standing, contenders, improving, Standing};
    use std::collections::{BTreeMap, BTreeSet};

    /// Whether a candidate whose errors are `d` worse, packing by packing, than another's is
    /// apart from it (the paired t-test on the errors).
    fn behind_by(d: &[f64]) -> bool {
        let zero = vec![0.0; d.len()];
        apart(&Standing::of_errors(&zero), &Standing::of_errors(d))
    }

    #[test]
    fn paired_differences_are_apart_only_beyond_their_spread() {
        // the same lead on every packing: apart
        assert!(behind_by(&[0.1, 0.12, 0.11]));
        // a lead on one packing, a loss on another: not apart
        assert!(!behind_by(&[0.3, -0.1, 0.05]));
        // one packing cannot tell
        assert!(!behind_by(&[0.5]));
        // a mean lead of 0.1 with a spread of 0.05 on 3 packings: t = 3.46 > 1.886
        assert!(behind_by(&[0.05, 0.1, 0.15]));
        // the same spread around a lead of 0.04: t = 1.39, not apart
        assert!(!behind_by(&[-0.01, 0.04, 0.09]));
        // the worse never apart ahead of the better
        assert!(!behind_by(&[-0.1, -0.12, -0.11]));
    }

    #[test]
    fn log_densities_are_apart_beyond_their_jackknife() {
        let at = |value: f64, replicates: [f64; 3]| Standing {
            value,
            replicates: replicates.to_vec(),
        };
        let best = at(1.0, [1.0, 1.2, 0.8]);
        // the same gap of 0.5 with every packing left out: no spread, apart
        assert!(apart(&best, &at(0.5, [0.5, 0.7, 0.3])));
        // replicate gaps 0.5, 0.1, 0.9: jackknife se sqrt(2/3 0.32) = 0.46, and
        // 0.5 < 1.886 x 0.46
        assert!(!apart(&best, &at(0.5, [0.5, 1.1, -0.1])));
        // scaled down four times the spread: se 0.115, 0.5 > 0.218
        assert!(apart(&best, &at(0.5, [0.5, 0.8, 0.2])));
    }

    #[test]
    fn the_ensemble_grows_only_for_those_it_cannot_tell_from_the_best() {
        let errors: BTreeMap<usize, Standing> = [
            (0, vec![0.20, 0.22, 0.21]),
            // behind the best by 0.1 on every packing: apart
            (1, vec![0.30, 0.32, 0.31]),
            // ahead on one packing, behind on two: not apart
            (2, vec![0.15, 0.30, 0.25]),
        ]
        .into_iter()
        .map(|(i, e)| (i, Standing::of_errors(&e)))
        .collect();
        assert_eq!(
            contenders(&errors, &BTreeSet::new(), &[0, 1, 2]),
            vec![0, 2]
        );
        // the best is the lowest mean, whatever the order asked in
        assert_eq!(
            contenders(&errors, &BTreeSet::new(), &[2, 1, 0]),
            vec![0, 2]
        );
        // every other apart: the best alone, and the ensemble stops growing
        assert_eq!(contenders(&errors, &BTreeSet::new(), &[0, 1]), vec![0]);
        assert!(contenders(&errors, &BTreeSet::new(), &[]).is_empty());
    }

    #[test]
    fn a_candidate_that_does_not_improve_on_every_packing_ranks_behind_one_that_does() {
        // lab-box data with a drive friction and a vertical compliance hidden at once: the
        // cap rotation lock lowers the error on three packings and raises it on two, its
        // spread covering the data (log density -1.24); the compliance lowers it on all five
        // (log density -3.08)
        let base = [1.127, 1.188, 0.808, 0.965, 1.227];
        let errors = BTreeMap::from([
            (0, vec![0.793, 0.267, 1.445, 1.772, 0.219]),
            (1, vec![0.283, 0.320, 0.346, 0.283, 0.320]),
            (2, vec![0.462, 0.531, 0.529, 0.582, 0.454]),
        ]);
        let improve = improving(&errors, &base);
        assert_eq!(improve, BTreeSet::from([1, 2]));
        let density: BTreeMap<usize, Standing> = [(0, -1.24), (1, -3.08), (2, -5.29)]
            .into_iter()
            .map(|(i, v)| {
                let replicates = vec![v; 5];
                (
                    i,
                    Standing {
                        value: v,
                        replicates,
                    },
                )
            })
            .collect();
        assert_eq!(by_standing(&density, &improve, &[0, 1, 2]), vec![1, 2, 0]);
        // more packings may yet show the rotation lock to improve: it contends with the best
        assert_eq!(contenders(&density, &improve, &[0, 1, 2]), vec![1, 0]);
        // where none improves, or all do, the density alone ranks
        assert_eq!(
            by_standing(&density, &BTreeSet::new(), &[0, 1, 2]),
            vec![0, 1, 2]
        );
        // a candidate that lowers the error by a little on every packing improves; one
        // whose test cannot be made (a packing short) is given the benefit
        let small = BTreeMap::from([
            (0, base.iter().map(|e| e - 0.01).collect::<Vec<_>>()),
            (1, vec![0.5; 4]),
            (2, base.to_vec()),
        ]);
        assert_eq!(improving(&small, &base), BTreeSet::from([0, 1]));
    }
}

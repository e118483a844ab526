//! The plots of a run's page, a function per group: the boundary channels, the stress path
//! and r_u per cycle, the ring profiles, inside the specimen, the quasi-static checks, and
//! the lab workflow's ranking and error history.
use super::plot::{Chart, Kind, Series};
use super::{fails_for, measured_xy, ru_per_cycle, Inputs, Pick, Table};
use crate::lab::compare::Comparison;
use crate::lab::measured::{self, Measured};
use crate::Result;
use std::path::Path;

/// What the plots of one run are drawn from.
pub(super) struct Sources<'a> {
    pub run: &'a Path,
    pub shear: &'a Table,
    pub base: Option<&'a Table>,
    pub measured: Option<&'a Measured>,
    pub comparison: Option<&'a Option<Comparison>>,
    pub summary: Option<&'a serde_json::Value>,
}

/// tau, sigma'_v, r_u and the stress ratio against strain, with the measurements and the
/// baseline overlaid and the misfit ranges shaded.
pub(super) fn boundary(src: &Sources, cyclic: bool) -> Vec<Chart> {
    let (shear, m) = (src.shear, src.measured);
    let base = src.base;
    let none = None;
    let comparison = src.comparison.unwrap_or(&none);
    let mut charts = Vec::new();
    // the boundary channels, with the measurements and the baseline overlaid
    let channel = |id: &str,
                   title: &str,
                   ylab: &str,
                   y: &dyn Fn(&Table) -> Vec<(f64, f64)>,
                   my: Option<Pick>,
                   fails: &str| {
        let mut c = Chart::new(id, title, "shear strain gamma (%)", ylab).with(Series::new(
            "simulation",
            y(shear),
            0,
            Kind::Line,
        ));
        if let Some(b) = base {
            c = c.with(Series::new("before calibration", y(b), 7, Kind::Dashed));
        }
        if let (Some(m), Some(my)) = (m, my) {
            c = c.with(Series::new(
                "measured",
                measured_xy(m, my),
                1,
                Kind::Markers,
            ));
        }
        c.shade = fails_for(comparison, fails);
        c
    };
    let tau = |t: &Table| t.xy("gamma_pct", "tau_kpa");
    // the stress ratio where sigma'_v is at least 2 % of its largest value (near zero
    // stress the ratio is noise)
    let ratio = |t: &Table| {
        let floor = 0.02 * t.col("sigma_v_kpa").iter().cloned().fold(0.0, f64::max);
        t.col("gamma_pct")
            .iter()
            .zip(t.col("tau_kpa").iter().zip(t.col("sigma_v_kpa")))
            .filter(|(_, (_, s))| **s > floor)
            .map(|(g, (t, s))| (*g, t / s))
            .collect()
    };
    charts.push(channel(
        "tau-gamma",
        if cyclic {
            "Shear stress: cyclic loops"
        } else {
            "Shear stress"
        },
        "tau (kPa)",
        &tau,
        Some(&|s| (s.gamma_pct, s.tau_kpa)),
        "tau",
    ));
    charts.push(channel(
        "sigma-gamma",
        "Vertical effective stress",
        "sigma'_v (kPa)",
        &|t| t.xy("gamma_pct", "sigma_v_kpa"),
        Some(&|s| (s.gamma_pct, s.sigma_v_kpa)),
        "sigma_v",
    ));
    let m_ru = m.map(|m| {
        let sv0 = m.sigma_v0();
        move |s: &measured::Sample| (s.gamma_pct, s.ru.unwrap_or((sv0 - s.sigma_v_kpa) / sv0))
    });
    charts.push(channel(
        "ru-gamma",
        "Pore pressure ratio (constant volume)",
        "r_u",
        &|t| t.xy("gamma_pct", "ru"),
        m_ru.as_ref()
            .map(|f| f as &dyn Fn(&measured::Sample) -> (f64, f64)),
        "ru",
    ));
    charts.push(channel(
        "stress-ratio",
        "Stress ratio",
        "tau / sigma'_v",
        &ratio,
        Some(&|s| {
            let floor = 0.02 * m.map(|m| m.sigma_v0()).unwrap_or(0.0);
            (
                s.gamma_pct,
                if s.sigma_v_kpa > floor {
                    s.tau_kpa / s.sigma_v_kpa
                } else {
                    f64::NAN
                },
            )
        }),
        "none",
    ));
    charts
}

/// The stress path, and in a cyclic test the largest r_u of each cycle.
pub(super) fn path_and_cycles(src: &Sources, cyclic: bool) -> Vec<Chart> {
    let (shear, m) = (src.shear, src.measured);
    let mut charts = Vec::new();
    let mut path =
        Chart::new("stress-path", "Stress path", "sigma'_v (kPa)", "tau (kPa)").with(Series::new(
            "simulation",
            shear.xy("sigma_v_kpa", "tau_kpa"),
            0,
            Kind::Line,
        ));
    if let Some(m) = m {
        path = path.with(Series::new(
            "measured",
            measured_xy(m, |s| (s.sigma_v_kpa, s.tau_kpa)),
            1,
            Kind::Markers,
        ));
    }
    charts.push(path);
    if cyclic {
        let mut c = Chart::new(
            "ru-cycles",
            "Pore pressure ratio per cycle (largest in each)",
            "cycle",
            "r_u",
        )
        .with(Series::new(
            "simulation",
            ru_per_cycle(shear.col("cycle"), shear.col("ru")),
            0,
            Kind::LineMarkers,
        ));
        if let Some(m) = m.filter(|m| m.is_cyclic()) {
            let sv0 = m.sigma_v0();
            let cyc: Vec<f64> = m.samples.iter().map(|s| s.cycle as f64).collect();
            let ru: Vec<f64> = m
                .samples
                .iter()
                .map(|s| s.ru.unwrap_or((sv0 - s.sigma_v_kpa) / sv0))
                .collect();
            c = c.with(Series::new(
                "measured",
                ru_per_cycle(&cyc, &ru),
                1,
                Kind::LineMarkers,
            ));
        }
        charts.push(c);
    }

    charts
}

/// The measured rings at the logged strain nearest `g`, as (ux, z) from the bottom up: z as
/// measured, else the run's height of the same ring (`run_z`, by ring number); empty where
/// nothing was measured.
fn measured_profile(
    m: Option<&Measured>,
    g: f64,
    run_z: &std::collections::BTreeMap<u32, f64>,
) -> Vec<(f64, f64)> {
    let Some(rings) = m.map(|m| &m.rings).filter(|r| !r.is_empty()) else {
        return Vec::new();
    };
    let near = rings
        .iter()
        .map(|r| r.gamma_pct)
        .min_by(|a, b| (a - g).abs().total_cmp(&(b - g).abs()))
        .unwrap_or(g);
    let mut pts: Vec<(f64, f64)> = rings
        .iter()
        .filter(|r| r.gamma_pct.to_bits() == near.to_bits())
        .filter_map(|r| {
            let z = r.z_mm.or_else(|| run_z.get(&r.ring).copied())?;
            Some((r.ux_mm, z))
        })
        .collect();
    pts.sort_by(|a, b| a.1.total_cmp(&b.1));
    pts
}

/// Ring displacement profiles at a quarter, half and all of the largest strain, with the
/// measured rings where the measurements have them.
pub(super) fn ring_profiles(src: &Sources) -> Result<Option<Chart>> {
    let (run, summary) = (src.run, src.summary);
    if run.join("rings.csv").exists() {
        let rings = Table::read(&run.join("rings.csv"))?;
        let h_mm = summary
            .as_ref()
            .and_then(|s| s["height_m"].as_f64())
            .unwrap_or(0.0)
            * 1e3;
        let times = rings.col("time_s");
        let gam = rings.col("gamma_pct");
        let gmax = gam.iter().cloned().fold(0.0f64, |a, b| a.max(b.abs()));
        // the thin rings by number, for the heights of measured rings logged without them
        let thin = match src.measured {
            Some(m) if !m.rings.is_empty() => crate::lab::rings::read_run(run)?,
            _ => Vec::new(),
        };
        let mut c = Chart::new(
            "ring-profiles",
            "Ring displacement profiles",
            "ux (mm)",
            "height z (mm)",
        );
        if gmax > 0.0 && h_mm > 0.0 {
            for (k, frac) in [0.25, 0.5, 1.0].iter().enumerate() {
                let want = frac * gmax;
                let Some(t) = times
                    .iter()
                    .zip(gam)
                    .min_by(|a, b| {
                        (a.1.abs() - want)
                            .abs()
                            .total_cmp(&(b.1.abs() - want).abs())
                    })
                    .map(|p| *p.0)
                else {
                    continue;
                };
                let mut pts: Vec<(f64, f64)> = Vec::new();
                let mut g = 0.0;
                for i in 0..rings.rows {
                    if times[i] == t {
                        pts.push((rings.col("ux_mm")[i], rings.col("z_mm")[i]));
                        g = gam[i];
                    }
                }
                pts.sort_by(|a, b| a.1.total_cmp(&b.1));
                let run_z = thin
                    .iter()
                    .filter(|r| r.time_s == Some(t))
                    .filter_map(|r| Some((r.ring, r.z_mm?)))
                    .collect();
                let measured = measured_profile(src.measured, g, &run_z);
                if !measured.is_empty() {
                    c = c.with(Series::new(
                        &format!("measured rings at gamma {g:.2} %"),
                        measured,
                        k,
                        Kind::Markers,
                    ));
                }
                let cap = g / 100.0 * h_mm;
                c = c
                    .with(Series::new(
                        &format!("rings at gamma {g:.2} %"),
                        pts,
                        k,
                        Kind::LineMarkers,
                    ))
                    .with(Series::new(
                        &format!("ideal simple shear at {g:.2} %"),
                        vec![(cap, 0.0), (0.0, h_mm)],
                        k,
                        Kind::Dashed,
                    ));
            }
        }
        if c.points() > 0 {
            return Ok(Some(c));
        }
    }
    Ok(None)
}

/// MS1 against the boundary, and the non-uniformity over MS1-MS13.
pub(super) fn inside(src: &Sources) -> Result<Vec<Chart>> {
    let (run, shear) = (src.run, src.shear);
    let mut charts = Vec::new();
    if run.join("ms.csv").exists() {
        let ms = Table::read(&run.join("ms.csv"))?;
        let pick = |col: &str| -> Vec<(f64, f64)> {
            (0..ms.rows)
                .filter(|&i| ms.col("ms")[i] == 1.0)
                .map(|i| (ms.col("gamma_pct")[i], ms.col(col)[i]))
                .collect()
        };
        charts.push(
            Chart::new(
                "ms1-boundary",
                "Core (MS1) against the boundary",
                "shear strain gamma (%)",
                "stress (kPa)",
            )
            .with(Series::new(
                "tau at the bottom cap",
                shear.xy("gamma_pct", "tau_kpa"),
                0,
                Kind::Line,
            ))
            .with(Series::new(
                "tau_xz in MS1",
                pick("sxz_kpa"),
                0,
                Kind::Dashed,
            ))
            .with(Series::new(
                "sigma'_v at the top cap",
                shear.xy("gamma_pct", "sigma_v_kpa"),
                1,
                Kind::Line,
            ))
            .with(Series::new(
                "sigma'_zz in MS1",
                pick("szz_kpa"),
                1,
                Kind::Dashed,
            )),
        );
    }
    if run.join("ms_uniformity.csv").exists() {
        let u = Table::read(&run.join("ms_uniformity.csv"))?;
        charts.push(
            Chart::new(
                "nonuniformity",
                "Non-uniformity over MS1-MS13",
                "shear strain gamma (%)",
                "100 (max - min) / |mean| (%)",
            )
            .with(Series::new(
                "void ratio",
                u.xy("gamma_pct", "void_ratio"),
                0,
                Kind::Line,
            ))
            .with(Series::new(
                "sigma'_zz",
                u.xy("gamma_pct", "szz_kpa"),
                1,
                Kind::Line,
            ))
            .with(Series::new(
                "coordination",
                u.xy("gamma_pct", "coordination"),
                2,
                Kind::Line,
            ))
            .with(Series::new(
                "phi_mob",
                u.xy("gamma_pct", "phi_mob_deg"),
                3,
                Kind::Line,
            )),
        );
    }
    Ok(charts)
}

/// The unbalanced-force ratio and the inertial number along the test.
pub(super) fn quasi_static(shear: &Table) -> Chart {
    Chart::new(
        "quasi-static",
        "Quasi-static checks",
        "shear strain gamma (%)",
        "ratio",
    )
    .with(Series::new(
        "unbalanced-force ratio",
        shear.xy("gamma_pct", "unbalanced_ratio"),
        0,
        Kind::Line,
    ))
    .with(Series::new(
        "inertial number x 1000",
        shear
            .xy("gamma_pct", "inertial_number")
            .into_iter()
            .map(|(g, i)| (g, 1e3 * i))
            .collect(),
        1,
        Kind::Line,
    ))
}

/// The lab workflow: diagnose's effect ranking and calibrate's falling error.
pub(super) fn workflow(inputs: &Inputs) -> Vec<Chart> {
    let mut charts = Vec::new();
    if let Some(d) = &inputs.diagnose {
        let ranking = d["ranking"].as_array().cloned().unwrap_or_default();
        let mut s = Series::new(
            "explained share",
            ranking
                .iter()
                .enumerate()
                .map(|(k, r)| (k as f64 + 1.0, r["explained"].as_f64().unwrap_or(0.0)))
                .collect(),
            2,
            Kind::Bars,
        );
        s.labels = ranking
            .iter()
            .map(|r| r["effect"].as_str().unwrap_or("?").to_string())
            .collect();
        charts.push(
            Chart::new(
                "effect-ranking",
                "Which effect the model lacks (diagnose)",
                "rank",
                "share of the error removed",
            )
            .with(s),
        );
    }
    if let Some(c) = &inputs.calibrate {
        let hist: Vec<(f64, f64)> = c["history"]
            .as_array()
            .cloned()
            .unwrap_or_default()
            .iter()
            .enumerate()
            .map(|(k, h)| (k as f64, h["error"].as_f64().unwrap_or(f64::NAN)))
            .collect();
        let mut best = f64::INFINITY;
        let falling: Vec<(f64, f64)> = hist
            .iter()
            .map(|(k, e)| {
                best = best.min(*e);
                (*k, best)
            })
            .collect();
        charts.push(
            Chart::new(
                "error-history",
                "Error at every calibration run",
                "run (0 = without the effect)",
                "error",
            )
            .with(Series::new("error of the run", hist, 0, Kind::Markers))
            .with(Series::new("best so far", falling, 1, Kind::LineMarkers)),
        );
    }

    charts
}

//! `sheardem report DIR [--measured FILE.csv]`: one self-contained HTML page of a run (plots
//! inline as SVG, no network), with the measurements overlaid, the `fails_at` ranges shaded
//! and the feature table when measurements are given, and the effect ranking and the error
//! history when DIR holds a diagnose or calibrate output. Every plot is also written to
//! `DIR/plots/ID.svg` for papers.
//!
//! Each plot sits in `<figure class="plot" id=ID data-x-min data-x-max data-y-min data-y-max
//! data-points>` giving the range of the data it shows, so a test (or a script) can check a
//! plot against the CSV it came from.
pub mod plot;
pub mod sweep;

use crate::lab::compare::{compare, Comparison};
use crate::lab::measured::{self, Measured};
use crate::output::write_atomic;
use anyhow::{bail, Context, Result};
use plot::{Chart, Extent, Kind, Series};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A CSV file as numeric columns (non-numbers read as NaN).
#[derive(Debug, Default, Clone)]
pub struct Table {
    /// Column name to values, in row order.
    pub cols: BTreeMap<String, Vec<f64>>,
    /// Rows.
    pub rows: usize,
}

impl Table {
    /// Read `path`.
    pub fn read(path: &Path) -> Result<Self> {
        let mut r = csv::Reader::from_path(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let names: Vec<String> = r.headers()?.iter().map(String::from).collect();
        let mut cols: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        let mut rows = 0;
        for rec in r.records() {
            let rec = rec.with_context(|| format!("in {}", path.display()))?;
            for (n, v) in names.iter().zip(rec.iter()) {
                cols.entry(n.clone())
                    .or_default()
                    .push(v.trim().parse().unwrap_or(f64::NAN));
            }
            rows += 1;
        }
        Ok(Self { cols, rows })
    }
    /// A column, empty when missing.
    pub fn col(&self, name: &str) -> &[f64] {
        self.cols.get(name).map(|v| v.as_slice()).unwrap_or(&[])
    }
    /// Pairs of two columns.
    pub fn xy(&self, x: &str, y: &str) -> Vec<(f64, f64)> {
        self.col(x)
            .iter()
            .zip(self.col(y))
            .map(|(a, b)| (*a, *b))
            .collect()
    }
}

/// What a report is made from.
pub struct Inputs {
    /// The run shown.
    pub run: PathBuf,
    /// The uncalibrated run of a calibrate or diagnose output, when it is not `run`.
    pub baseline: Option<PathBuf>,
    /// diagnose.json.
    pub diagnose: Option<serde_json::Value>,
    /// calibrate.json.
    pub calibrate: Option<serde_json::Value>,
    /// Measurements.
    pub measured: Option<Measured>,
}

fn read_json(path: &Path) -> Result<Option<serde_json::Value>> {
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(path)?;
    Ok(Some(serde_json::from_str(&text).with_context(|| {
        format!("{} is not valid JSON", path.display())
    })?))
}

fn run_dirs(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.join("shear.csv").exists())
        .collect();
    v.sort();
    v
}

fn error_of(run: &Path, m: &Measured) -> f64 {
    match crate::lab::synth::read_run(run) {
        Ok(samples) => {
            let s = Measured {
                samples,
                meta: m.meta.clone(),
            };
            let c = compare(m, &s);
            if c.samples_compared > 0 {
                c.error
            } else {
                f64::INFINITY
            }
        }
        Err(_) => f64::INFINITY,
    }
}

impl Inputs {
    /// Find the run in `dir`: `dir` itself, or for a diagnose/calibrate output its best run
    /// against the measurements (its baseline without them).
    pub fn find(dir: &Path, measured_csv: Option<&Path>) -> Result<Self> {
        if !dir.is_dir() {
            bail!(
                "{} is not a directory; give a run's output directory",
                dir.display()
            );
        }
        let measured = measured_csv.map(measured::read).transpose()?;
        let diagnose = read_json(&dir.join("diagnose.json"))?;
        let calibrate = read_json(&dir.join("calibrate.json"))?;
        if dir.join("shear.csv").exists() {
            return Ok(Self {
                run: dir.to_path_buf(),
                baseline: None,
                diagnose,
                calibrate,
                measured,
            });
        }
        let runs = run_dirs(dir);
        if runs.is_empty() {
            bail!(
                "{} holds no shear.csv (nor any run folder with one); run `sheardem run` into it first",
                dir.display()
            );
        }
        // diagnose names its uneffected run `baseline`, calibrate `calibrate-before`
        let baseline = runs
            .iter()
            .find(|p| p.ends_with("baseline") || p.ends_with("calibrate-before"))
            .cloned();
        let run = match &measured {
            Some(m) => runs
                .iter()
                .min_by(|a, b| error_of(a, m).total_cmp(&error_of(b, m)))
                .cloned()
                .unwrap(),
            None => baseline.clone().unwrap_or_else(|| runs[0].clone()),
        };
        let baseline = baseline.filter(|b| *b != run);
        Ok(Self {
            run,
            baseline,
            diagnose,
            calibrate,
            measured,
        })
    }
}

/// A finished report: the page and its plots.
pub struct Report {
    /// The HTML page.
    pub html: String,
    /// The plots, in page order.
    pub charts: Vec<(Chart, Extent)>,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn fails_for(c: &Option<Comparison>, channel: &str) -> Vec<(f64, f64, String)> {
    c.iter()
        .flat_map(|c| c.fails_at.iter())
        .filter(|f| f.channel == channel)
        .map(|f| (f.gamma_from_pct, f.gamma_to_pct, f.note.clone()))
        .collect()
}

/// How a plot takes its point from a measured sample.
type Pick<'a> = &'a dyn Fn(&measured::Sample) -> (f64, f64);

fn measured_xy(m: &Measured, f: impl Fn(&measured::Sample) -> (f64, f64)) -> Vec<(f64, f64)> {
    m.samples.iter().map(f).collect()
}

/// Largest r_u in each cycle of (cycle, r_u) pairs.
fn ru_per_cycle(cycles: &[f64], ru: &[f64]) -> Vec<(f64, f64)> {
    let mut best: BTreeMap<i64, f64> = BTreeMap::new();
    for (c, r) in cycles.iter().zip(ru) {
        if c.is_finite() && r.is_finite() {
            let e = best.entry(*c as i64).or_insert(f64::NEG_INFINITY);
            *e = e.max(*r);
        }
    }
    best.into_iter().map(|(c, r)| (c as f64 + 1.0, r)).collect()
}

/// Build the report of `inputs`.
pub fn build(inputs: &Inputs) -> Result<Report> {
    let run = &inputs.run;
    let shear = Table::read(&run.join("shear.csv"))?;
    if shear.rows == 0 {
        bail!("{} has no rows", run.join("shear.csv").display());
    }
    let summary = read_json(&run.join("summary.json"))?;
    let base = inputs
        .baseline
        .as_ref()
        .map(|b| Table::read(&b.join("shear.csv")))
        .transpose()?;
    let comparison = inputs.measured.as_ref().map(|m| {
        let s = Measured {
            samples: crate::lab::synth::read_run(run).unwrap_or_default(),
            meta: m.meta.clone(),
        };
        compare(m, &s)
    });
    let m = inputs.measured.as_ref();
    let cyclic = shear.col("cycle").iter().any(|c| *c > 0.0);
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
            y(&shear),
            0,
            Kind::Line,
        ));
        if let Some(b) = &base {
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
        c.shade = fails_for(&comparison, fails);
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

    // ring displacement profiles at a quarter, half and all of the largest strain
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
            charts.push(c);
        }
    }

    // inside the specimen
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
    charts.push(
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
        )),
    );

    // the workflow: the effect ranking and the falling error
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

    let mut out = Vec::new();
    let mut figures = String::new();
    for c in charts {
        let Some(e) = c.extent() else { continue };
        let svg = c.svg(SIZE)?;
        let notes: Vec<String> = c.shade.iter().map(|s| esc(&s.2)).collect();
        writeln!(
            figures,
            "<figure class=\"plot\" id=\"{}\" data-x-min=\"{:e}\" data-x-max=\"{:e}\" data-y-min=\"{:e}\" data-y-max=\"{:e}\" data-points=\"{}\">{svg}<figcaption>{}{}</figcaption></figure>",
            c.id, e.x.0, e.x.1, e.y.0, e.y.1, e.points, esc(&c.title),
            if notes.is_empty() { String::new() } else { format!("<br><span class=\"fail\">shaded: {}</span>", notes.join("; ")) }
        )?;
        out.push((c, e));
    }
    let html = page(inputs, summary.as_ref(), comparison.as_ref(), &figures);
    Ok(Report { html, charts: out })
}

fn page(
    inputs: &Inputs,
    summary: Option<&serde_json::Value>,
    comparison: Option<&Comparison>,
    figures: &str,
) -> String {
    let mut s = String::new();
    let title = summary
        .and_then(|v| v["title"].as_str())
        .unwrap_or("sheardem run");
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title>\n<style>{CSS}</style></head><body>\n<h1>{t}</h1>\n<p class=\"src\">run: {}</p>\n",
        esc(&inputs.run.display().to_string()),
        t = esc(title)
    );
    if let Some(v) = summary {
        s.push_str("<h2>Run</h2><table class=\"kv\">");
        for k in [
            "particles",
            "void_ratio_consolidated",
            "void_ratio_target",
            "height_m",
            "sigma_v0_kpa",
            "tau_peak_kpa",
            "gamma_final_pct",
            "stopped_because",
            "cycles_to_liquefaction",
            "unbalanced_ratio_mean",
            "inertial_number",
            "top_bottom_difference",
            "steps",
            "wall_s",
            "effects",
        ] {
            if let Some(x) = v.get(k) {
                let text = match x.as_f64() {
                    Some(f) if !x.is_u64() => format!("{f:.5}"),
                    _ => x.to_string().trim_matches('"').to_string(),
                };
                let _ = write!(s, "<tr><th>{k}</th><td>{}</td></tr>", esc(&text));
            }
        }
        s.push_str("</table>");
        if let Some(w) = v["warnings"].as_array().filter(|w| !w.is_empty()) {
            s.push_str("<ul class=\"warn\">");
            for x in w {
                let _ = write!(s, "<li>{}</li>", esc(x.as_str().unwrap_or("")));
            }
            s.push_str("</ul>");
        }
    }
    if let Some(c) = comparison {
        let _ = write!(
            s,
            "<h2>Against the measurements</h2><p>error {:.4} (tau {:.4}, sigma'_v {:.4}, r_u {:.4}; {} samples)</p>",
            c.error, c.channels.tau, c.channels.sigma_v, c.channels.ru, c.samples_compared
        );
        s.push_str("<table class=\"features\"><tr><th>feature</th><th>measured</th><th>simulated</th><th>relative error</th></tr>");
        let f = |x: Option<f64>| x.map(|v| format!("{v:.4}")).unwrap_or_else(|| "-".into());
        for x in &c.features {
            let _ = write!(
                s,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(&x.name),
                f(x.measured),
                f(x.simulated),
                f(x.rel_error)
            );
        }
        s.push_str("</table>");
        if !c.fails_at.is_empty() {
            s.push_str("<ul class=\"fail\">");
            for x in &c.fails_at {
                let _ = write!(s, "<li>{}</li>", esc(&x.note));
            }
            s.push_str("</ul>");
        }
    }
    if let Some(d) = &inputs.diagnose {
        s.push_str("<h2>Diagnosis</h2><ol>");
        for r in d["ranking"].as_array().into_iter().flatten() {
            let _ = write!(
                s,
                "<li><b>{}</b>: {}</li>",
                esc(r["effect"].as_str().unwrap_or("?")),
                esc(r["why"].as_str().unwrap_or(""))
            );
        }
        s.push_str("</ol>");
    }
    if let Some(c) = &inputs.calibrate {
        let _ = write!(
            s,
            "<h2>Calibration</h2><p>{}: error {:.4} -> {:.4}, parameters {}</p>",
            esc(c["effect"].as_str().unwrap_or("?")),
            c["error_before"].as_f64().unwrap_or(f64::NAN),
            c["error_after"].as_f64().unwrap_or(f64::NAN),
            esc(&c["params"].to_string())
        );
    }
    s.push_str("<h2>Plots</h2><div class=\"grid\">\n");
    s.push_str(figures);
    let _ = write!(
        s,
        "</div>\n<p id=\"status\">no script ran</p>\n<script>{SCRIPT}</script>\n</body></html>\n"
    );
    s
}

const CSS: &str = "body{font-family:sans-serif;margin:1.5em;color:#222}h1{font-size:1.5em}\
.grid{display:flex;flex-wrap:wrap;gap:1em}figure.plot{margin:0;border:1px solid #ddd;padding:4px}\
figcaption{font-size:.85em;max-width:560px}table{border-collapse:collapse;margin:.5em 0}\
td,th{border:1px solid #ccc;padding:2px 8px;text-align:left}.warn{color:#a60}.fail{color:#b00}\
.src{color:#666;font-size:.85em}";

/// Counts the plots that were drawn and says so in #status (a browser test reads it).
const SCRIPT: &str = "(function(){var f=document.querySelectorAll('figure.plot');var ok=0;\
for(var i=0;i<f.length;i++){var s=f[i].querySelector('svg');\
if(s&&s.querySelectorAll('line,polyline,path,circle,rect').length>3&&s.getBoundingClientRect().width>0){ok++;}}\
var st=document.getElementById('status');st.textContent=ok+' of '+f.length+' plots drawn';\
st.setAttribute('data-ok',ok);st.setAttribute('data-total',f.length);})();";

/// Pixel size of every plot.
const SIZE: (u32, u32) = (560, 360);

/// Write `DIR/report.html` and `DIR/plots/*.svg`; returns the plots' ids.
pub fn write(dir: &Path, measured_csv: Option<&Path>) -> Result<Vec<String>> {
    // a sweep's directory gets the sweep's page, not one of its runs'
    if dir.join("sweep.csv").is_file() {
        if measured_csv.is_some() {
            anyhow::bail!(
                "--measured: {} is a sweep, whose page compares its runs; give one run's folder ({}/run-NNN) to overlay measurements",
                dir.display(),
                dir.display()
            );
        }
        return sweep::write(dir);
    }
    let inputs = Inputs::find(dir, measured_csv)?;
    let r = build(&inputs)?;
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots)?;
    for (c, _) in &r.charts {
        write_atomic(
            &plots.join(format!("{}.svg", c.id)),
            c.svg(SIZE)?.as_bytes(),
        )?;
    }
    write_atomic(&dir.join("report.html"), r.html.as_bytes())?;
    Ok(r.charts.iter().map(|(c, _)| c.id.clone()).collect())
}

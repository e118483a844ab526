//! `sheardem report DIR [--measured FILE.csv]`: one self-contained HTML page of a run (plots
//! inline as SVG, no network), with the measurements overlaid, the `fails_at` ranges shaded
//! and the feature table when measurements are given, and the effect ranking and the error
//! history when DIR holds a diagnose or calibrate output. Every plot is also written to
//! `DIR/plots/ID.svg` for papers.
//!
//! Each plot sits in `<figure class="plot" id=ID data-x-min data-x-max data-y-min data-y-max
//! data-points>` giving the range of the data it shows, so a test (or a script) can check a
//! plot against the CSV it came from.
mod charts;
mod page;
pub mod plot;
pub mod sweep;

use crate::error::{bail, Context, Result};
use crate::lab::compare::{compare, Comparison};
use crate::lab::measured::{self, Measured};
use crate::output::write_atomic;
use plot::{Chart, Extent};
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
    match crate::lab::synth::read_log(run) {
        Ok(log) => {
            let s = Measured {
                rings: log.rings,
                samples: log.samples,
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
        let log = crate::lab::synth::read_log(run).unwrap_or_default();
        let s = Measured {
            rings: log.rings,
            samples: log.samples,
            meta: m.meta.clone(),
        };
        compare(m, &s)
    });
    let cyclic = shear.col("cycle").iter().any(|c| *c > 0.0);
    let src = charts::Sources {
        run,
        shear: &shear,
        base: base.as_ref(),
        measured: inputs.measured.as_ref(),
        comparison: Some(&comparison),
        summary: summary.as_ref(),
    };
    let mut charts = charts::boundary(&src, cyclic);
    charts.extend(charts::path_and_cycles(&src, cyclic));
    charts.extend(charts::ring_profiles(&src)?);
    charts.extend(charts::inside(&src)?);
    charts.push(charts::quasi_static(&shear));
    charts.extend(charts::workflow(inputs));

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
    let html = page::page(inputs, summary.as_ref(), comparison.as_ref(), &figures);
    Ok(Report { html, charts: out })
}

/// Pixel size of every plot.
const SIZE: (u32, u32) = (560, 360);

/// Write `DIR/report.html` and `DIR/plots/*.svg`; returns the plots' ids.
pub fn write(dir: &Path, measured_csv: Option<&Path>) -> Result<Vec<String>> {
    // a sweep's directory gets the sweep's page, not one of its runs'
    if dir.join("sweep.csv").is_file() {
        if measured_csv.is_some() {
            crate::bail!(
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

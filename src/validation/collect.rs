//! A run's outputs made small enough to commit: shear.csv and MS1's rows of ms.csv thinned to
//! about [`ROWS`] rows (keeping every row a validation number is read from: the first and last,
//! the peaks, the least sigma'_v and the peak before it, the start of each cycle, the first at
//! 3.75 %), rings.csv at the seed's strain levels, summary.json, and `run.json` with where
//! the run came from.
use super::Provenance;
use crate::error::{bail, Context, Result};
use crate::output::write_atomic;
use std::collections::BTreeSet;
use std::path::Path;

/// About how many rows a thinned curve keeps.
pub const ROWS: usize = 300;

/// The seed's strain levels of ring profiles (%): 0.5, 3.75 and 8 (Figures 3.10, 4.11), and 10.
pub const RING_LEVELS: [f64; 4] = [0.5, 3.75, 8.0, 10.0];

struct Csv {
    header: csv::StringRecord,
    rows: Vec<csv::StringRecord>,
}

impl Csv {
    fn read(path: &Path) -> Result<Self> {
        let mut r = csv::Reader::from_path(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let header = r.headers()?.clone();
        let rows = r
            .records()
            .collect::<std::result::Result<Vec<_>, _>>()
            .with_context(|| format!("in {}", path.display()))?;
        Ok(Self { header, rows })
    }

    fn col(&self, name: &str) -> Result<Vec<f64>> {
        let i = self
            .header
            .iter()
            .position(|h| h == name)
            .with_context(|| format!("no column {name}"))?;
        Ok(self
            .rows
            .iter()
            .map(|r| {
                r.get(i)
                    .and_then(|v| v.trim().parse().ok())
                    .unwrap_or(f64::NAN)
            })
            .collect())
    }

    fn write(&self, keep: impl Fn(usize) -> bool, path: &Path) -> Result<()> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&self.header)?;
        for (i, r) in self.rows.iter().enumerate() {
            if keep(i) {
                w.write_record(r)?;
            }
        }
        write_atomic(path, &w.into_inner().map_err(|e| e.into_error())?)
    }
}

/// Every `n / ROWS`-th row, the first and the last, and the rows where `cols` peak (by
/// absolute value) or, for `least`, is least.
fn thinned(n: usize, peaks: &[Vec<f64>], least: &[Vec<f64>]) -> BTreeSet<usize> {
    let every = n.div_ceil(ROWS).max(1);
    let mut keep: BTreeSet<usize> = (0..n).step_by(every).collect();
    if n > 0 {
        keep.insert(n - 1);
    }
    let arg = |c: &Vec<f64>, sign: f64| {
        (0..c.len())
            .filter(|i| c[*i].is_finite())
            .max_by(|a, b| (sign * c[*a].abs()).total_cmp(&(sign * c[*b].abs())))
    };
    keep.extend(peaks.iter().filter_map(|c| arg(c, 1.0)));
    keep.extend(least.iter().filter_map(|c| arg(c, -1.0)));
    keep
}

/// Write the committed form of the run in `run` into `dest` (made if missing; its files are
/// replaced). `provenance.wall_s` is taken from the run's summary.
pub fn collect(run: &Path, dest: &Path, mut provenance: Provenance) -> Result<()> {
    let summary_path = run.join("summary.json");
    let summary_text = std::fs::read_to_string(&summary_path).with_context(|| {
        format!(
            "{} holds no summary.json: is it a finished shear run?",
            run.display()
        )
    })?;
    let summary: serde_json::Value = serde_json::from_str(&summary_text)?;
    if summary["gamma_final_pct"].as_f64().is_none() {
        bail!("{}: not a shear test's summary", summary_path.display());
    }
    provenance.wall_s = summary["wall_s"].as_f64().unwrap_or(f64::NAN);
    std::fs::create_dir_all(dest)?;

    let shear = Csv::read(&run.join("shear.csv"))?;
    let gamma = shear.col("gamma_pct")?;
    let ratio: Vec<f64> = shear
        .col("tau_kpa")?
        .iter()
        .zip(shear.col("sigma_v_kpa")?)
        .map(|(t, s)| if s > 0.0 { t / s } else { f64::NAN })
        .collect();
    let sheared_sv: Vec<f64> = shear
        .col("sigma_v_kpa")?
        .iter()
        .zip(&gamma)
        .map(|(s, g)| if *g > 0.0 { *s } else { f64::NAN })
        .collect();
    let tau = shear.col("tau_kpa")?;
    let mut keep = thinned(
        shear.rows.len(),
        &[tau.clone(), ratio, shear.col("ru")?],
        std::slice::from_ref(&sheared_sv),
    );
    // the peak before the phase transformation (the least sigma'_v), which the friction
    // angle at peak is read from
    let pt = (0..sheared_sv.len())
        .filter(|i| sheared_sv[*i].is_finite())
        .min_by(|a, b| sheared_sv[*a].total_cmp(&sheared_sv[*b]));
    if let Some(pt) = pt {
        keep.extend((0..=pt).max_by(|a, b| tau[*a].total_cmp(&tau[*b])));
    }
    let cycle = shear.col("cycle")?;
    keep.extend((1..cycle.len()).filter(|i| cycle[*i] != cycle[i - 1]));
    keep.extend(gamma.iter().position(|g| g.abs() >= 3.75));
    shear.write(|i| keep.contains(&i), &dest.join("shear.csv"))?;

    let ms = run.join("ms.csv");
    if ms.exists() {
        let ms = Csv::read(&ms)?;
        let id = ms.col("ms")?;
        let ms1: Vec<usize> = (0..id.len()).filter(|i| id[*i] == 1.0).collect();
        let pick = |c: Vec<f64>| ms1.iter().map(|i| c[*i]).collect::<Vec<_>>();
        let sxz = pick(ms.col("sxz_kpa")?);
        let szz = pick(ms.col("szz_kpa")?);
        let ratio: Vec<f64> = sxz.iter().zip(&szz).map(|(a, b)| a / b).collect();
        let keep: BTreeSet<usize> = thinned(ms1.len(), &[sxz, ratio], &[])
            .into_iter()
            .map(|k| ms1[k])
            .collect();
        ms.write(|i| keep.contains(&i), &dest.join("ms1.csv"))?;
    }

    let rings = Csv::read(&run.join("rings.csv"))?;
    let rg = rings.col("gamma_pct")?;
    let levels: Vec<f64> = RING_LEVELS
        .iter()
        .filter_map(|level| {
            let near = rg
                .iter()
                .copied()
                .min_by(|a, b| (a - level).abs().total_cmp(&(b - level).abs()))?;
            ((near - level).abs() <= 0.1 * level).then_some(near)
        })
        .collect();
    rings.write(|i| levels.contains(&rg[i]), &dest.join("rings.csv"))?;

    write_atomic(&dest.join("summary.json"), summary_text.as_bytes())?;
    let json = serde_json::to_string_pretty(&provenance)? + "\n";
    write_atomic(&dest.join("run.json"), json.as_bytes())
}

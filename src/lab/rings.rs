//! Ring displacements beside the measured curves: what a stacked-ring device's LVDTs or
//! photographs record of each thin ring during shear.
//!
//! A measured `FILE.csv` may have a companion `FILE.rings.csv` with the columns
//! `gamma_pct,ring,ux_mm` (required) and `time_s`, `z_mm` (optional): each ring's horizontal
//! displacement since the start of shear (and its height) at logged strains, the rings
//! numbered from the bottom from 0, as a run's `rings.csv` numbers them. On a monotonic test
//! `compare` sets each measured ring sample against the run's same ring at the same strain
//! (interpolated along its `rings.csv`) and adds one channel, `rings`: the RMS of the
//! horizontal displacements' misfit over the measured range of ux, as the other channels
//! are scaled. Only ux enters the error: at constant volume the rings' heights hardly move.
use crate::error::{bail, Context, Result};
use crate::table::Table;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One ring at one logged strain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RingSample {
    /// Time (s), if logged.
    pub time_s: Option<f64>,
    /// Shear strain (%).
    pub gamma_pct: f64,
    /// The ring's index from the bottom (0 the lowest thin ring).
    pub ring: u32,
    /// Height of the ring's centre (mm), if logged.
    pub z_mm: Option<f64>,
    /// Horizontal displacement since the start of shear (mm).
    pub ux_mm: f64,
}

/// The ring file beside a measured CSV: same stem, `.rings.csv`.
pub fn beside(csv: &Path) -> PathBuf {
    csv.with_extension("rings.csv")
}

/// Parse ring displacements (rows in test order).
pub fn parse(text: &str) -> Result<Vec<RingSample>> {
    let Some(t) = Table::parse(text)? else {
        bail!("the file is empty (no header)");
    };
    let (gamma, ring, ux) = (
        t.require("gamma_pct")?,
        t.require("ring")?,
        t.require("ux_mm")?,
    );
    let (time, z) = (t.column("time_s"), t.column("z_mm"));
    let mut out = Vec::new();
    for row in &t.rows {
        let r = row.number(ring, "ring")?;
        if !(r >= 0.0 && r.fract() == 0.0 && r < u32::MAX as f64) {
            bail!(
                "line {}: ring = {r} must be a whole number >= 0 (the ring's index from the bottom)",
                row.line_no
            );
        }
        out.push(RingSample {
            time_s: row.optional(time, "time_s")?,
            gamma_pct: row.number(gamma, "gamma_pct")?,
            ring: r as u32,
            z_mm: row.optional(z, "z_mm")?,
            ux_mm: row.number(ux, "ux_mm")?,
        });
    }
    Ok(out)
}

/// Read the ring file beside measured data `csv`, if there is one.
pub fn read_beside(csv: &Path) -> Result<Vec<RingSample>> {
    let path = beside(csv);
    if !path.exists() {
        return Ok(Vec::new());
    }
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read ring displacements {}", path.display()))?;
    let rings = parse(&text).with_context(|| format!("ring displacements {}", path.display()))?;
    if rings.is_empty() {
        bail!(
            "ring displacements {}: no data rows (remove the file to compare without rings)",
            path.display()
        );
    }
    Ok(rings)
}

/// A run's ring displacements from its `rings.csv`, numbered thin rings only (a shear box's
/// walls, named, are left out); empty where the run has none.
pub fn read_run(dir: &Path) -> Result<Vec<RingSample>> {
    let path = dir.join("rings.csv");
    if !path.exists() {
        return Ok(Vec::new());
    }
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let Some(t) = Table::parse(&text)? else {
        return Ok(Vec::new());
    };
    let (time, gamma, ring, z, ux) = (
        t.require("time_s")?,
        t.require("gamma_pct")?,
        t.require("ring")?,
        t.require("z_mm")?,
        t.require("ux_mm")?,
    );
    let mut out = Vec::new();
    for row in &t.rows {
        let Ok(r) = row.text(ring).parse::<u32>() else {
            continue;
        };
        out.push(RingSample {
            time_s: Some(row.number(time, "time_s")?),
            gamma_pct: row.number(gamma, "gamma_pct")?,
            ring: r,
            z_mm: Some(row.number(z, "z_mm")?),
            ux_mm: row.number(ux, "ux_mm")?,
        });
    }
    Ok(out)
}

/// Write ring displacements; with none, remove a ring file an earlier write left there, so
/// that it is not read beside the new measurements.
pub fn write(path: &Path, rings: &[RingSample]) -> Result<()> {
    if rings.is_empty() {
        if path.exists() {
            std::fs::remove_file(path)
                .with_context(|| format!("cannot remove the stale {}", path.display()))?;
        }
        return Ok(());
    }
    let mut s = String::from("time_s,gamma_pct,ring,z_mm,ux_mm\n");
    for r in rings {
        s += &format!(
            "{},{},{},{},{}\n",
            r.time_s.map_or(String::new(), |t| format!("{t:e}")),
            r.gamma_pct,
            r.ring,
            r.z_mm.map_or(String::new(), |z| format!("{z}")),
            r.ux_mm
        );
    }
    crate::output::write_atomic(path, s.as_bytes())
}

/// Each ring's samples in test order.
pub fn by_ring(rings: &[RingSample]) -> BTreeMap<u32, Vec<&RingSample>> {
    let mut out: BTreeMap<u32, Vec<&RingSample>> = BTreeMap::new();
    for r in rings {
        out.entry(r.ring).or_default().push(r);
    }
    out
}

/// One measured ring sample against the run's same ring at its strain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingResidual {
    /// The measured sample's strain (%).
    pub gamma_pct: f64,
    /// The ring.
    pub ring: u32,
    /// The run's ux there (mm).
    pub sim: f64,
    /// The measured ux (mm).
    pub meas: f64,
}

/// The run's ring displacements `sim` at each measured ring sample of `meas` inside the
/// run's strain range (a ring the run lacks is left out), in the measurements' order.
pub fn align(meas: &[RingSample], sim: &[RingSample]) -> Vec<RingResidual> {
    let runs = by_ring(sim);
    let mut out = Vec::new();
    for m in meas {
        let Some(rows) = runs.get(&m.ring) else {
            continue;
        };
        let g = m.gamma_pct;
        let Some(w) = rows
            .windows(2)
            .find(|w| w[0].gamma_pct <= g && g <= w[1].gamma_pct)
        else {
            continue;
        };
        let span = w[1].gamma_pct - w[0].gamma_pct;
        let t = if span > 0.0 {
            (g - w[0].gamma_pct) / span
        } else {
            0.0
        };
        out.push(RingResidual {
            gamma_pct: g,
            ring: m.ring,
            sim: w[0].ux_mm * (1.0 - t) + w[1].ux_mm * t,
            meas: m.ux_mm,
        });
    }
    out
}

/// The measured range of ux, at least 1 µm: the ring channel's scale.
pub fn scale(meas: &[RingSample]) -> f64 {
    let (lo, hi) = meas.iter().fold((f64::MAX, f64::MIN), |a, r| {
        (a.0.min(r.ux_mm), a.1.max(r.ux_mm))
    });
    (hi - lo).max(1e-3)
}

/// The ring channel's error: RMS of the misfit over the measured range; `None` where no
/// ring sample was compared.
pub fn error(aligned: &[RingResidual], scale: f64) -> Option<f64> {
    if aligned.is_empty() {
        return None;
    }
    let ss: f64 = aligned.iter().map(|r| (r.sim - r.meas).powi(2)).sum();
    Some((ss / aligned.len() as f64).sqrt() / scale)
}

/// Where the rings' misfit is largest, when it is at least 5 % of the scale: the strain
/// range (the tenth of the compared strains with the largest mean |misfit|, grown over the
/// tenths beside it of the same sign and at least half of it) and, in words, by how much and
/// which ring most.
pub fn fails_at(aligned: &[RingResidual], scale: f64) -> Option<(f64, f64, String)> {
    if aligned.len() < 4 {
        return None;
    }
    let (gmin, gmax) = aligned.iter().fold((f64::MAX, f64::MIN), |a, r| {
        (a.0.min(r.gamma_pct), a.1.max(r.gamma_pct))
    });
    let bins = 10usize;
    let width = ((gmax - gmin) / bins as f64).max(1e-12);
    let bin = |g: f64| (((g - gmin) / width) as usize).min(bins - 1);
    let mut sums = vec![(0.0, 0usize); bins];
    for r in aligned {
        let b = &mut sums[bin(r.gamma_pct)];
        b.0 += r.sim - r.meas;
        b.1 += 1;
    }
    let mean = |b: usize| sums[b].0 / sums[b].1.max(1) as f64;
    let worst = (0..bins).max_by(|&a, &b| mean(a).abs().total_cmp(&mean(b).abs()))?;
    let best = mean(worst).abs();
    if best < 0.05 * scale {
        return None;
    }
    let sign = mean(worst).signum();
    let keep = |b: usize| sums[b].1 > 0 && mean(b).signum() == sign && mean(b).abs() >= 0.5 * best;
    let (mut lo, mut hi) = (worst, worst);
    while lo > 0 && keep(lo - 1) {
        lo -= 1;
    }
    while hi + 1 < bins && keep(hi + 1) {
        hi += 1;
    }
    let inside: Vec<&RingResidual> = aligned
        .iter()
        .filter(|r| (lo..=hi).contains(&bin(r.gamma_pct)))
        .collect();
    let lead = inside.iter().map(|r| r.sim - r.meas).sum::<f64>() / inside.len() as f64;
    let mut per_ring: BTreeMap<u32, (f64, usize)> = BTreeMap::new();
    for r in &inside {
        let e = per_ring.entry(r.ring).or_default();
        e.0 += r.sim - r.meas;
        e.1 += 1;
    }
    let (ring, _) = per_ring
        .iter()
        .map(|(&k, &(s, n))| (k, s / n as f64))
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?;
    let (from, to) = (gmin + lo as f64 * width, gmin + (hi + 1) as f64 * width);
    let why = if lead > 0.0 {
        "the model's rings move too far"
    } else {
        "the model's rings lag behind the measured ones"
    };
    Some((
        from,
        to,
        format!(
            "rings ux too {} by {:.3} mm from {from:.2} % to {to:.2} %, most at ring {ring} (from the bottom): {why}",
            if lead > 0.0 { "high" } else { "low" },
            lead.abs()
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::{align, error, fails_at, parse, scale, RingSample};

    fn ring(gamma: f64, ring: u32, ux: f64) -> RingSample {
        RingSample {
            time_s: None,
            gamma_pct: gamma,
            ring,
            z_mm: None,
            ux_mm: ux,
        }
    }

    /// Rings in ideal simple shear, ux = gamma x height, the run's logged every 0.5 %.
    fn profile(step: f64, upto: f64, lead: f64) -> Vec<RingSample> {
        let mut out = Vec::new();
        let mut g = 0.0;
        while g <= upto + 1e-12 {
            for r in 0..4 {
                out.push(ring(g, r, lead + 0.01 * g * (10.0 * r as f64 + 5.0)));
            }
            g += step;
        }
        out
    }

    #[test]
    fn the_ring_channel_is_the_rms_misfit_over_the_measured_range() {
        let sim = profile(0.5, 2.0, 0.0);
        // measured at strains between the run's rows, led by 0.02 mm on every ring
        let meas: Vec<RingSample> = profile(0.25, 2.0, 0.02)
            .into_iter()
            .filter(|r| r.gamma_pct > 0.0)
            .collect();
        let a = align(&meas, &sim);
        assert_eq!(a.len(), meas.len());
        // linear in strain, so interpolation is exact: the misfit is the lead alone
        assert!(a.iter().all(|r| (r.meas - r.sim - 0.02).abs() < 1e-12));
        // range: ring 3 at 2 % (0.02 + 0.7) less ring 0 at 0.25 % (0.02 + 0.0125)
        let s = scale(&meas);
        assert!((s - (0.7 - 0.0125)).abs() < 1e-12, "{s}");
        assert!((error(&a, s).unwrap() - 0.02 / s).abs() < 1e-12);
        // a ring the run lacks, or a strain past its end, is not compared
        let extra = [ring(1.0, 9, 0.1), ring(3.0, 0, 0.1)];
        assert!(align(&extra, &sim).is_empty());
        assert!(error(&align(&extra, &sim), s).is_none());
    }

    #[test]
    fn ring_files_are_read_strictly() {
        let ok = parse("gamma_pct,ring,ux_mm\n0.1,0,0.01\n0.1,1,0.02\n").unwrap();
        assert_eq!(ok.len(), 2);
        assert_eq!((ok[1].ring, ok[1].z_mm), (1, None));
        let e = format!(
            "{:#}",
            parse("gamma_pct,ring,ux_mm\n0.1,1.5,0.01\n").unwrap_err()
        );
        assert!(e.contains("line 2") && e.contains("ring = 1.5"), "{e}");
        let e = format!("{:#}", parse("gamma_pct,ux_mm\n0.1,0.01\n").unwrap_err());
        assert!(e.contains("`ring`"), "{e}");
    }

    #[test]
    fn the_rings_misfit_is_located_by_strain_and_ring() {
        let sim = profile(0.1, 2.0, 0.0);
        // the measured ring 3 runs 0.1 mm ahead of the run's from 1 % on
        let meas: Vec<RingSample> = sim
            .iter()
            .map(|r| RingSample {
                ux_mm: r.ux_mm
                    + if r.ring == 3 && r.gamma_pct > 1.0 {
                        0.1
                    } else {
                        0.0
                    },
                ..*r
            })
            .collect();
        let a = align(&meas, &sim);
        let (from, to, note) = fails_at(&a, 0.35).unwrap();
        assert!(from >= 0.9 && to > 1.9, "{from} {to}");
        assert!(note.contains("ring 3") && note.contains("lag"), "{note}");
        // a misfit under 5 % of the scale is not reported
        assert!(fails_at(&a, 2.0).is_none());
    }

    #[test]
    fn writing_no_rings_removes_a_ring_file_left_before() {
        let dir = std::env::temp_dir().join(format!("sheardem-rings-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("lab.rings.csv");
        super::write(&path, &[ring(0.1, 0, 0.01)]).unwrap();
        let back = parse(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(back, vec![ring(0.1, 0, 0.01)]);
        super::write(&path, &[]).unwrap();
        assert!(!path.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

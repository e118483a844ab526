//! `ms.csv`, `ms_uniformity.csv` and `ms_layout.csv`: the measurement spheres inside the
//! specimen, one row per sphere per shear output row (columns in [`MS_COLUMNS`]).
use super::{num, CsvOut};
use crate::engine::{Neighbours, World};
use crate::measure::regions::{self, Bodies, Derived, MeasurementSphere, RegionSample};
use crate::Result;
use std::path::Path;

/// Columns of `ms.csv`; the first eleven are the contract's. Stresses in kPa (compression
/// positive), strain rates in 1/s (compression positive), angles in degrees.
pub const MS_COLUMNS: [&str; 45] = [
    "time_s",
    "gamma_pct",
    "ms",
    "void_ratio",
    "sxx_kpa",
    "syy_kpa",
    "szz_kpa",
    "sxy_kpa",
    "sxz_kpa",
    "syz_kpa",
    "coordination",
    "porosity",
    "particles",
    "contacts",
    "s1_kpa",
    "s2_kpa",
    "s3_kpa",
    "theta_sigma_deg",
    "theta_eps_deg",
    "exx_1_s",
    "eyy_1_s",
    "ezz_1_s",
    "exy_1_s",
    "exz_1_s",
    "eyz_1_s",
    "phi1",
    "phi2",
    "phi3",
    "phi1_minus_phi3",
    "phi1_over_phi3",
    "strong_phi1",
    "strong_phi2",
    "strong_phi3",
    "strong_phi1_minus_phi3",
    "strong_phi1_over_phi3",
    "alpha_h_deg",
    "beta_h_deg",
    "alpha_v_deg",
    "beta_v_deg",
    "phi_mob_deg",
    "kx",
    "ky",
    "k_avg",
    "ru_zz",
    "ru_p",
];

/// Leading columns that are not per-sphere quantities (no non-uniformity for them).
const KEYS: usize = 3;
/// Counts, not quantities.
const COUNTS: [&str; 2] = ["particles", "contacts"];

fn ratio(a: f64, b: f64) -> f64 {
    if b.abs() > 0.0 {
        a / b
    } else {
        0.0
    }
}

/// Every quantity of one sphere, in [`MS_COLUMNS`] order after the three keys.
pub fn quantities(s: &RegionSample, d: &Derived) -> Vec<f64> {
    let kpa = |x: f64| x / 1e3;
    let st = &s.stress;
    let e = &s.strain_rate;
    let p = d.phi;
    let q = d.phi_strong;
    vec![
        s.void_ratio,
        kpa(st[(0, 0)]),
        kpa(st[(1, 1)]),
        kpa(st[(2, 2)]),
        kpa(st[(0, 1)]),
        kpa(st[(0, 2)]),
        kpa(st[(1, 2)]),
        s.coordination,
        s.porosity,
        s.particles as f64,
        s.contacts as f64,
        kpa(d.principal[0]),
        kpa(d.principal[1]),
        kpa(d.principal[2]),
        d.theta_sigma_deg,
        d.theta_eps_deg,
        e[(0, 0)],
        e[(1, 1)],
        e[(2, 2)],
        e[(0, 1)],
        e[(0, 2)],
        e[(1, 2)],
        p[0],
        p[1],
        p[2],
        p[0] - p[2],
        ratio(p[0], p[2]),
        q[0],
        q[1],
        q[2],
        q[0] - q[2],
        ratio(q[0], q[2]),
        d.alpha_h_deg,
        d.beta_h_deg,
        d.alpha_v_deg,
        d.beta_v_deg,
        d.phi_mob_deg,
        d.kx,
        d.ky,
        d.k_avg,
        d.ru_zz,
        d.ru_p,
    ]
}

/// The three measurement-sphere tables of a shear run.
pub struct MsTables {
    spheres: Vec<MeasurementSphere>,
    /// sigma'_zz and p' of each sphere at the start of shear (Pa).
    reference: Vec<(f64, f64)>,
    ms: CsvOut,
    uniformity: CsvOut,
}

impl MsTables {
    /// Start the tables in `out` for `spheres`, taking the spheres' stresses now as the
    /// reference of their pore pressure ratios; writes `ms_layout.csv` at once.
    pub fn create(
        out: &Path,
        spheres: Vec<MeasurementSphere>,
        world: &World,
        nb: &Neighbours,
    ) -> Result<Self> {
        let mut layout = CsvOut::create(
            &out.join("ms_layout.csv"),
            &["ms", "x_m", "y_m", "z_m", "diameter_m"],
        )?;
        for (k, s) in spheres.iter().enumerate() {
            layout.row([
                (k + 1).to_string(),
                num(s.centre.x),
                num(s.centre.y),
                num(s.centre.z),
                num(2.0 * s.radius),
            ])?;
        }
        layout.finish()?;
        let samples = sample_all(&spheres, world, nb);
        let reference = samples
            .iter()
            .map(|s| (s.stress[(2, 2)], regions::mean_stress(&s.stress)))
            .collect();
        let mut header = vec!["time_s", "gamma_pct"];
        header.extend(
            MS_COLUMNS[KEYS..]
                .iter()
                .filter(|c| !COUNTS.contains(c))
                .copied(),
        );
        Ok(Self {
            spheres,
            reference,
            ms: CsvOut::create(&out.join("ms.csv"), &MS_COLUMNS)?,
            uniformity: CsvOut::create(&out.join("ms_uniformity.csv"), &header)?,
        })
    }

    /// Go on with tables cut short at the byte lengths `lengths` (ms.csv, ms_uniformity.csv)
    /// for `spheres` with their reference stresses.
    pub fn resume(
        out: &Path,
        spheres: Vec<MeasurementSphere>,
        reference: Vec<(f64, f64)>,
        lengths: [u64; 2],
    ) -> Result<Self> {
        Ok(Self {
            spheres,
            reference,
            ms: CsvOut::resume(&out.join("ms.csv"), lengths[0])?,
            uniformity: CsvOut::resume(&out.join("ms_uniformity.csv"), lengths[1])?,
        })
    }

    /// The spheres and their reference (sigma'_zz, p') (Pa).
    pub fn spheres(&self) -> (&[MeasurementSphere], &[(f64, f64)]) {
        (&self.spheres, &self.reference)
    }

    /// Flush both tables; their lengths in bytes.
    pub fn flushed_len(&mut self) -> Result<[u64; 2]> {
        Ok([self.ms.flushed_len()?, self.uniformity.flushed_len()?])
    }

    /// One row per sphere into `ms.csv` and one row of non-uniformities into
    /// `ms_uniformity.csv`.
    pub fn row(&mut self, time: f64, gamma_pct: f64, world: &World, nb: &Neighbours) -> Result<()> {
        let samples = sample_all(&self.spheres, world, nb);
        let mut columns: Vec<Vec<f64>> = Vec::new();
        for (k, s) in samples.iter().enumerate() {
            let (szz0, p0) = self.reference[k];
            let q = quantities(s, &Derived::new(s, szz0, p0));
            let mut row = vec![num(time), num(gamma_pct), (k + 1).to_string()];
            row.extend(q.iter().map(|x| num(*x)));
            self.ms.row(row)?;
            if columns.is_empty() {
                columns = vec![Vec::new(); q.len()];
            }
            for (c, x) in columns.iter_mut().zip(q) {
                c.push(x);
            }
        }
        let mut row = vec![num(time), num(gamma_pct)];
        for (name, c) in MS_COLUMNS[KEYS..].iter().zip(&columns) {
            if !COUNTS.contains(name) {
                row.push(num(regions::non_uniformity(c)));
            }
        }
        self.uniformity.row(row)
    }

    /// Move the tables into place.
    pub fn finish(self) -> Result<()> {
        self.ms.finish()?;
        self.uniformity.finish()
    }
}

fn sample_all(spheres: &[MeasurementSphere], world: &World, nb: &Neighbours) -> Vec<RegionSample> {
    let contacts = regions::contacts(world, nb);
    let p = &world.particles;
    let bodies = Bodies {
        pos: &p.pos,
        vel: &p.vel,
        radius: &p.radius,
    };
    spheres
        .iter()
        .map(|s| regions::measure(s, bodies, &contacts))
        .collect()
}

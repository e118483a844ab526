//! The files the shear stage writes as it goes (shear.csv, rings.csv, ms.csv, VTK snapshots),
//! kept in step with the stage's checkpoints: a resumed stage reopens them where its
//! checkpoint left them.
use super::prepare::Stages;
use super::shear_state::ShearLoop;
use crate::device::Device;
use crate::engine::{Engine, World};
use crate::measure::boundary;
use crate::measure::regions;
use crate::output::ms::MsTables;
use crate::output::CsvOut;
use crate::Result;
use crate::Vec3;
use std::path::Path;

/// Columns of shear.csv.
const SHEAR_COLUMNS: [&str; 18] = [
    "time_s",
    "cycle",
    "gamma_pct",
    "tau_kpa",
    "sigma_v_kpa",
    "ru",
    "tau_top_kpa",
    "k",
    "gamma_actual_pct",
    "void_ratio",
    "height_m",
    "unbalanced_ratio",
    "coordination",
    "inertial_number",
    "friction",
    "step",
    "sigma_v_bottom_kpa",
    "szz_contacts_kpa",
];

/// The files the shear stage writes as it goes.
pub(super) struct ShearFiles {
    pub(super) shear: CsvOut,
    pub(super) rings: CsvOut,
    pub(super) ms: Option<MsTables>,
    pub(super) snapshots: Option<crate::output::vtk::Series>,
}

impl ShearFiles {
    /// The shear stage's output files in `out`: shear.csv, rings.csv, the measurement spheres'
    /// tables (where measurement is on) and the snapshot series (where asked for).
    pub(super) fn create(
        st: &Stages,
        world: &World,
        device: &Device,
        engine: &Engine,
        out: &Path,
    ) -> Result<Self> {
        let sc = &st.sc;
        let sh = &sc.shear;
        let ms = if sc.measurement.enabled {
            let (bz, tz) = boundary::cap_faces(world, device);
            let axis = world.walls.get(device.caps()[0]).origin();
            let spheres = regions::layout(
                &sc.measurement.layout(),
                regions::d50(&world.particles.radius),
                (axis.x, axis.y),
                device.half_width_m,
                bz,
                tz,
            );
            Some(MsTables::create(out, spheres, world, &engine.neighbours)?)
        } else {
            None
        };
        Ok(Self {
            shear: CsvOut::create(&out.join("shear.csv"), &SHEAR_COLUMNS)?,
            rings: CsvOut::create(
                &out.join("rings.csv"),
                &["time_s", "gamma_pct", "ring", "z_mm", "ux_mm"],
            )?,
            ms,
            snapshots: if sh.snapshot_interval_strain_pct > 0.0 {
                Some(crate::output::vtk::Series::new(&out.join("vtk"))?)
            } else {
                None
            },
        })
    }

    /// Flush and sync everything; remember where each file stands in `ls`.
    pub(super) fn mark(&mut self, ls: &mut ShearLoop) -> Result<()> {
        let ms = match self.ms.as_mut() {
            Some(m) => m.flushed_len()?,
            None => [0, 0],
        };
        ls.lengths = [
            self.shear.flushed_len()?,
            self.rings.flushed_len()?,
            ms[0],
            ms[1],
        ];
        ls.ms = self.ms.as_ref().map(|m| {
            let (s, r) = m.spheres();
            (
                s.iter()
                    .map(|x| ([x.centre.x, x.centre.y, x.centre.z], x.radius))
                    .collect(),
                r.to_vec(),
            )
        });
        ls.frames = self
            .snapshots
            .as_ref()
            .map(|s| s.frames().to_vec())
            .unwrap_or_default();
        Ok(())
    }

    /// Whether the files a checkpoint points at are still there, long enough.
    pub(super) fn can_reopen(out: &Path, ls: &ShearLoop) -> bool {
        let names = ["shear.csv", "rings.csv", "ms.csv", "ms_uniformity.csv"];
        names
            .iter()
            .zip(ls.lengths)
            .enumerate()
            .all(|(k, (name, len))| {
                (k >= 2 && ls.ms.is_none())
                    || std::fs::metadata(crate::output::temp_name(&out.join(name)))
                        .map(|m| m.len() >= len)
                        .unwrap_or(false)
            })
    }

    /// Reopen the files of a checkpointed shear stage.
    pub(super) fn reopen(out: &Path, ls: &ShearLoop, snapshots: bool) -> Result<Self> {
        let ms = match &ls.ms {
            Some((spheres, reference)) => Some(MsTables::resume(
                out,
                spheres
                    .iter()
                    .map(|(c, r)| regions::MeasurementSphere {
                        centre: Vec3::new(c[0], c[1], c[2]),
                        radius: *r,
                    })
                    .collect(),
                reference.clone(),
                [ls.lengths[2], ls.lengths[3]],
            )?),
            None => None,
        };
        Ok(Self {
            shear: CsvOut::resume(&out.join("shear.csv"), ls.lengths[0])?,
            rings: CsvOut::resume(&out.join("rings.csv"), ls.lengths[1])?,
            ms,
            snapshots: if snapshots {
                Some(crate::output::vtk::Series::resume(
                    &out.join("vtk"),
                    ls.frames.clone(),
                )?)
            } else {
                None
            },
        })
    }
}

//! ParaView-readable snapshots: legacy binary VTK files of the particles (radius, velocity,
//! spin, mu_r, force) and of the walls (each ring or cap as a circle of points at its pose),
//! and a `.pvd` series so ParaView plays them in time. Legacy VTK is a few lines to write and
//! every ParaView version reads it; no crate is needed for it.
use crate::engine::World;
use crate::Result;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn be(out: &mut Vec<u8>, xs: impl IntoIterator<Item = f64>) {
    for x in xs {
        out.extend_from_slice(&x.to_be_bytes());
    }
    out.push(b'\n');
}

/// The particles of `world` as VTK POLYDATA vertices with point data.
pub fn particles(world: &World) -> Vec<u8> {
    let p = &world.particles;
    let n = p.len();
    let mut out = Vec::new();
    out.extend_from_slice(format!("# vtk DataFile Version 3.0\nsheardem particles t = {:e} s\nBINARY\nDATASET POLYDATA\nPOINTS {n} double\n", world.time).as_bytes());
    be(&mut out, p.pos.iter().flat_map(|x| [x.x, x.y, x.z]));
    out.extend_from_slice(format!("VERTICES {n} {}\n", 2 * n).as_bytes());
    for i in 0..n as u32 {
        out.extend_from_slice(&1u32.to_be_bytes());
        out.extend_from_slice(&i.to_be_bytes());
    }
    out.extend_from_slice(
        format!("\nPOINT_DATA {n}\nSCALARS radius double 1\nLOOKUP_TABLE default\n").as_bytes(),
    );
    be(&mut out, p.radius.iter().copied());
    out.extend_from_slice(b"SCALARS mu_r double 1\nLOOKUP_TABLE default\n");
    be(&mut out, p.mu_r.iter().copied());
    for (name, v) in [
        ("velocity", &p.vel),
        ("spin", &p.omega),
        ("force", &p.force),
    ] {
        out.extend_from_slice(format!("VECTORS {name} double\n").as_bytes());
        be(&mut out, v.iter().flat_map(|x| [x.x, x.y, x.z]));
    }
    out
}

/// The walls as closed polylines (a 64-point circle of each ring's bore and each cap's rim,
/// at the wall's pose), with the wall's force as cell data.
pub fn walls(world: &World) -> Vec<u8> {
    let seg = 64;
    let ws = &world.walls.walls;
    let mut pts = Vec::new();
    for w in ws {
        let aabb = w.shape.compute_local_aabb();
        let r = aabb.half_extents().x;
        let o = w.origin();
        for k in 0..seg {
            let a = 2.0 * std::f64::consts::PI * k as f64 / seg as f64;
            pts.extend([o.x + r * a.cos(), o.y + r * a.sin(), o.z]);
        }
    }
    let n = ws.len();
    let mut out = Vec::new();
    out.extend_from_slice(format!("# vtk DataFile Version 3.0\nsheardem walls t = {:e} s\nBINARY\nDATASET POLYDATA\nPOINTS {} double\n", world.time, n * seg).as_bytes());
    be(&mut out, pts);
    out.extend_from_slice(format!("LINES {n} {}\n", n * (seg + 2)).as_bytes());
    for k in 0..n {
        out.extend_from_slice(&((seg + 1) as u32).to_be_bytes());
        for j in 0..seg {
            out.extend_from_slice(&((k * seg + j) as u32).to_be_bytes());
        }
        out.extend_from_slice(&((k * seg) as u32).to_be_bytes());
    }
    out.extend_from_slice(format!("\nCELL_DATA {n}\nVECTORS force double\n").as_bytes());
    be(
        &mut out,
        ws.iter().flat_map(|w| [w.force.x, w.force.y, w.force.z]),
    );
    out
}

/// A series of snapshots in a folder, with `particles.pvd` and `walls.pvd` beside them.
pub struct Series {
    dir: PathBuf,
    frames: Vec<(f64, String, String)>,
}

impl Series {
    /// A series written into `dir` (created).
    pub fn new(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            frames: Vec::new(),
        })
    }

    /// Go on with a series whose first frames are on disk already.
    pub fn resume(dir: &Path, frames: Vec<(f64, String, String)>) -> Result<Self> {
        std::fs::create_dir_all(dir)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            frames,
        })
    }

    /// The frames written: label and the particle and wall file names.
    pub fn frames(&self) -> &[(f64, String, String)] {
        &self.frames
    }

    /// Write one frame of `world`, labelled with `label` (e.g. the strain) for ParaView.
    pub fn frame(&mut self, world: &World, label: f64) -> Result<()> {
        let k = self.frames.len();
        let (pf, wf) = (format!("particles_{k:04}.vtk"), format!("walls_{k:04}.vtk"));
        super::write_atomic(&self.dir.join(&pf), &particles(world))?;
        super::write_atomic(&self.dir.join(&wf), &walls(world))?;
        self.frames.push((label, pf, wf));
        self.write_series()
    }

    fn write_series(&self) -> Result<()> {
        for (name, pick) in [("particles.pvd", 0), ("walls.pvd", 1)] {
            let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
            for (t, p, w) in &self.frames {
                let f = if pick == 0 { p } else { w };
                let _ = writeln!(s, "<DataSet timestep=\"{t}\" file=\"{f}\"/>");
            }
            s += "</Collection>\n</VTKFile>\n";
            super::write_atomic(&self.dir.join(name), s.as_bytes())?;
        }
        Ok(())
    }
}

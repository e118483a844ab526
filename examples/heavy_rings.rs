//! A user's own effect, outside the catalogue, through the same door as the built-in ones.
//!
//! `heavy_rings` multiplies the mass of every free ring during shear (a denser ring material,
//! or rings loaded by the stack above them). It implements [`Effect`], is registered in a
//! catalogue beside the built-in effects, and is switched on in the scenario's `[effects]`
//! table like any other.
//!
//! Run: cargo run --release --example heavy_rings -- scenarios/quick/steel/A-1.toml out/heavy
use anyhow::Result;
use sheardem::effects::{self, Effect, EffectInfo, Param, RunCtx, Stage};
use sheardem::protocol::{progress::Progress, shear_test};
use sheardem::scenario::{self, Scenario};
use std::path::{Path, PathBuf};

/// Multiplies the free rings' mass when shear starts.
struct HeavyRings {
    factor: f64,
}

impl Effect for HeavyRings {
    fn name(&self) -> &str {
        "heavy_rings"
    }
    fn begin_stage(&mut self, ctx: &mut RunCtx) {
        if ctx.stage == Stage::Shear {
            for b in ctx.device.lateral.clone() {
                ctx.device.bodies.bodies[b].mass_kg *= self.factor;
            }
        }
    }
}

/// The built-in catalogue plus `heavy_rings`.
pub fn catalogue() -> effects::Catalogue {
    let mut c = effects::builtin();
    c.register(
        EffectInfo {
            name: "heavy_rings",
            params: vec![Param {
                name: "factor",
                unit: "-",
                default: Some(1.0),
                min: 0.1,
                max: 100.0,
                probe: 5.0,
            }],
            physics: "Heavier rings resist being dragged by the specimen.",
            signature: "Larger displacement gaps between rings and caps; tau slightly higher at small strain.",
            shear_only: true,
            keys: Vec::new(),
        },
        |v| Ok(Box::new(HeavyRings { factor: v["factor"] })),
    );
    c
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = PathBuf::from(
        args.first()
            .map_or("scenarios/quick/steel/A-1.toml", String::as_str),
    );
    let out = PathBuf::from(args.get(1).map_or("out/heavy-rings", String::as_str));
    let Scenario::Shear(mut sc) =
        scenario::load(&path, &["effects.heavy_rings.factor=5".to_string()])?
    else {
        anyhow::bail!("{} is not a simple_shear scenario", path.display());
    };
    let list = shear_test::prepare_scenario_with(&mut sc, &catalogue())?;
    sheardem::output::prepare_dir(&out, true)?;
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let summary = shear_test::run(
        shear_test::ShearRun {
            scenario: *sc,
            scenario_dir: &dir,
            out: &out,
            seed: None,
            progress: Progress::new(false),
            checkpoint: None,
            resume: false,
        },
        list,
    )?;
    println!(
        "{} with heavy rings: peak tau {:.1} kPa; outputs in {}",
        path.display(),
        summary.tau_peak_kpa,
        out.display()
    );
    Ok(())
}

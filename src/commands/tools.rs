//! `sheardem report`, `effects` and `bench`.
use crate::*;
use anyhow::{bail, Context, Result};
use sheardem::engine::BroadPhaseKind;
use std::collections::BTreeMap;

pub(crate) fn report(args: ReportArgs) -> Result<()> {
    let ReportArgs { dir, measured } = args;
    let plots = sheardem::report::write(&dir, measured.as_deref())?;
    println!(
        "{}: {} plots ({}); SVG files in {}",
        dir.join("report.html").display(),
        plots.len(),
        plots.join(", "),
        dir.join("plots").display()
    );
    Ok(())
}

pub(crate) fn effects(args: EffectsArgs) -> Result<()> {
    let EffectsArgs { json } = args;
    let c = sheardem::effects::builtin();
    let infos: Vec<_> = c.infos().collect();
    if json {
        println!(
            "{}",
            serde_json::to_string(&serde_json::json!({ "effects": infos }))?
        );
    } else {
        for i in infos {
            println!(
                "{}{}",
                i.name,
                if i.shear_only {
                    " (acts during shear)"
                } else {
                    ""
                }
            );
            if i.is_knob() {
                let names: BTreeMap<String, f64> = BTreeMap::new();
                println!(
                    "  calibration knob over the scenario keys: {}",
                    i.in_words(&names)
                );
            } else if i.params.is_empty() {
                println!("  switch: [effects.{}] enabled = true", i.name);
            }
            for p in &i.params {
                let d = p
                    .default
                    .map_or("the scenario's value".to_string(), |d| format!("{d}"));
                println!(
                    "  {} [{}]: default {d}, range {} to {}",
                    p.name, p.unit, p.min, p.max
                );
            }
            println!("  physics: {}", i.physics);
            println!("  signature: {}\n", i.signature);
        }
    }
    Ok(())
}

pub(crate) fn bench(args: BenchArgs) -> Result<()> {
    let BenchArgs {
        name,
        input,
        steps,
        broadphase,
        threads: _,
        skin,
        json,
    } = args;
    if name != "ringpack" {
        bail!("unknown benchmark `{name}` (expected ringpack)");
    }
    let kind = BroadPhaseKind::parse(&broadphase)
        .with_context(|| format!("--broadphase {broadphase}: expected parry or cells"))?;
    let r = sheardem::bench::ringpack(&input, steps, kind, skin)?;
    if json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "ringpack: {} spheres, {} steps, {} threads, broad phase {}: {:.3} s, {:.4} us/particle-step, \
             {:.3e} contact updates/s, {} contacts ({} list pairs, {} rebuilds)",
            r.particles,
            r.steps,
            r.threads,
            r.broadphase,
            r.wall_s,
            r.us_per_particle_step,
            r.contact_updates_per_s,
            r.contacts,
            r.neighbour_pairs,
            r.rebuilds
        );
        println!(
            "  stages (s): integrate {:.3}, neighbours {:.3}, contacts {:.3}, gather {:.3}",
            r.stage_s[0], r.stage_s[1], r.stage_s[2], r.stage_s[3]
        );
        println!(
            "  state: {} B per particle, {} B per list pair ({:.1} MB for this packing)",
            r.bytes_per_particle,
            r.bytes_per_pair,
            (r.bytes_per_particle * r.particles + r.bytes_per_pair * r.neighbour_pairs) as f64
                / 1e6
        );
    }
    Ok(())
}

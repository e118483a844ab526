//! The calibrated scenario a calibration leaves: `calibrate.json` and `calibrated.toml`, the
//! scenario with its fitted effects, the file the next run starts from.
use crate::Lab;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// A calibration's files in `work`: `calibrate.json` (`result`) and `calibrated.toml`, the
/// scenario with the fitted `effects`, whose errors went `before -> after`; the latter's path.
pub(crate) fn write_calibration(
    lab: &Lab,
    work: &Path,
    result: &impl serde::Serialize,
    effects: &[(String, std::collections::BTreeMap<String, f64>)],
    (before, after): (f64, f64),
) -> Result<PathBuf> {
    sheardem::output::write_atomic(
        &work.join("calibrate.json"),
        serde_json::to_string_pretty(result)?.as_bytes(),
    )?;
    let names: Vec<&str> = effects.iter().map(|e| e.0.as_str()).collect();
    let header = format!(
        "# {} calibrated by `sheardem calibrate --with {}` (error {before:.4} -> {after:.4}).\n",
        lab.model.scenario.display(),
        names.join(" --with "),
    );
    let calibrated = work.join("calibrated.toml");
    write_calibrated(
        &lab.model.scenario,
        &lab.model.set,
        effects,
        &header,
        &calibrated,
    )?;
    Ok(calibrated)
}

/// The scenario with its `--set` overrides and the calibrated effects (each with its
/// parameters), under `header`, as a file the next run starts from (a TST table is referred
/// to by its absolute path, so the file works anywhere).
fn write_calibrated(
    scenario: &Path,
    set: &[String],
    effects: &[(String, std::collections::BTreeMap<String, f64>)],
    header: &str,
    out: &Path,
) -> Result<()> {
    let text = std::fs::read_to_string(scenario)?;
    let mut table: toml::Table =
        toml::from_str(&text).with_context(|| format!("{}: invalid TOML", scenario.display()))?;
    for o in set {
        sheardem::scenario::apply_override(&mut table, o)?;
    }
    let catalogue = sheardem::effects::builtin();
    for (effect, params) in effects {
        let info = catalogue
            .info(effect)
            .with_context(|| format!("unknown effect `{effect}`"))?;
        for o in info.scenario_overrides(params) {
            sheardem::scenario::apply_override(&mut table, &o)?;
        }
    }
    let tst = table
        .get("specimen")
        .and_then(|s| s.get("tst_table"))
        .and_then(|t| t.as_str())
        .map(PathBuf::from);
    if let Some(rel) = tst.filter(|p| p.is_relative()) {
        let dir = scenario.parent().unwrap_or(Path::new("."));
        let abs = std::fs::canonicalize(dir.join(&rel))
            .with_context(|| format!("specimen.tst_table {}", rel.display()))?;
        sheardem::scenario::apply_override(
            &mut table,
            &format!("specimen.tst_table=\"{}\"", abs.display()),
        )?;
    }
    let text = header.to_string()
        + &toml::to_string(&table).context("cannot write the calibrated scenario")?;
    Ok(sheardem::output::write_atomic(out, text.as_bytes())?)
}

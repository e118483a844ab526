//! Scenario files: TOML read strictly (unknown keys are errors), `--set` overrides by dotted
//! path, and validation that names the culprit.
//!
//! Every scenario has a top-level `kind`. Kinds:
//! - `free`: a free-form verification problem ([`free::FreeScenario`]);
//! - `simple_shear`: a simple shear test ([`shear::ShearScenario`]).
//!
//! The keys of each kind are documented in `docs/scenarios.md`.

pub mod common;
pub mod free;
pub mod shear;
mod shear_checks;
pub mod simulation;

use crate::error::{bail, input_error, Context, Result};
use std::path::Path;

/// A parsed scenario of any kind.
pub enum Scenario {
    /// Free-form verification problem.
    Free(Box<free::FreeScenario>),
    /// Simple shear test.
    Shear(Box<shear::ShearScenario>),
}

/// Read `path`, apply `--set` overrides, and parse it by its `kind`.
pub fn load(path: &Path, overrides: &[String]) -> Result<Scenario> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read scenario file {}", path.display()))?;
    parse(&text, path, overrides)
}

/// Parse scenario `text` (read from `path`, which messages name), apply `--set` overrides and
/// validate it.
pub fn parse(text: &str, path: &Path, overrides: &[String]) -> Result<Scenario> {
    let mut value: toml::Table =
        toml::from_str(text).map_err(|e| input_error!("{}: invalid TOML: {e}", path.display()))?;
    for o in overrides {
        apply_override(&mut value, o).with_context(|| format!("--set {o}"))?;
    }
    let kind = value
        .get("kind")
        .and_then(|k| k.as_str())
        .ok_or_else(|| {
            input_error!(
                "{}: missing top-level key `kind` (expected \"free\" or \"simple_shear\")",
                path.display()
            )
        })?
        .to_string();
    match kind.as_str() {
        "free" => {
            let s: free::FreeScenario = toml::Value::Table(value)
                .try_into()
                .map_err(|e| input_error!("{}: {e}", path.display()))?;
            s.validate()
                .with_context(|| format!("{}", path.display()))?;
            Ok(Scenario::Free(Box::new(s)))
        }
        "simple_shear" => {
            let s: shear::ShearScenario = toml::Value::Table(value)
                .try_into()
                .map_err(|e| input_error!("{}: {e}", path.display()))?;
            s.validate()
                .with_context(|| format!("{}", path.display()))?;
            Ok(Scenario::Shear(Box::new(s)))
        }
        other => bail!(
            "{}: unknown scenario kind `{other}` (expected \"free\" or \"simple_shear\")",
            path.display()
        ),
    }
}

/// Apply `KEY=VALUE` where KEY is a dotted TOML path (array elements by index) and VALUE is a
/// TOML value (a bare word is taken as a string). `KEY=` with nothing after the `=` removes
/// the key, so that its default applies (`contact.restitution=` before giving the damping
/// ratios, which it excludes).
pub fn apply_override(root: &mut toml::Table, spec: &str) -> Result<()> {
    let (key, raw) = spec
        .split_once('=')
        .ok_or_else(|| input_error!("expected KEY=VALUE, for example shear.velocity_m_s=0.01"))?;
    let key = key.trim();
    if raw.trim().is_empty() {
        return remove_key(root, key);
    }
    let value: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {}", raw.trim())) {
        Ok(mut t) => t.remove("v").unwrap(),
        Err(_) => toml::Value::String(raw.trim().to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        bail!("empty component in key `{key}`");
    }
    let mut cur: &mut toml::Value = root
        .entry(parts[0].to_string())
        .or_insert_with(|| toml::Value::Table(Default::default()));
    if parts.len() == 1 {
        *cur = value;
        return Ok(());
    }
    for (n, part) in parts[1..].iter().enumerate() {
        let last = n + 2 == parts.len();
        cur = match cur {
            toml::Value::Table(t) => {
                if last {
                    t.insert(part.to_string(), value);
                    return Ok(());
                }
                t.entry(part.to_string())
                    .or_insert_with(|| toml::Value::Table(Default::default()))
            }
            toml::Value::Array(a) => {
                let idx: usize = part
                    .parse()
                    .map_err(|_| input_error!("`{part}` in `{key}` must be an array index"))?;
                let len = a.len();
                let slot = a.get_mut(idx).ok_or_else(|| {
                    input_error!("index {idx} in `{key}` is out of range (array has {len} entries)")
                })?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            _ => bail!("`{key}`: `{part}` is below a value that is not a table"),
        };
    }
    Ok(())
}

/// Remove a dotted key (no error when it is absent: the default applies either way).
fn remove_key(root: &mut toml::Table, key: &str) -> Result<()> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        bail!("empty component in key `{key}`");
    }
    let (last, path) = parts.split_last().expect("split gives one part at least");
    let mut cur = root;
    for part in path {
        match cur.get_mut(*part) {
            Some(toml::Value::Table(t)) => cur = t,
            Some(_) => bail!("`{key}`: `{part}` is not a table, so no key below it can be removed"),
            None => return Ok(()),
        }
    }
    cur.remove(*last);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overrides_reach_nested_tables_and_arrays() {
        let mut t: toml::Table =
            toml::from_str("a = 1\n[b]\nc = 2.0\n[[d]]\ne = [1, 2]\n").unwrap();
        apply_override(&mut t, "b.c=0.5").unwrap();
        apply_override(&mut t, "d.0.e=[3, 4]").unwrap();
        apply_override(&mut t, "f.g=hello").unwrap();
        assert_eq!(t["b"]["c"].as_float(), Some(0.5));
        assert_eq!(t["d"][0]["e"][1].as_integer(), Some(4));
        assert_eq!(t["f"]["g"].as_str(), Some("hello"));
        assert!(apply_override(&mut t, "d.7.e=1").is_err());
        assert!(apply_override(&mut t, "nokey").is_err());
    }

    #[test]
    fn an_empty_value_removes_the_key() {
        let mut t: toml::Table = toml::from_str("[b]\nc = 2.0\nd = 1\n").unwrap();
        apply_override(&mut t, "b.c=").unwrap();
        assert!(t["b"].get("c").is_none());
        assert_eq!(t["b"]["d"].as_integer(), Some(1));
        apply_override(&mut t, "x.y= ").unwrap();
        assert!(
            t.get("x").is_none(),
            "removing an absent key creates nothing"
        );
        assert!(apply_override(&mut t, "b.d.e=").is_err());
    }
}

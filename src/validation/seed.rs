//! The seed's numbers, from `seed.toml` (compiled into the program, so that the table a
//! user regenerates is the one the repository states).
use crate::error::{bail, Context, Result};
use serde::Deserialize;

/// One number of the seed and how it is judged.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedRow {
    /// What sheardem computes ([`super::quantities::compute`] knows the name).
    pub quantity: String,
    /// The scenarios it applies to (`*` matches any text).
    pub runs: Vec<String>,
    /// The seed's DEM value, judged within `tolerance`.
    pub seed: Option<f64>,
    /// Absolute tolerance around `seed`.
    pub tolerance: Option<f64>,
    /// Or the range a finding is read as.
    pub range: Option<[f64; 2]>,
    /// The laboratory's value, where the seed gives one.
    pub lab: Option<f64>,
    /// Where in the seed.
    pub source: String,
    /// The row's text.
    pub what: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    row: Vec<SeedRow>,
}

/// How a value compares with the seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// Within the tolerance or the range.
    Reproduced,
    /// Outside it.
    NotReproduced,
}

impl SeedRow {
    /// The accepted interval.
    pub fn interval(&self) -> [f64; 2] {
        match (self.range, self.seed, self.tolerance) {
            (Some(r), _, _) => r,
            (None, Some(v), Some(t)) => [v - t, v + t],
            _ => [f64::NAN, f64::NAN],
        }
    }

    /// The verdict on `value`.
    pub fn judge(&self, value: f64) -> Verdict {
        let [lo, hi] = self.interval();
        if value >= lo && value <= hi {
            Verdict::Reproduced
        } else {
            Verdict::NotReproduced
        }
    }

    /// Whether the row applies to `scenario` (a full-size scenario's path under
    /// `scenarios/`, without `.toml`).
    pub fn applies_to(&self, scenario: &str) -> bool {
        self.runs.iter().any(|p| glob(p, scenario))
    }
}

/// `pattern` with `*` for any text, matched against the whole of `text`.
fn glob(pattern: &str, text: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == text;
    }
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !text.starts_with(first) || !text[first.len()..].ends_with(last) {
        return false;
    }
    let mut rest = &text[first.len()..text.len() - last.len()];
    for mid in &parts[1..parts.len() - 1] {
        match rest.find(mid) {
            Some(i) => rest = &rest[i + mid.len()..],
            None => return false,
        }
    }
    true
}

/// The seed's rows, checked: each has a known quantity and either a value with a tolerance
/// or a range.
pub fn rows() -> Result<Vec<SeedRow>> {
    let file: File = toml::from_str(include_str!("seed.toml")).context("validation/seed.toml")?;
    for (i, r) in file.row.iter().enumerate() {
        let judged = r.range.is_some() || (r.seed.is_some() && r.tolerance.is_some());
        if !judged {
            bail!("seed.toml row {}: give seed and tolerance, or range", i + 1);
        }
        if !super::quantities::KNOWN.contains(&r.quantity.as_str()) {
            bail!("seed.toml row {}: unknown quantity {}", i + 1, r.quantity);
        }
    }
    Ok(file.row)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_match_whole_names() {
        assert!(glob("gravel/mono-*-Dr49", "gravel/mono-100kPa-Dr49"));
        assert!(!glob("gravel/mono-*-Dr49", "gravel/mono-100kPa-Dr87"));
        assert!(!glob("gravel/mono-*-Dr49", "gravel/cyclic-100kPa-Dr49"));
        assert!(glob("steel/A-1", "steel/A-1"));
        assert!(!glob("steel/A-1", "steel/A-1-bis"));
        assert!(glob("gravel/*", "gravel/x"));
    }

    #[test]
    fn every_row_of_the_seed_table_is_judged_and_known() {
        let rows = rows().unwrap();
        assert!(rows.len() >= 30);
        let r = rows.iter().find(|r| r.quantity == "phi_peak_deg").unwrap();
        assert_eq!(r.interval(), [7.0, 13.0]);
        assert_eq!(r.judge(12.9), Verdict::Reproduced);
        assert_eq!(r.judge(13.1), Verdict::NotReproduced);
    }
}

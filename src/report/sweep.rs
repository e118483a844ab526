//! The page of a sweep: `DIR/report.html` with the table of `DIR/sweep.csv` and every run's
//! shear stress and vertical stress against strain, overlaid.
use super::page::CSS;
use super::plot::{Chart, Kind, Series};
use super::{esc, Table};
use crate::error::{Context, Result};
use std::fmt::Write as _;
use std::path::Path;

/// Write `dir/report.html` (and the plots under `dir/plots/`) for the sweep in `dir`;
/// returns the plots' ids.
pub fn write(dir: &Path) -> Result<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("sweep.csv")).with_context(|| {
        format!(
            "{} is not a sweep's directory (no sweep.csv)",
            dir.display()
        )
    })?;
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = reader.headers()?.iter().map(String::from).collect();
    let rows: Vec<Vec<String>> = reader
        .records()
        .map(|r| r.map(|r| r.iter().map(String::from).collect()))
        .collect::<std::result::Result<_, _>>()?;
    let run_col = header
        .iter()
        .position(|h| h == "run")
        .context("sweep.csv has a run column")?;
    let seed_col = header.iter().position(|h| h == "seed").unwrap_or(run_col);
    let label = |row: &[String]| -> String {
        let mut parts: Vec<String> = header[..seed_col]
            .iter()
            .zip(row)
            .map(|(k, v)| format!("{}={v}", k.rsplit('.').next().unwrap_or(k)))
            .collect();
        parts.push(format!("seed {}", row[seed_col]));
        parts.join(", ")
    };
    let mut tau = Chart::new("sweep-tau", "Shear stress", "shear strain (%)", "tau (kPa)");
    let mut sigma = Chart::new(
        "sweep-sigma",
        "Vertical effective stress",
        "shear strain (%)",
        "sigma'_v (kPa)",
    );
    for (k, row) in rows.iter().enumerate() {
        let shear = dir.join(&row[run_col]).join("shear.csv");
        let Ok(c) = Table::read(&shear) else { continue };
        tau = tau.with(Series::new(
            &label(row),
            c.xy("gamma_pct", "tau_kpa"),
            k,
            Kind::Line,
        ));
        sigma = sigma.with(Series::new(
            &label(row),
            c.xy("gamma_pct", "sigma_v_kpa"),
            k,
            Kind::Line,
        ));
    }
    let mut s = String::new();
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>sheardem sweep</title>\n<style>{CSS}</style></head><body>\n<h1>Sweep</h1>\n<p class=\"src\">sweep: {}</p>\n<h2>Runs</h2><table class=\"kv\"><tr>",
        esc(&dir.display().to_string())
    );
    for h in &header {
        let _ = write!(s, "<th>{}</th>", esc(h));
    }
    s.push_str("</tr>");
    for row in &rows {
        s.push_str("<tr>");
        for v in row {
            // sweep.csv's numbers are written to round-trip; the page shows four significant
            // digits
            let shown = match v.parse::<f64>() {
                Ok(x) if v.contains('e') => Sig4(x).to_string(),
                _ => v.clone(),
            };
            let _ = write!(s, "<td>{}</td>", esc(&shown));
        }
        s.push_str("</tr>");
    }
    s.push_str("</table>\n");
    std::fs::create_dir_all(dir.join("plots"))?;
    let mut ids = Vec::new();
    for c in [&tau, &sigma] {
        if c.extent().is_none() {
            continue;
        }
        ids.push(c.id.clone());
        let svg = c.svg((760, 440))?;
        crate::output::write_atomic(
            &dir.join("plots").join(format!("{}.svg", c.id)),
            svg.as_bytes(),
        )?;
        let _ = writeln!(
            s,
            "<figure class=\"plot\" id=\"{}\">{svg}<figcaption>{}</figcaption></figure>",
            c.id,
            esc(&c.title)
        );
    }
    s.push_str("</body></html>\n");
    crate::output::write_atomic(&dir.join("report.html"), s.as_bytes())?;
    Ok(ids)
}

/// A number shown with four significant digits.
struct Sig4(f64);

impl std::fmt::Display for Sig4 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() {
            return write!(f, "{x}");
        }
        let digits = (3 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
        write!(f, "{x:.digits$}")
    }
}

#[cfg(test)]
mod tests {
    use super::Sig4;

    #[test]
    fn numbers_show_four_significant_digits() {
        let shown: Vec<String> = [0.8037133, 58.81416, 0.00123456, 4321.9, 0.0]
            .iter()
            .map(|x| Sig4(*x).to_string())
            .collect();
        assert_eq!(shown, ["0.8037", "58.81", "0.001235", "4322", "0"]);
    }
}

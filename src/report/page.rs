//! The HTML around the plots: the run's summary, the comparison with the measurements, the
//! diagnosis and the calibration, and the script a browser test reads.
use super::{esc, Inputs};
use crate::lab::compare::Comparison;
use std::fmt::Write as _;

pub(super) fn page(
    inputs: &Inputs,
    summary: Option<&serde_json::Value>,
    comparison: Option<&Comparison>,
    figures: &str,
) -> String {
    let mut s = String::new();
    let title = summary
        .and_then(|v| v["title"].as_str())
        .unwrap_or("sheardem run");
    let _ = write!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title>\n<style>{CSS}</style></head><body>\n<h1>{t}</h1>\n<p class=\"src\">run: {}</p>\n",
        esc(&inputs.run.display().to_string()),
        t = esc(title)
    );
    if let Some(v) = summary {
        run_section(&mut s, v);
    }
    if let Some(c) = comparison {
        comparison_section(&mut s, c);
    }
    if let Some(d) = &inputs.diagnose {
        diagnosis_section(&mut s, d);
    }
    if let Some(c) = &inputs.calibrate {
        calibration_section(&mut s, c);
    }
    s.push_str("<h2>Plots</h2><div class=\"grid\">\n");
    s.push_str(figures);
    let _ = write!(
        s,
        "</div>\n<p id=\"status\">no script ran</p>\n<script>{SCRIPT}</script>\n</body></html>\n"
    );
    s
}

/// The run's summary: its headline numbers and its warnings.
fn run_section(s: &mut String, v: &serde_json::Value) {
    s.push_str("<h2>Run</h2><table class=\"kv\">");
    for k in [
        "particles",
        "void_ratio_consolidated",
        "void_ratio_target",
        "height_m",
        "sigma_v0_kpa",
        "tau_peak_kpa",
        "gamma_final_pct",
        "stopped_because",
        "cycles_to_liquefaction",
        "unbalanced_ratio_mean",
        "inertial_number",
        "top_bottom_difference",
        "steps",
        "wall_s",
        "effects",
    ] {
        if let Some(x) = v.get(k) {
            let text = match x.as_f64() {
                Some(f) if !x.is_u64() => format!("{f:.5}"),
                _ => x.to_string().trim_matches('"').to_string(),
            };
            let _ = write!(s, "<tr><th>{k}</th><td>{}</td></tr>", esc(&text));
        }
    }
    s.push_str("</table>");
    if let Some(w) = v["warnings"].as_array().filter(|w| !w.is_empty()) {
        s.push_str("<ul class=\"warn\">");
        for x in w {
            let _ = write!(s, "<li>{}</li>", esc(x.as_str().unwrap_or("")));
        }
        s.push_str("</ul>");
    }
}

/// The comparison with the measurements: the error, the features and where it fails.
fn comparison_section(s: &mut String, c: &Comparison) {
    let _ = write!(
        s,
        "<h2>Against the measurements</h2><p>error {:.4} ({}; {} samples)</p>",
        c.error,
        c.channels.listed(),
        c.samples_compared
    );
    s.push_str("<table class=\"features\"><tr><th>feature</th><th>measured</th><th>simulated</th><th>relative error</th></tr>");
    let f = |x: Option<f64>| x.map(|v| format!("{v:.4}")).unwrap_or_else(|| "-".into());
    for x in &c.features {
        let _ = write!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&x.name),
            f(x.measured),
            f(x.simulated),
            f(x.rel_error)
        );
    }
    s.push_str("</table>");
    if !c.fails_at.is_empty() {
        s.push_str("<ul class=\"fail\">");
        for x in &c.fails_at {
            let _ = write!(s, "<li>{}</li>", esc(&x.note));
        }
        s.push_str("</ul>");
    }
}

/// The diagnosis' ranking, each effect with the reason it stands where it does.
fn diagnosis_section(s: &mut String, d: &serde_json::Value) {
    s.push_str("<h2>Diagnosis</h2><ol>");
    for r in d["ranking"].as_array().into_iter().flatten() {
        let _ = write!(
            s,
            "<li><b>{}</b>: {}</li>",
            esc(r["effect"].as_str().unwrap_or("?")),
            esc(r["why"].as_str().unwrap_or(""))
        );
    }
    s.push_str("</ol>");
}

/// The calibration: the error before and after, the parameters and their intervals.
fn calibration_section(s: &mut String, c: &serde_json::Value) {
    let packings = c["packings"].as_array().map_or(1, |p| p.len());
    let _ = write!(
        s,
        "<h2>Calibration</h2><p>{}: error {:.4} -> {:.4} (mean over {packings} packings), parameters {}</p>",
        esc(c["effect"].as_str().unwrap_or("?")),
        c["error_before"].as_f64().unwrap_or(f64::NAN),
        c["error_after"].as_f64().unwrap_or(f64::NAN),
        esc(&c["params"].to_string())
    );
    for (k, v) in c["interval"].as_object().into_iter().flatten() {
        let _ = write!(
            s,
            "<p>{}: 90 % interval for another packing {:.4} to {:.4}</p>",
            esc(k),
            v[0].as_f64().unwrap_or(f64::NAN),
            v[1].as_f64().unwrap_or(f64::NAN)
        );
    }
}

pub(super) const CSS: &str =
    "body{font-family:sans-serif;margin:1.5em;color:#222}h1{font-size:1.5em}\
.grid{display:flex;flex-wrap:wrap;gap:1em}figure.plot{margin:0;border:1px solid #ddd;padding:4px}\
figcaption{font-size:.85em;max-width:560px}table{border-collapse:collapse;margin:.5em 0}\
td,th{border:1px solid #ccc;padding:2px 8px;text-align:left}.warn{color:#a60}.fail{color:#b00}\
.src{color:#666;font-size:.85em}";

/// Counts the plots that were drawn and says so in #status (a browser test reads it).
const SCRIPT: &str = "(function(){var f=document.querySelectorAll('figure.plot');var ok=0;\
for(var i=0;i<f.length;i++){var s=f[i].querySelector('svg');\
if(s&&s.querySelectorAll('line,polyline,path,circle,rect').length>3&&s.getBoundingClientRect().width>0){ok++;}}\
var st=document.getElementById('status');st.textContent=ok+' of '+f.length+' plots drawn';\
st.setAttribute('data-ok',ok);st.setAttribute('data-total',f.length);})();";

//! `sheardem report`: the page of a quick run with measurements, its plots checked against the
//! data they show, and the page rendered in headless Chromium (no console messages, every
//! plot drawn, a screenshot).
use crate::common::*;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Each `<figure class="plot">` of a page: id to its data-* attributes.
pub fn figures(html: &str) -> HashMap<String, HashMap<String, String>> {
    let mut out = HashMap::new();
    for part in html.split("<figure class=\"plot\"").skip(1) {
        let tag = &part[..part.find('>').unwrap()];
        let mut attrs = HashMap::new();
        for a in tag.split_whitespace() {
            if let Some((k, v)) = a.split_once('=') {
                attrs.insert(k.to_string(), v.trim_matches('"').to_string());
            }
        }
        // the figure holds a drawn SVG with lines
        let body = &part[..part.find("</figure>").unwrap()];
        assert!(
            body.contains("<svg")
                && body.matches("<polyline").count()
                    + body.matches("<circle").count()
                    + body.matches("<rect").count()
                    > 3,
            "figure {} is empty",
            attrs["id"]
        );
        out.insert(attrs["id"].clone(), attrs);
    }
    out
}

fn chromium() -> Option<PathBuf> {
    for name in ["chromium", "chromium-browser", "google-chrome"] {
        for dir in std::env::var("PATH").unwrap_or_default().split(':') {
            let p = Path::new(dir).join(name);
            if p.exists() {
                return Some(p);
            }
        }
    }
    None
}

/// What a headless browser saw of a page.
pub struct Rendered {
    /// The DOM after scripts ran.
    pub dom: String,
    /// Console messages.
    pub console: Vec<String>,
}

/// Render `page` in headless Chromium: the DOM after scripts and the console messages, and a
/// screenshot into `shot`. `None` when no Chromium is installed and SHEARDEM_REQUIRE_BROWSER
/// is unset (CI sets it, so there the browser test cannot be skipped).
pub fn render(page: &Path, shot: &Path) -> Option<Rendered> {
    let Some(exe) = chromium() else {
        assert!(
            std::env::var_os("SHEARDEM_REQUIRE_BROWSER").is_none(),
            "SHEARDEM_REQUIRE_BROWSER is set but no chromium is installed"
        );
        eprintln!("no chromium installed: the browser check of the report is skipped");
        return None;
    };
    let profile = tempfile::tempdir().unwrap();
    let url = format!("file://{}", page.canonicalize().unwrap().display());
    let base = |extra: &[&str]| {
        let mut c = Command::new(&exe);
        c.args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            &format!("--user-data-dir={}", profile.path().display()),
        ]);
        c.args(extra);
        c.arg(&url);
        c.output().expect("chromium runs")
    };
    let o = base(&["--enable-logging=stderr", "--v=0", "--dump-dom"]);
    let console = String::from_utf8_lossy(&o.stderr)
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(String::from)
        .collect();
    let dom = String::from_utf8_lossy(&o.stdout).to_string();
    let o = base(&[
        "--window-size=1250,2400",
        &format!("--screenshot={}", shot.display()),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    Some(Rendered { dom, console })
}

/// The page loads with no console message and its script counts every plot as drawn.
pub fn check_in_browser(page: &Path, plots: usize) {
    let shot = page.with_file_name("report.png");
    let Some(r) = render(page, &shot) else { return };
    assert!(r.console.is_empty(), "console: {:?}", r.console);
    let want = format!("data-ok=\"{plots}\" data-total=\"{plots}\"");
    assert!(
        r.dom.contains(&want),
        "status: {}",
        r.dom
            .split("id=\"status\"")
            .nth(1)
            .map(|s| &s[..s.len().min(120)])
            .unwrap_or("missing")
    );
    // a screenshot of a page of plots is far from blank
    let png = std::fs::read(&shot).unwrap();
    assert!(
        png.starts_with(b"\x89PNG") && png.len() > 50_000,
        "{} bytes",
        png.len()
    );
}

#[test]
fn the_browser_check_catches_a_broken_page() {
    let t = tmp();
    let page = write(
        t.path(),
        "bad.html",
        "<html><body><figure class=\"plot\"></figure><p id=\"status\">x</p>\
         <script>console.error('boom'); missing();</script></body></html>",
    );
    let Some(r) = render(&page, &t.path().join("bad.png")) else {
        return;
    };
    assert_eq!(r.console.len(), 2, "{:?}", r.console);
    assert!(!r.dom.contains("data-ok"));
}

fn range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    v.filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, x| {
            (a.0.min(x), a.1.max(x))
        })
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-12)
}

#[test]
fn report_of_a_quick_run_with_measurements() {
    let t = tmp();
    let sc = "scenarios/quick/shear_box/steel-box.toml";
    let run = t.path().join("run");
    sheardem_ok(&["run", sc, "--out", run.to_str().unwrap(), "--quiet"]);
    // the "laboratory" had rough walls
    let lab = t.path().join("lab.csv");
    synth_hidden(sc, &lab, "device.ring_friction=0.2", 0.01, 300);
    sheardem_ok(&[
        "report",
        run.to_str().unwrap(),
        "--measured",
        lab.to_str().unwrap(),
    ]);
    let html = std::fs::read_to_string(run.join("report.html")).unwrap();
    let figs = figures(&html);
    for id in [
        "tau-gamma",
        "sigma-gamma",
        "ru-gamma",
        "stress-ratio",
        "stress-path",
        "ring-profiles",
        "ms1-boundary",
        "nonuniformity",
        "quasi-static",
    ] {
        assert!(figs.contains_key(id), "no plot {id}");
        assert!(run.join(format!("plots/{id}.svg")).exists());
    }
    // self-contained: nothing is fetched
    assert!(
        !html.contains("http://")
            || html.matches("http://").count()
                == html.matches("http://www.w3.org/2000/svg").count()
    );
    assert!(!html.contains("https://") && !html.contains("<link"));
    // the axes show the data: tau-gamma spans the simulated and measured strains and stresses
    let shear = read_csv(&run.join("shear.csv"));
    let meas = read_csv(&lab);
    let g = range(
        shear
            .iter()
            .map(|r| f(r, "gamma_pct"))
            .chain(meas.iter().map(|r| f(r, "gamma_pct"))),
    );
    let tau = range(
        shear
            .iter()
            .map(|r| f(r, "tau_kpa"))
            .chain(meas.iter().map(|r| f(r, "tau_kpa"))),
    );
    let a = &figs["tau-gamma"];
    let num = |k: &str| a[k].parse::<f64>().unwrap();
    assert!(
        close(num("data-x-min"), g.0) && close(num("data-x-max"), g.1),
        "{a:?} vs {g:?}"
    );
    assert!(
        close(num("data-y-min"), tau.0) && close(num("data-y-max"), tau.1),
        "{a:?} vs {tau:?}"
    );
    assert_eq!(
        a["data-points"].parse::<usize>().unwrap(),
        shear.len() + meas.len()
    );
    // the stress path's x axis is sigma'_v
    let sv = range(
        shear
            .iter()
            .map(|r| f(r, "sigma_v_kpa"))
            .chain(meas.iter().map(|r| f(r, "sigma_v_kpa"))),
    );
    let p = &figs["stress-path"];
    assert!(
        close(p["data-x-max"].parse().unwrap(), sv.1),
        "{p:?} vs {sv:?}"
    );
    // the misfit is located: the comparison's fails_at ranges are shaded and the features listed
    let cmp: serde_json::Value = serde_json::from_str(&sheardem_ok(&[
        "compare",
        "--measured",
        lab.to_str().unwrap(),
        "--simulated",
        run.to_str().unwrap(),
        "--json",
    ]))
    .unwrap();
    for fa in cmp["fails_at"].as_array().unwrap() {
        assert!(html.contains(fa["note"].as_str().unwrap()), "{fa}");
    }
    assert!(html.contains("peak"), "feature table missing");
    check_in_browser(&run.join("report.html"), figs.len());
}

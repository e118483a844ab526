//! `sheardem sweep` on this machine: the product of the varied values and seeds as runs,
//! sweep.csv and its page, a sweep run again reusing what finished, bad values refused
//! before anything runs.
use crate::common::*;

const LAB_BOX: &str = "scenarios/quick/shear_box/lab-box.toml";

#[test]
fn a_sweep_runs_the_product_writes_its_table_and_reuses_finished_runs() {
    let t = tmp();
    let out = t.path().join("sweep");
    let args = [
        "sweep",
        LAB_BOX,
        "--vary",
        "contact.friction=0.2,0.4",
        "--set",
        "shear.target_strain_pct=0.6",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--json",
    ];
    let v: serde_json::Value = serde_json::from_str(&sheardem_ok(&args)).unwrap();
    assert_eq!(
        (v["runs"].as_u64(), v["reused"].as_u64()),
        (Some(2), Some(0))
    );
    let rows = read_csv(&out.join("sweep.csv"));
    assert_eq!(rows.len(), 2);
    for (row, mu) in rows.iter().zip(["0.2", "0.4"]) {
        assert_eq!(row["contact.friction"], mu);
        assert_eq!(row["status"], "ok");
        assert_eq!(row["seed"], "1", "the scenario's own seed without --seeds");
        // each row's numbers are its own run's summary
        let s: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(&row["run"]).join("summary.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(f(row, "steps"), s["steps"].as_f64().unwrap());
        let tau = s["tau_peak_kpa"].as_f64().unwrap();
        assert!((f(row, "tau_peak_kpa") - tau).abs() <= 1e-5 * tau);
        // 5 % is not reached in a 0.6 % test
        assert_eq!(row["stress_ratio_5pct"], "");
    }
    // more friction, more shear resistance: the rows are not swapped or copied
    assert!(f(&rows[1], "tau_peak_kpa") > 1.2 * f(&rows[0], "tau_peak_kpa"));
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(page.contains("id=\"sweep-tau\"") && page.contains("friction=0.4, seed 1"));
    // `sheardem report` on the sweep's directory writes the sweep's page again
    std::fs::remove_file(out.join("report.html")).unwrap();
    let said = sheardem_ok(&["report", out.to_str().unwrap()]);
    assert!(said.contains("sweep-tau"), "{said}");
    assert_eq!(
        std::fs::read_to_string(out.join("report.html")).unwrap(),
        page
    );
    // again into the same directory: nothing is run again
    let before = std::fs::read(out.join("run-001/summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&sheardem_ok(&args)).unwrap();
    assert_eq!(v["reused"].as_u64(), Some(2));
    assert_eq!(
        std::fs::read(out.join("run-001/summary.json")).unwrap(),
        before
    );
    // a run another build made is made again: its key names the build
    let s: serde_json::Value = serde_json::from_slice(&before).unwrap();
    let build = s["sheardem"].as_str().unwrap().to_string();
    assert!(
        build.starts_with("sheardem ") && build.contains(" build "),
        "{build}"
    );
    let other = rows
        .iter()
        .map(|r| &r["run"])
        .find(|r| *r != "run-001")
        .unwrap();
    let key = out.join(other).join("sweep.key");
    let written = std::fs::read_to_string(&key).unwrap();
    assert!(written.contains(&build), "{written}");
    std::fs::write(
        &key,
        written.replace(&build, "sheardem 0.0.1 build 0123456789abcdef"),
    )
    .unwrap();
    let v: serde_json::Value = serde_json::from_str(&sheardem_ok(&args)).unwrap();
    assert_eq!(v["reused"].as_u64(), Some(1));
    assert_eq!(std::fs::read_to_string(&key).unwrap(), written);
}

#[test]
fn a_bad_sweep_value_is_refused_before_any_run() {
    let t = tmp();
    let out = t.path().join("sweep");
    let o = sheardem(&[
        "sweep",
        LAB_BOX,
        "--vary",
        "contact.friction=0.3,-1",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("contact.friction=-1") && err.contains("friction"),
        "{err}"
    );
    assert!(
        !out.join("run-000").exists(),
        "nothing runs before the values are checked"
    );
    let o = sheardem(&[
        "sweep",
        LAB_BOX,
        "--vary",
        "contact.friction",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("expected KEY=V1,V2"));
    let o = sheardem(&[
        "sweep",
        LAB_BOX,
        "--seeds",
        "2",
        "--executor",
        "pbs",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("executor `pbs`"));
}

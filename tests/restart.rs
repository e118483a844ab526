//! Checkpoints and --resume: a run killed with SIGKILL during shear resumes from the
//! consolidated checkpoint and ends with byte-identical outputs; damaged and foreign
//! checkpoints are refused.
use crate::common::*;
use std::process::Command;
use std::time::{Duration, Instant};

const SCENARIO: &str = "scenarios/quick/shear_box/steel-box.toml";

fn files(dir: &std::path::Path) -> Vec<Vec<u8>> {
    ["shear.csv", "rings.csv", "consolidation.csv"]
        .iter()
        .map(|f| {
            std::fs::read(dir.join(f))
                .unwrap_or_else(|_| panic!("{f} missing in {}", dir.display()))
        })
        .collect()
}

#[test]
fn killed_run_resumes_to_identical_outputs() {
    let t = tmp();
    let whole = t.path().join("whole");
    sheardem_ok(&["run", SCENARIO, "--out", whole.to_str().unwrap(), "--quiet"]);
    assert!(whole.join("checkpoints/consolidated.ckpt").exists());

    let killed = t.path().join("killed");
    let mut child = Command::new(bin())
        .args([
            "run",
            SCENARIO,
            "--out",
            killed.to_str().unwrap(),
            "--quiet",
        ])
        .current_dir(root())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !killed.join("checkpoints/consolidated.ckpt").exists() {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no checkpoint appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300)); // now in shear
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(
        !killed.join("summary.json").exists(),
        "the run was killed before it finished"
    );
    sheardem_ok(&[
        "run",
        SCENARIO,
        "--out",
        killed.to_str().unwrap(),
        "--quiet",
        "--resume",
    ]);
    assert!(
        files(&whole) == files(&killed),
        "resumed outputs differ from the uninterrupted run"
    );
}

#[test]
fn damaged_or_foreign_checkpoints_are_refused() {
    let t = tmp();
    let dir = t.path().join("run");
    sheardem_ok(&[
        "run",
        SCENARIO,
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
        "--set",
        "shear.target_strain_pct=0.2",
    ]);
    let ck = dir.join("checkpoints/consolidated.ckpt");
    // an override that makes another specimen than the one it was written for (shear
    // settings may change: they are not part of the consolidated state)
    let o = sheardem(&[
        "run",
        SCENARIO,
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
        "--resume",
        "--set",
        "consolidation.sigma_v_kpa=150",
    ]);
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("another scenario"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // damaged
    let mut bytes = std::fs::read(&ck).unwrap();
    bytes.truncate(bytes.len() / 2);
    std::fs::write(&ck, bytes).unwrap();
    let o = sheardem(&[
        "run",
        SCENARIO,
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
        "--resume",
        "--set",
        "shear.target_strain_pct=0.2",
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("damaged") && !err.contains("panicked"),
        "{err}"
    );
}

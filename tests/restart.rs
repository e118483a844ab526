//! Checkpoints and --resume: a run killed with SIGKILL during preparation or shear resumes
//! from its newest checkpoint (none, the consolidated specimen, or the shear stage under way)
//! and ends with byte-identical outputs; damaged and foreign checkpoints are refused.
use crate::common::*;
use std::process::Command;
use std::time::{Duration, Instant};

const SCENARIO: &str = "scenarios/quick/shear_box/steel-box.toml";

fn files(dir: &std::path::Path) -> Vec<Vec<u8>> {
    [
        "shear.csv",
        "rings.csv",
        "consolidation.csv",
        "ms.csv",
        "ms_uniformity.csv",
        "ms_layout.csv",
        "vtk/particles.pvd",
    ]
    .iter()
    .map(|f| {
        std::fs::read(dir.join(f)).unwrap_or_else(|_| panic!("{f} missing in {}", dir.display()))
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
    let resume = |set: &str| {
        sheardem(&[
            "run",
            SCENARIO,
            "--out",
            dir.to_str().unwrap(),
            "--quiet",
            "--resume",
            "--set",
            set,
        ])
    };
    // an override that makes another specimen than the one it was written for (shear
    // settings may change: they are not part of the consolidated state)
    let o = resume("consolidation.sigma_v_kpa=150");
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("another scenario"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let original = std::fs::read(&ck).unwrap();
    // of an older format, whose layout after the head differs: refused for its format
    // (bincode: the magic string's u64 length and 19 bytes, then the u32 format)
    let magic = b"sheardem-checkpoint";
    assert_eq!(&original[8..27], magic);
    let mut old = original[..27].to_vec();
    old.extend_from_slice(&2u32.to_le_bytes());
    old.extend_from_slice(&[0u8; 16]);
    std::fs::write(&ck, &old).unwrap();
    let o = resume("shear.target_strain_pct=0.2");
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!(
            "checkpoint format 2, this build reads format {}",
            sheardem::protocol::checkpoint::CHECKPOINT_FORMAT
        )),
        "{err}"
    );
    // written by another build (the digest in its build line changed, same length): refused,
    // naming both builds
    let at = original
        .windows(7)
        .position(|w| w == b" build ")
        .expect("the checkpoint names its build")
        + 7;
    let mut other = original.clone();
    for b in &mut other[at..at + 16] {
        *b = if *b == b'0' { b'1' } else { b'0' };
    }
    // the build line's prefix, `sheardem VERSION build `, is every build's
    let build = sheardem::build_id::build_id();
    let prefix = &build[..build.find(" build ").unwrap() + 7];
    let theirs = String::from_utf8(other[at - prefix.len()..at + 16].to_vec()).unwrap();
    assert!(theirs.starts_with(prefix), "{theirs}");
    std::fs::write(&ck, &other).unwrap();
    let o = resume("shear.target_strain_pct=0.2");
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!("was written by {theirs}, and this is sheardem "))
            && err.contains("without --resume"),
        "{err}"
    );
    std::fs::write(&ck, &original).unwrap();
    // damaged
    let mut bytes = std::fs::read(&ck).unwrap();
    bytes.truncate(bytes.len() / 2);
    std::fs::write(&ck, bytes).unwrap();
    let o = resume("shear.target_strain_pct=0.2");
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("damaged") && !err.contains("panicked"),
        "{err}"
    );
}

/// Start a run of the box with `extra` arguments into `dir`, return the child.
fn spawn(dir: &std::path::Path, extra: &[&str]) -> std::process::Child {
    Command::new(bin())
        .args(["run", SCENARIO, "--out", dir.to_str().unwrap(), "--quiet"])
        .args(extra)
        .current_dir(root())
        .spawn()
        .unwrap()
}

fn wait_for(path: &std::path::Path, after: Option<std::time::SystemTime>) {
    let start = Instant::now();
    loop {
        if let Ok(m) = std::fs::metadata(path) {
            if after.is_none_or(|t| m.modified().unwrap() > t) {
                return;
            }
        }
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "{} did not appear",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// SIGKILL during preparation, then twice during shear at moments that vary from run to run
/// (each after a fresh shear checkpoint): every resume goes on from the newest checkpoint and
/// the outputs are byte-identical to an uninterrupted run.
#[test]
fn killed_in_every_stage_resumes_from_the_newest_checkpoint() {
    // a shear checkpoint every 0.2 s of wall-clock time, over 4 % of strain, with two effects
    // that keep state of their own (the friction schedule's strain path, the compliant cap's
    // reference)
    let args = [
        "--set",
        "simulation.checkpoint_interval_s=0.2",
        "--set",
        "shear.target_strain_pct=4",
        "--set",
        "effects.friction_schedule.enabled=true",
        "--set",
        "effects.vertical_compliance.stiffness_n_m=1e7",
    ];
    let t = tmp();
    let whole = t.path().join("whole");
    let mut child = spawn(&whole, &args);
    assert!(child.wait().unwrap().success());
    assert!(
        !whole.join("checkpoints/shear.ckpt").exists(),
        "a finished run leaves no shear checkpoint"
    );

    let killed = t.path().join("killed");
    let jitter = || {
        let ns = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .subsec_nanos();
        Duration::from_millis(u64::from(ns % 150))
    };
    // 1. in preparation: no checkpoint yet, so the resume starts over
    let mut child = spawn(&killed, &args);
    std::thread::sleep(Duration::from_millis(200) + jitter());
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!killed.join("checkpoints/consolidated.ckpt").exists());
    let mut resumed = args.to_vec();
    resumed.push("--resume");
    // 2. and 3. in shear, each after a new shear checkpoint
    let ck = killed.join("checkpoints/shear.ckpt");
    let mut last = None;
    for _ in 0..2 {
        let mut child = spawn(&killed, &resumed);
        wait_for(&ck, last);
        std::thread::sleep(jitter());
        child.kill().unwrap();
        child.wait().unwrap();
        assert!(
            !killed.join("summary.json").exists(),
            "killed before the end"
        );
        last = Some(std::fs::metadata(&ck).unwrap().modified().unwrap());
    }
    let mut r = resumed.clone();
    r.push("--json");
    let mut a = vec![
        "run",
        SCENARIO,
        "--out",
        killed.to_str().unwrap(),
        "--quiet",
    ];
    a.extend_from_slice(&r);
    let summary: serde_json::Value = serde_json::from_str(&sheardem_ok(&a)).unwrap();
    assert!(
        summary["resumed_at_step"].as_u64().is_some(),
        "the last run went on from the shear checkpoint: {summary}"
    );
    for (k, (x, y)) in files(&whole).iter().zip(files(&killed)).enumerate() {
        assert!(*x == y, "output {k} differs from the uninterrupted run");
    }
}

#[test]
fn a_prepared_specimen_shears_to_the_same_bytes_as_a_whole_run() {
    let t = tmp();
    let seed = ["--seed", "3", "--set", "shear.target_strain_pct=0.5"];
    let whole = t.path().join("whole");
    let mut args = vec!["run", SCENARIO, "--out", whole.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(&seed);
    sheardem_ok(&args);
    let prepared = t.path().join("prepared");
    let mut args = vec![
        "prepare",
        SCENARIO,
        "--out",
        prepared.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(&seed);
    let said = sheardem_ok(&args);
    assert!(said.contains("--resume"), "{said}");
    assert!(!prepared.join("shear.csv").exists());
    let mut args = vec![
        "run",
        SCENARIO,
        "--out",
        prepared.to_str().unwrap(),
        "--quiet",
        "--resume",
    ];
    args.extend_from_slice(&seed);
    sheardem_ok(&args);
    assert!(files(&whole) == files(&prepared), "outputs differ");
}

/// A prepared specimen sheared at its scenario's timestep and at a shear stage's own
/// (`shear.dt_s`, 1.75 x): both shear the same consolidated specimen (one preparation, the same
/// void ratio and coordination), the longer step takes 1.75 x fewer steps after the fixed warm
/// steps, and the time column stays physical time (both reach the target strain at the same
/// time, to the height the warm steps leave). A shear timestep beyond the stable limit is refused on
/// the prepared directory too, naming the key; a mass scaling of the shear alone
/// (`shear.density_scaling`) raises that limit by its square root and the inertial number
/// with it.
#[test]
fn a_prepared_specimen_shears_at_the_shear_stages_own_timestep() {
    let t = tmp();
    let prep = t.path().join("prep");
    sheardem_ok(&[
        "prepare",
        SCENARIO,
        "--out",
        prep.to_str().unwrap(),
        "--quiet",
    ]);
    let prepared: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(prep.join("prepare.json")).unwrap()).unwrap();
    let prep_steps = prepared["steps"].as_u64().unwrap();
    let shear = |name: &str, set: &[&str]| {
        let dir = t.path().join(name);
        std::fs::create_dir_all(dir.join("checkpoints")).unwrap();
        std::fs::copy(
            prep.join("checkpoints/consolidated.ckpt"),
            dir.join("checkpoints/consolidated.ckpt"),
        )
        .unwrap();
        let mut args: Vec<String> = ["run", SCENARIO, "--out", dir.to_str().unwrap(), "--resume"]
            .map(String::from)
            .to_vec();
        for s in set {
            args.extend(["--set".to_string(), s.to_string()]);
        }
        args.push("--quiet".into());
        (dir, args)
    };
    let summary = |dir: &std::path::Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
    };
    let run = |name: &str, set: &[&str]| {
        let (dir, args) = shear(name, set);
        let args: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        sheardem_ok(&args);
        let last = read_csv(&dir.join("shear.csv")).pop().unwrap();
        (summary(&dir), f(&last, "time_s"))
    };
    let (same, t_same) = run("same", &[]);
    let (long, t_long) = run("long", &["shear.dt_s=1.75e-6"]);
    for key in ["void_ratio_consolidated", "coordination_consolidated"] {
        assert_eq!(same[key], long[key], "{key}: one specimen");
    }
    let warm = 1000.0;
    let steps = |s: &serde_json::Value| s["steps"].as_u64().unwrap() as f64 - prep_steps as f64;
    let ratio = (steps(&same) - warm) / (steps(&long) - warm);
    close(
        "shear steps at 1e-6 s over those at 1.75e-6 s",
        ratio,
        1.75,
        0.01,
    );
    // the heights after the warm steps differ by a few parts in 1e5
    close(
        "time to the target strain at 1.75e-6 s",
        t_long,
        t_same,
        1e-3,
    );
    let (_, args) = shear("unstable", &["shear.dt_s=5e-6"]);
    let args: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    expect_error(&args, "shear.dt_s = 5.0000e-6 s exceeds the stable limit");
    // a mass scaling of the shear alone raises the stable limit by its square root: 4 is
    // not enough for 5e-6 s (twice the box's critical step, 5.14e-6 s, times 0.35), 9 is
    let (_, args) = shear(
        "unstable-scaled",
        &["shear.dt_s=5e-6", "shear.density_scaling=4"],
    );
    let args: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    expect_error(
        &args,
        "shear.dt_s = 5.0000e-6 s exceeds the stable limit 3.5957e-6 s (0.35 x the critical timestep 1.0273e-5 s)",
    );
    let (heavy, t_heavy) = run("heavy", &["shear.dt_s=5e-6", "shear.density_scaling=9"]);
    assert_eq!(
        same["void_ratio_consolidated"], heavy["void_ratio_consolidated"],
        "one specimen"
    );
    assert_eq!(heavy["density_scaling"], 1.0);
    assert_eq!(heavy["shear_density_scaling"], 9.0);
    assert_eq!(same["shear_density_scaling"], 1.0);
    close(
        "shear steps at 1e-6 s over those at 5e-6 s",
        (steps(&same) - warm) / (steps(&heavy) - warm),
        5.0,
        0.01,
    );
    close("time to the target strain at 5e-6 s", t_heavy, t_same, 1e-3);
    // I = gamma_dot d sqrt(rho / p): nine times the inertia, three times the number
    close(
        "inertial number at a mass scaling of 9 over the real masses'",
        heavy["inertial_number"].as_f64().unwrap() / same["inertial_number"].as_f64().unwrap(),
        3.0,
        0.02,
    );
}

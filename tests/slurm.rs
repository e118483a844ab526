//! The Slurm executor on a one-node cluster (`.ci/slurm-up` starts one on localhost): a
//! study through Slurm gives the same numbers as on this machine, a cancelled task is
//! submitted again and goes on from its checkpoint, a killed driver started again with
//! `--resume` makes nothing again, and a failing task's error reaches the user. Where no
//! cluster answers, the tests say so and pass, unless `SHEARDEM_REQUIRE_SLURM=1` (set by
//! `.ci/run`), which makes a missing cluster a failure.
use crate::common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const LAB_BOX: &str = "scenarios/quick/shear_box/lab-box.toml";

/// Whether a cluster answers with an idle node.
fn cluster() -> bool {
    let up = Command::new("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .is_ok_and(|o| {
            let states = String::from_utf8_lossy(&o.stdout);
            o.status.success() && ["idle", "mix", "alloc"].iter().any(|s| states.contains(s))
        });
    if !up {
        assert!(
            std::env::var("SHEARDEM_REQUIRE_SLURM").as_deref() != Ok("1"),
            "SHEARDEM_REQUIRE_SLURM=1 but no Slurm cluster answers `sinfo` (start one with .ci/slurm-up)"
        );
        eprintln!("no Slurm cluster answers `sinfo`: the Slurm executor's test is skipped");
    }
    up
}

/// A cluster configuration that polls often.
fn config(dir: &Path) -> PathBuf {
    write(
        dir,
        "cluster.toml",
        "[cluster]\nexecutor = \"slurm\"\npoll_s = 0.3\nmax_running = 2\n",
    )
}

/// sweep.csv without its wall-clock column.
fn table_without_times(path: &Path) -> Vec<Vec<(String, String)>> {
    read_csv(path)
        .into_iter()
        .map(|r| {
            let mut v: Vec<(String, String)> =
                r.into_iter().filter(|(k, _)| k != "wall_s").collect();
            v.sort();
            v
        })
        .collect()
}

/// The job ids a study submitted, from its `slurm/` folder.
fn job_ids(slurm_dir: &Path) -> Vec<String> {
    let mut ids: Vec<String> = std::fs::read_dir(slurm_dir)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .filter(|e| e.path().extension().is_some_and(|x| x == "job"))
                .filter_map(|e| std::fs::read_to_string(e.path()).ok())
                .map(|t| t.trim().to_string())
                .collect()
        })
        .unwrap_or_default();
    ids.sort();
    ids
}

/// Wait for `what` to hold, at most `limit`.
fn wait_for(limit: Duration, what: &str, mut f: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !f() {
        assert!(t0.elapsed() < limit, "gave up waiting for {what}");
        std::thread::sleep(Duration::from_millis(200));
    }
}

#[test]
fn a_sweep_through_slurm_equals_the_local_sweep_and_survives_a_cancelled_task() {
    if !cluster() {
        return;
    }
    let t = tmp();
    let cfg = config(t.path());
    let args = |out: &Path| -> Vec<String> {
        [
            "sweep",
            LAB_BOX,
            "--vary",
            "contact.friction=0.25,0.35",
            "--seeds",
            "2",
            "--set",
            "shear.target_strain_pct=1.5",
            "--set",
            "simulation.checkpoint_interval_s=0.3",
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--json",
        ]
        .map(String::from)
        .to_vec()
    };
    let local = t.path().join("local");
    let a = args(&local);
    sheardem_ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    // the same sweep on the cluster; one task is cancelled once it has checkpointed
    let remote = t.path().join("slurm");
    let mut b = args(&remote);
    b.extend(["--cluster-config".into(), cfg.to_str().unwrap().into()]);
    let driver = Command::new(bin())
        .args(&b)
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut cancelled = None;
    wait_for(
        Duration::from_secs(240),
        "a task's shear checkpoint",
        || {
            let Some(job) = job_ids(&remote.join("slurm")).into_iter().next() else {
                return false;
            };
            for i in 0..4 {
                let ck = remote.join(format!("run-{i:03}/checkpoints/shear.ckpt"));
                if ck.exists() {
                    let status = Command::new("scancel")
                        .arg(format!("{job}_{i}"))
                        .status()
                        .unwrap();
                    assert!(status.success());
                    cancelled = Some(i);
                    return true;
                }
            }
            false
        },
    );
    let o = driver.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        v["resubmitted_tasks"].as_u64().unwrap() >= 1,
        "the cancelled task was not submitted again: {v}"
    );
    assert_eq!(v["failed"].as_array().unwrap().len(), 0, "{v}");
    assert_eq!(
        table_without_times(&local.join("sweep.csv")),
        table_without_times(&remote.join("sweep.csv"))
    );
    for i in 0..4 {
        let run = format!("run-{i:03}/shear.csv");
        assert_eq!(
            std::fs::read(local.join(&run)).unwrap(),
            std::fs::read(remote.join(&run)).unwrap(),
            "{run} differs between the local and the Slurm sweep"
        );
    }
    // the task submitted again went on from its checkpoint
    let i = cancelled.unwrap();
    let s: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(remote.join(format!("run-{i:03}/summary.json"))).unwrap(),
    )
    .unwrap();
    assert!(
        s["resumed_at_step"].as_u64().is_some(),
        "run {i} started again from the beginning: {s}"
    );
}

/// Measurements of the lab box at `strain` from another packing, with `hidden` set.
fn lab_data(dir: &Path, strain: &str, hidden: &str) -> PathBuf {
    let measured = dir.join("lab.csv");
    sheardem_ok(&[
        "synth",
        LAB_BOX,
        "--set",
        strain,
        "--set",
        hidden,
        "--out",
        measured.to_str().unwrap(),
        "--noise",
        "0.01",
        "--quiet",
    ]);
    measured
}

/// The arguments of a study of the lab box at `strain` into `out`, then `extra`.
fn study_args(
    command: &str,
    strain: &str,
    measured: &Path,
    out: &Path,
    extra: &[&str],
) -> Vec<String> {
    let mut a: Vec<String> = [
        command,
        LAB_BOX,
        "--set",
        strain,
        "--measured",
        measured.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--json",
    ]
    .map(String::from)
    .to_vec();
    a.extend(extra.iter().map(|x| x.to_string()));
    a
}

/// Run to success and read the JSON it printed.
fn json_of(args: &[String]) -> serde_json::Value {
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    serde_json::from_str(&sheardem_ok(&a)).unwrap()
}

#[test]
fn a_diagnosis_through_slurm_killed_and_resumed_equals_the_local_one() {
    if !cluster() {
        return;
    }
    let t = tmp();
    let cfg = config(t.path());
    let strain = "shear.target_strain_pct=0.6";
    // the laboratory's specimen: another packing, with a lower cap friction
    let measured = lab_data(t.path(), strain, "device.cap_friction=0.3");
    let local = t.path().join("local");
    json_of(&study_args("diagnose", strain, &measured, &local, &[]));
    let remote = t.path().join("slurm");
    let mut b = study_args(
        "diagnose",
        strain,
        &measured,
        &remote,
        &["--cluster-config", cfg.to_str().unwrap()],
    );
    // the driver is killed once some runs of its first round have finished
    let mut driver = Command::new(bin())
        .args(&b)
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let finished = || -> Vec<(PathBuf, std::time::SystemTime)> {
        let mut v: Vec<_> = std::fs::read_dir(&remote)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .map(|e| e.path().join("run.key"))
                    .filter_map(|p| {
                        let m = std::fs::metadata(&p).ok()?.modified().ok()?;
                        Some((p, m))
                    })
                    .collect()
            })
            .unwrap_or_default();
        v.sort();
        v
    };
    wait_for(Duration::from_secs(300), "two finished runs", || {
        finished().len() >= 2
    });
    driver.kill().unwrap();
    driver.wait().unwrap();
    let before = finished();
    b.push("--resume".into());
    let mut v = json_of(&b);
    // nothing that had finished was made again
    let after = finished();
    for (p, m) in &before {
        let again = after.iter().find(|a| &a.0 == p).map(|a| a.1);
        assert_eq!(again, Some(*m), "{} was made again", p.display());
    }
    assert!(
        v["reused_runs"].as_u64().unwrap() as usize >= before.len(),
        "{v}"
    );
    let cluster = v.as_object_mut().unwrap().remove("cluster");
    assert!(cluster.is_some(), "a study on Slurm reports its jobs");
    let mut w: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(local.join("diagnose.json")).unwrap())
            .unwrap();
    for x in [&mut v, &mut w] {
        x.as_object_mut().unwrap().remove("reused_runs");
    }
    assert_eq!(
        v, w,
        "the diagnosis through Slurm differs from the local one"
    );
}

#[test]
fn a_failing_task_shows_its_error_and_the_command_fails() {
    if !cluster() {
        return;
    }
    let t = tmp();
    let cfg = config(t.path());
    let out = t.path().join("sweep");
    let o = sheardem(&[
        "sweep",
        LAB_BOX,
        "--vary",
        "device.shear_box.height_m=0.012",
        "--out",
        out.to_str().unwrap(),
        "--cluster-config",
        cfg.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(
        !o.status.success(),
        "a sweep whose every run failed succeeded"
    );
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("the device is too small for the specimen"),
        "the task's error did not reach the user: {text}"
    );
    let rows = read_csv(&out.join("sweep.csv"));
    assert!(rows[0]["status"].starts_with("failed: the device is too small"));
}

#[test]
fn a_calibration_through_slurm_equals_the_local_one() {
    if !cluster() {
        return;
    }
    let t = tmp();
    let cfg = config(t.path());
    let strain = "shear.target_strain_pct=0.8";
    let measured = lab_data(t.path(), strain, "effects.device_friction.force_n=15");
    let fit = [
        "--with",
        "device_friction",
        "--iterations",
        "6",
        "--batch",
        "3",
    ];
    let mut v = json_of(&study_args(
        "calibrate",
        strain,
        &measured,
        &t.path().join("local"),
        &fit,
    ));
    let mut on_slurm = fit.to_vec();
    on_slurm.extend(["--cluster-config", cfg.to_str().unwrap()]);
    let mut w = json_of(&study_args(
        "calibrate",
        strain,
        &measured,
        &t.path().join("slurm"),
        &on_slurm,
    ));
    let cluster = w.as_object_mut().unwrap().remove("cluster").unwrap();
    // the baseline, two rounds of three, the surrogate's minimum unless it was tried, and up
    // to three rounds of one or two points for the interval: a job array each
    let history = v["history"].as_array().unwrap().len();
    assert!((7..=14).contains(&history), "{v}");
    let jobs = cluster["jobs"].as_array().unwrap().len();
    assert!(
        jobs >= 3 && jobs <= history - 4 && jobs <= 7,
        "{history} points: {cluster}"
    );
    v.as_object_mut().unwrap().remove("cluster");
    assert_eq!(
        v, w,
        "the calibration through Slurm differs from the local one"
    );
}

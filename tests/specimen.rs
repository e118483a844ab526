//! Specimen generators and the synthetic TST table.
use crate::common::root;
use sheardem::specimen::{placement, tst, Grain};

fn gravel() -> tst::EquivalentSpheres {
    let table = tst::read(&root().join("scenarios/gravel/tst-synthetic.csv")).unwrap();
    assert_eq!(table.len(), 25_500);
    tst::equivalent_spheres(&table, 14.0, 2.65, 0.0037, 0.3).unwrap()
}

#[test]
fn synthetic_tst_table_honours_the_published_facts() {
    let s = gravel();
    let n = s.grains.len();
    assert_eq!(n, 21_978, "spheres of at least 3.7 mm");
    assert!(s.dropped_volume_share < 0.01, "{}", s.dropped_volume_share);
    // D50 by mass
    let mut d: Vec<(f64, f64)> = s
        .grains
        .iter()
        .map(|g| (2.0 * g.radius, g.radius.powi(3)))
        .collect();
    d.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = d.iter().map(|x| x.1).sum();
    let mut acc = 0.0;
    let d50 = d.iter().find(|x| {
        acc += x.1;
        acc >= 0.5 * total
    });
    let d50 = d50.unwrap().0;
    assert!((d50 - 0.0095).abs() < 0.0004, "D50 {d50}");
    // mode of mu_r (bins of 0.005)
    let mut hist = [0usize; 60];
    for g in &s.grains {
        hist[((g.mu_r / 0.005) as usize).min(59)] += 1;
    }
    let mode = (0..60).max_by_key(|&k| hist[k]).unwrap() as f64 * 0.005 + 0.0025;
    assert!((mode - 0.105).abs() <= 0.0051, "mode {mode}");
    let below: Vec<&Grain> = s.grains.iter().filter(|g| g.mu_r < 0.09).collect();
    let by_number = below.len() as f64 / n as f64;
    let vol = |g: &Grain| g.radius.powi(3);
    let by_volume =
        below.iter().map(|g| vol(g)).sum::<f64>() / s.grains.iter().map(vol).sum::<f64>();
    assert!((by_number - 0.17).abs() < 0.01, "by number {by_number}");
    assert!((by_volume - 0.20).abs() < 0.015, "by volume {by_volume}");
}

#[test]
fn bad_tst_rows_are_reported_by_line() {
    let bad = "d1_mm,d2_mm,aspect_ratio,sphericity\n10,8,1.25,0.7\n10,x,1.2,0.6\n";
    let e = tst::parse(bad).unwrap_err().to_string();
    assert!(e.contains("line 3") && e.contains("d2_mm"), "{e}");
    let e = tst::parse("d1_mm,d2_mm,sphericity\n1,1,0.5\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("aspect_ratio"), "{e}");
    let e = tst::parse("d1_mm,d2_mm,aspect_ratio,sphericity\n10,8,1.25,1.7\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("sphericity") && e.contains("line 2"), "{e}");
    assert!(tst::parse("").is_err());
    assert!(tst::parse("d1_mm,d2_mm,aspect_ratio,sphericity\n").is_err());
}

#[test]
fn placement_has_no_overlaps_and_stays_inside() {
    let grains = vec![
        Grain {
            radius: 0.004,
            mu_r: 0.0
        };
        500
    ];
    let region = placement::Region::Cylinder {
        radius: 0.05,
        z0: 0.0,
        z1: 0.06,
    };
    let f = 0.6;
    let pos = placement::place(&grains, f, region, 3).unwrap();
    for i in 0..pos.len() {
        let p = pos[i];
        assert!((p.x * p.x + p.y * p.y).sqrt() + 0.004 * f <= 0.05 + 1e-12);
        assert!(p.z >= 0.004 * f && p.z <= 0.06 - 0.004 * f);
        for q in &pos[i + 1..] {
            assert!((q - p).norm() >= 2.0 * 0.004 * f);
        }
    }
    // too many spheres: a clear error, no hang
    let many = vec![
        Grain {
            radius: 0.004,
            mu_r: 0.0
        };
        5000
    ];
    let e = placement::place(&many, 1.0, region, 3)
        .unwrap_err()
        .to_string();
    assert!(e.contains("cannot place"), "{e}");
}

/// Every scenario file the contract names, full size and quick twin, loads, validates, builds
/// its device and draws its grains; the full-size ones have the seed's sphere counts and the
/// twins stay small.
#[test]
fn every_contract_scenario_loads_with_the_seeds_counts() {
    use sheardem::scenario::{parse, Scenario};
    let mut names: Vec<(String, usize)> = Vec::new();
    for m in [
        "A-1", "A-2", "A-3", "A-4", "A-5", "B-1", "B-3", "B-4", "C-4", "D-4",
    ] {
        names.push((format!("steel/{m}"), 10_636));
    }
    names.push(("steel/A-5-bidisperse".into(), 47_862));
    names.push(("steel/cyclic-bidisperse".into(), 47_862));
    for p in [100, 250, 400] {
        for d in [49, 87] {
            names.push((format!("gravel/mono-{p}kPa-Dr{d}"), 21_978));
        }
        names.push((format!("gravel/cyclic-{p}kPa-Dr49"), 21_978));
    }
    names.push(("gravel/cyclic-250kPa-Dr87".into(), 21_978));
    assert_eq!(names.len(), 22);
    for (name, full) in names {
        for (dir, count) in [("scenarios", Some(full)), ("scenarios/quick", None)] {
            let path = root().join(format!("{dir}/{name}.toml"));
            let text = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let Scenario::Shear(s) =
                parse(&text, &path, &[]).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()))
            else {
                panic!("{} is not a shear scenario", path.display());
            };
            s.build_device()
                .unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
            let grains = s
                .specimen
                .grains(path.parent().unwrap(), s.seed)
                .unwrap_or_else(|e| panic!("{}: {e:#}", path.display()));
            match count {
                Some(n) => assert_eq!(grains.len(), n, "{}", path.display()),
                None => assert!(
                    (300..=5_000).contains(&grains.len()),
                    "{}: {} spheres in a quick twin",
                    path.display(),
                    grains.len()
                ),
            }
        }
    }
}

/// The shear boxes of the lab workflow load, build and draw their sphere counts: the small
/// box of the test suite and the wide one with a quarter of its packing scatter.
#[test]
fn the_lab_boxes_load_with_their_counts() {
    use sheardem::scenario::{parse, Scenario};
    for (name, count, width) in [("lab-box", 400, 0.085), ("lab-box-wide", 1600, 0.17)] {
        let path = root().join(format!("scenarios/quick/shear_box/{name}.toml"));
        let text = std::fs::read_to_string(&path).unwrap();
        let Scenario::Shear(s) = parse(&text, &path, &[]).unwrap() else {
            panic!("{name} is not a shear scenario");
        };
        s.build_device().unwrap();
        let grains = s.specimen.grains(path.parent().unwrap(), s.seed).unwrap();
        assert_eq!(grains.len(), count, "{name}");
        let box_ = s.device.shear_box.as_ref().expect("a shear box");
        assert!((box_.width_m - width).abs() < 1e-12, "{name}");
    }
}

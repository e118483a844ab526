//! The benchmark packing loads and keeps its contacts (a few steps, not a timing).
use crate::common::*;

#[test]
fn peer_ringpack_bench_counts_the_peers_contacts() {
    let input = root().join("benches/data/ringpack.xyzr");
    assert!(input.exists(), "{} is missing", input.display());
    for bp in ["parry", "cells"] {
        let out = sheardem_ok(&[
            "bench",
            "ringpack",
            "--input",
            input.to_str().unwrap(),
            "--steps",
            "20",
            "--broadphase",
            bp,
            "--json",
        ]);
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["particles"].as_u64(), Some(10636));
        let c = v["contacts"].as_u64().unwrap();
        // the packing holds 26,739 overlapping pairs; the peers end with 26,716 after 2,000 steps
        assert!((26600..=26760).contains(&c), "{bp}: {c} contacts");
        for k in [
            "steps",
            "wall_s",
            "us_per_particle_step",
            "contact_updates_per_s",
        ] {
            assert!(v.get(k).is_some(), "missing {k}");
        }
    }
}

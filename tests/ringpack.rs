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

/// The parallel force stage gives the serial stage's bits. The quick scenarios and the
/// free-form cloud step on one thread whatever `--threads` says (below 2,000 spheres every
/// loop is serial), so only a bed this size takes the parallel path: 10,636 spheres in the
/// cylinder on the floor, 60 steps on 1 and on 2 threads, with Parry's broad phase and the
/// cell list, and with a fifth of the skin. Positions, velocities, spins, forces and moments
/// must agree to the bit (every sum has one fixed order).
#[test]
fn the_parallel_force_stage_gives_the_serial_bits() {
    use sheardem::engine::{BroadPhaseKind, Engine};
    let input = root().join("benches/data/ringpack.xyzr");
    let spheres = sheardem::bench::read_ringpack(&input).unwrap();
    let run = |threads: usize, kind: BroadPhaseKind, skin: f64| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut world = sheardem::bench::ringpack_world(&spheres).unwrap();
            let mut engine = Engine::new(kind, skin);
            for _ in 0..60 {
                engine.step(&mut world, &mut ()).unwrap();
            }
            let p = &world.particles;
            let bits = |v: &[sheardem::Vec3]| -> Vec<u64> {
                v.iter()
                    .flat_map(|x| x.iter().map(|c| c.to_bits()))
                    .collect()
            };
            (
                [&p.pos, &p.vel, &p.omega, &p.force, &p.torque].map(|v| bits(v)),
                engine.contact_count(),
            )
        })
    };
    let serial = run(1, BroadPhaseKind::Parry, 1e-3);
    assert!(serial.1 > 26_000, "{} contacts", serial.1);
    for (threads, kind, skin) in [
        (2, BroadPhaseKind::Parry, 1e-3),
        (2, BroadPhaseKind::Cells, 1e-3),
        (2, BroadPhaseKind::Parry, 2e-4),
    ] {
        let other = run(threads, kind, skin);
        for (k, name) in ["positions", "velocities", "spins", "forces", "moments"]
            .iter()
            .enumerate()
        {
            assert!(
                serial.0[k] == other.0[k],
                "{name} differ on {threads} threads, {kind:?}, skin {skin}"
            );
        }
        assert_eq!(serial.1, other.1);
    }
}

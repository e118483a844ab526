//! Force stage and whole step on the ringpack packing: contact forces over the Verlet list,
//! the gather (after the pair stage it finishes), and one full step (walls included).
use criterion::{criterion_group, criterion_main, Criterion};
use sheardem::engine::{force, BroadPhaseKind, Engine};
use std::path::Path;

fn bench(c: &mut Criterion) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/data/ringpack.xyzr");
    let spheres = sheardem::bench::read_ringpack(&p).expect("benches/data/ringpack.xyzr");
    let mut world = sheardem::bench::ringpack_world(&spheres).unwrap();
    let mut engine = Engine::new(BroadPhaseKind::Parry, 1e-3);
    engine.prime(&mut world);
    let mut g = c.benchmark_group("force_stage_ringpack");
    g.sample_size(30);
    g.bench_function("pair_forces", |b| {
        b.iter(|| {
            force::pair_forces(
                &mut world.particles,
                &mut engine.neighbours,
                &world.interactions,
                world.dt,
            )
        })
    });
    g.bench_function("wall_forces", |b| {
        b.iter(|| {
            force::wall_forces(
                &world.particles,
                &world.walls,
                &mut engine.neighbours,
                &world.interactions,
                world.dt,
            )
        })
    });
    // the gather finishes the sums the pair stage begins, so it is timed after it
    g.bench_function("pair_forces_then_gather", |b| {
        b.iter(|| {
            force::pair_forces(
                &mut world.particles,
                &mut engine.neighbours,
                &world.interactions,
                world.dt,
            );
            force::gather(&mut world.particles, &engine.neighbours, world.gravity, 0.0)
        })
    });
    g.bench_function("whole_step", |b| {
        b.iter(|| engine.step(&mut world, &mut ()).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

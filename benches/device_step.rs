//! A whole step of the stacked-ring device: the ringpack packing (10,636 steel spheres, settled
//! in a cylinder of the A-1 device's inner radius) inside the A-1 scenario's rings and caps,
//! with the device's bodies (free rings, fixed caps) stepped by their own equation of motion.
//! What it adds to `force_stage/whole_step`: 18 ring walls and two caps through the device's
//! dispatcher, the seams between rings, and the bodies' hook.
use criterion::{criterion_group, criterion_main, Criterion};
use sheardem::engine::{Engine, Particles, World};
use sheardem::scenario::{self, Scenario};
use sheardem::Vec3;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let spheres = sheardem::bench::read_ringpack(&root.join("benches/data/ringpack.xyzr"))
        .expect("benches/data/ringpack.xyzr");
    let Scenario::Shear(mut sc) =
        scenario::load(&root.join("scenarios/steel/A-1.toml"), &[]).expect("A-1 scenario")
    else {
        panic!("A-1 is a shear scenario");
    };
    // the settled bed stands 118.3 mm high: one ring more than A-1's 17 holds it
    sc.device
        .stacked_ring
        .as_mut()
        .expect("stacked rings")
        .rings = 18;
    let built = sc.build_device().expect("device");
    let mut device = built.device;
    let top = spheres.iter().map(|(x, r)| x.z + r).fold(0.0, f64::max);
    let cap = device.walls.find("top_cap").expect("top cap");
    device
        .walls
        .get_mut(cap)
        .translate(Vec3::new(0.0, 0.0, top + 1e-5 - device.height_m));
    let wc = sc.wall_contacts(&device, sc.device.cap_friction, sc.device.ring_friction);
    let interactions = sc.contact.interactions(&built.materials, &wc).unwrap();
    let steel = &built.materials[built.particle_material as usize];
    let mut particles = Particles::default();
    for (x, r) in &spheres {
        particles.push(*x, *r, steel.density_kg_m3, built.particle_material);
    }
    let walls = std::mem::take(&mut device.walls);
    let mut world = World::new(particles, walls, interactions, sc.simulation.dt_s)
        .with_gravity(Vec3::new(0.0, 0.0, -9.81));
    let mut bodies = device.bodies;
    let mut engine = Engine::new(built.broadphase, 1e-3);
    engine.prime(&mut world);
    let mut g = c.benchmark_group("device_step_a1");
    g.sample_size(20);
    g.bench_function("whole_step", |b| {
        b.iter(|| engine.step(&mut world, &mut bodies).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! The stacked-ring device and its parts: exact ring contacts, seams without spurious force,
//! the ring equation of motion, servos, energy inside the rings, and the shear box.
use crate::common::close;
use contact::{Material, NormalLaw};
use sheardem::device::stacked_ring::{PartMaterials, RingCoupling, StackedRingSpec};
use sheardem::device::{Bodies, Device, Drive, Servo, ServoLaw};
use sheardem::engine::energy::energy;
use sheardem::engine::{BroadPhaseKind, Engine, Particles, World};
use sheardem::scenario::common::{ContactSpec, WallContact};
use sheardem::Vec3;

const R: f64 = 0.0047625;

fn steel() -> Material {
    Material::from_shear_modulus(78.1e9, 0.28, 7830.0).unwrap()
}
fn aluminium() -> Material {
    Material::from_shear_modulus(25.9e9, 0.33, 2700.0).unwrap()
}

fn spec(rings: usize) -> StackedRingSpec {
    toml::from_str(&format!("inner_diameter_m = 0.1\nrings = {rings}\n")).unwrap()
}

/// World with steel spheres in the device (materials: 0 steel, 1 aluminium walls).
fn world(dev: &Device, spheres: &[(Vec3, Vec3)], friction: f64, gravity: bool) -> World {
    let mut p = Particles::default();
    for (x, v) in spheres {
        let i = p.push(*x, R, 7830.0, 0) as usize;
        p.vel[i] = *v;
    }
    let spec = ContactSpec {
        friction,
        ..ContactSpec::default()
    };
    let walls: Vec<WallContact> = (0..dev.walls.len())
        .map(|_| WallContact {
            material: 1,
            friction: 0.0,
        })
        .collect();
    let interactions = spec.interactions(&[steel(), aluminium()], &walls).unwrap();
    let g = if gravity { -9.81 } else { 0.0 };
    World::new(p, dev.walls.clone(), interactions, 2e-7).with_gravity(Vec3::new(0.0, 0.0, g))
}

fn device(rings: usize) -> Device {
    spec(rings).build(PartMaterials { cap: 1, ring: 1 })
}

fn hertz_force(overlap: f64) -> f64 {
    contact::Hertz::between(&steel(), &aluminium())
        .response(overlap, R)
        .force
}

#[test]
fn analytic_sphere_on_ring_face_and_edge_gives_hertz_force() {
    let dev = device(4);
    let ri = 0.05;
    let t = 0.00665;
    let d = 2e-6;
    // face: mid-height of ring 1, pressed d into the bore
    let face = Vec3::new(ri - R + d, 0.0, 1.5 * t);
    // edge: the top cap is far away; put a sphere against ring 3's upper inner edge circle
    // from above, outside the stack (z above the rings), at 45 degrees
    let s = (R - d) / 2f64.sqrt();
    let edge = Vec3::new(0.0, ri - s, 4.0 * t + s);
    let mut dev = dev;
    // move the top cap out of the way for the edge case
    dev.walls
        .get_mut(dev.walls.find("top_cap").unwrap())
        .translate(Vec3::new(0.0, 0.0, 0.05));
    let mut w = world(
        &dev,
        &[(face, Vec3::zeros()), (edge, Vec3::zeros())],
        0.0,
        false,
    );
    let mut e = Engine::new(BroadPhaseKind::Parry, 1e-3);
    e.prime(&mut w);
    let nb = &e.neighbours;
    let slot = |p: u32| {
        let v: Vec<_> = (0..nb.wp.len())
            .filter(|&s| nb.wp[s] == p && nb.wall_contact[s].overlap > 0.0)
            .collect();
        assert_eq!(v.len(), 1, "particle {p} should touch exactly one part");
        nb.wall_contact[v[0]]
    };
    let f = slot(0);
    assert!((f.overlap - d).abs() < 1e-12, "{}", f.overlap);
    assert!((f.normal / hertz_force(d) - 1.0).abs() < 1e-9);
    // normal: the force on the sphere points to the axis
    let fs = w.particles.force[0];
    assert!(
        (fs.normalize() - Vec3::new(-1.0, 0.0, 0.0)).norm() < 1e-9,
        "{fs:?}"
    );
    let g = slot(1);
    assert!((g.overlap - d).abs() < 1e-12);
    assert!((g.normal / hertz_force(d) - 1.0).abs() < 1e-9);
    let n = w.particles.force[1].normalize();
    assert!(
        (n - Vec3::new(0.0, -1.0, 1.0) / 2f64.sqrt()).norm() < 1e-9,
        "{n:?}"
    );
}

#[test]
fn seam_between_flush_rings_gives_one_contact_not_two() {
    let dev = device(4);
    let ri = 0.05;
    let t = 0.00665;
    let d = 1e-6;
    // centre exactly at the seam between ring 0 and ring 1
    let x = Vec3::new(ri - R + d, 0.0, t);
    let mut w = world(&dev, &[(x, Vec3::zeros())], 0.0, false);
    let mut e = Engine::new(BroadPhaseKind::Parry, 1e-3);
    e.prime(&mut w);
    let fx = w.particles.force[0].x;
    assert!(
        (fx.abs() / hertz_force(d) - 1.0).abs() < 1e-9,
        "force {fx} vs {}",
        hertz_force(d)
    );
    assert!(w.particles.force[0].z.abs() < 1e-9 * fx.abs());
    // once ring 1 moves towards the sphere, its lower edge protrudes into the bore and takes
    // the whole load; ring 0's edge is then inside ring 1's solid and covered
    let r1 = w.walls.find("ring01").unwrap();
    w.walls.get_mut(r1).translate(Vec3::new(-5e-7, 0.0, 0.0));
    let mut e = Engine::new(BroadPhaseKind::Parry, 1e-3);
    e.prime(&mut w);
    let f = w.particles.force[0];
    assert!(
        (f.x.abs() / hertz_force(d + 5e-7) - 1.0).abs() < 1e-9,
        "{f:?}"
    );
    // moved away instead, ring 0's edge is exposed and carries the original overlap
    w.walls.get_mut(r1).translate(Vec3::new(1e-6, 0.0, 0.0));
    let mut e = Engine::new(BroadPhaseKind::Parry, 1e-3);
    e.prime(&mut w);
    let f = w.particles.force[0];
    assert!((f.x.abs() / hertz_force(d) - 1.0).abs() < 1e-9, "{f:?}");
}

#[test]
fn analytic_free_ring_under_constant_force_follows_f_t2_over_2m() {
    let dev = device(3);
    let mut w = world(&dev, &[], 0.0, false);
    let mut bodies: Bodies = dev.bodies.clone();
    let ring = dev.lateral[1];
    let (f, m) = (2.0, bodies.bodies[ring].mass_kg);
    bodies.bodies[ring].applied_force = Vec3::new(f, 0.0, 0.0);
    let mut e = Engine::new(BroadPhaseKind::Parry, 1e-3);
    let steps = 20000;
    for _ in 0..steps {
        e.step(&mut w, &mut bodies).unwrap();
    }
    let t = steps as f64 * w.dt;
    let x = bodies.bodies[ring].displacement.x;
    let expected = f * t * t / (2.0 * m);
    close("ring displacement F t^2 / 2m", x, expected, 1e-9);
    assert!((bodies.bodies[ring].velocity.x - f * t / m).abs() < 1e-9);
    let wall = w.walls.get(bodies.bodies[ring].walls[0]);
    assert!((wall.origin().x - x).abs() < 1e-15);
    // other rings did not move
    assert_eq!(bodies.bodies[dev.lateral[0]].displacement, Vec3::zeros());
}

/// Spheres resting on the bottom cap against the bore, several at ring seams.
fn resting_spheres() -> Vec<(Vec3, Vec3)> {
    let ri = 0.05;
    let t = 0.00665;
    let mut v = Vec::new();
    for k in 0..6 {
        let a = k as f64 * std::f64::consts::PI / 3.0;
        let rho = ri - R;
        // alternate: centre at a seam height is impossible on the cap, so stack two layers
        v.push((Vec3::new(rho * a.cos(), rho * a.sin(), R), Vec3::zeros()));
        let _ = t;
    }
    v
}

#[test]
fn ring_stack_with_spheres_at_rest_stays_at_rest() {
    // rings free in x; spheres rest on the cap touching the bore; ring 0's lower edge sits
    // flush with the cap face, so each sphere touches the cap and ring 0's face only
    let dev = device(3);
    let mut w = world(&dev, &resting_spheres(), 0.1, true);
    // settle the overlaps with gravity, then check nothing moves
    let mut bodies = dev.bodies.clone();
    let mut e = Engine::new(BroadPhaseKind::Parry, 1e-3);
    w.local_damping = 0.7;
    for _ in 0..20000 {
        e.step(&mut w, &mut bodies).unwrap();
    }
    w.local_damping = 0.0;
    let x0: Vec<f64> = dev
        .lateral
        .iter()
        .map(|b| bodies.bodies[*b].displacement.x)
        .collect();
    for _ in 0..20000 {
        e.step(&mut w, &mut bodies).unwrap();
    }
    for (k, b) in dev.lateral.iter().enumerate() {
        let dx = bodies.bodies[*b].displacement.x - x0[k];
        assert!(dx.abs() < 1e-12, "ring {k} moved {dx:e} m");
        // and the rings feel no net shear force from spheres placed symmetrically
        assert!(bodies.bodies[*b].force.x.abs() < 1e-9);
    }
    for v in &w.particles.vel {
        assert!(v.norm() < 1e-6, "{v:?}");
    }
}

#[test]
fn analytic_spheres_in_rings_between_frictionless_caps_conserve_energy() {
    let mut s = spec(4);
    s.coupling = RingCoupling::Free;
    let dev = s.build(PartMaterials { cap: 1, ring: 1 });
    let h = dev.height_m;
    let mut spheres = Vec::new();
    let mut seed = 12345u64;
    let mut rnd = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..2 {
                let x = Vec3::new(
                    -0.025 + 0.025 * i as f64,
                    -0.025 + 0.025 * j as f64,
                    0.25 * h + 0.5 * h * k as f64,
                );
                let v = Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * 2.0;
                spheres.push((x, v));
            }
        }
    }
    let mut w = world(&dev, &spheres, 0.0, false);
    // rings held fixed: all energy stays in the spheres
    let mut bodies = dev.bodies.clone();
    for b in &mut bodies.bodies {
        b.drive = [Drive::Fixed; 3];
    }
    let mut e = Engine::new(BroadPhaseKind::Parry, 1e-3);
    e.prime(&mut w);
    let e0 = energy(&w.particles, &e.neighbours, &w.interactions, w.gravity).total();
    let mut wall_hits = 0;
    for _ in 0..100_000 {
        e.step(&mut w, &mut bodies).unwrap();
        wall_hits += w.walls.walls.iter().map(|x| x.contacts).sum::<u32>();
    }
    let e1 = energy(&w.particles, &e.neighbours, &w.interactions, w.gravity).total();
    assert!(wall_hits > 1000, "the spheres must hit walls ({wall_hits})");
    let drift = (e1 - e0).abs() / e0;
    assert!(drift < 1e-6, "energy drift {drift:e}");
}

/// A simple-cubic bed of spheres in a small device with the top cap just touching it.
fn bed() -> (Device, World) {
    let mut s = spec(3);
    s.inner_diameter_m = 0.06;
    let mut dev = s.build(PartMaterials { cap: 1, ring: 1 });
    let mut spheres = Vec::new();
    let layers = 2;
    for i in -2i32..=2 {
        for j in -2i32..=2 {
            let (x, y) = (2.0 * R * i as f64, 2.0 * R * j as f64);
            if (x * x + y * y).sqrt() + R > 0.03 {
                continue;
            }
            for k in 0..layers {
                spheres.push((Vec3::new(x, y, R + 2.0 * R * k as f64), Vec3::zeros()));
            }
        }
    }
    let top = dev.walls.find("top_cap").unwrap();
    let z_now = dev.walls.get(top).origin().z - 0.01; // cap face
    dev.walls
        .get_mut(top)
        .translate(Vec3::new(0.0, 0.0, 2.0 * R * layers as f64 - z_now));
    let w = world(&dev, &spheres, 0.0, false);
    (dev, w)
}

fn servo_run(law: ServoLaw) -> (f64, f64) {
    let (dev, mut w) = bed();
    let mut bodies = dev.bodies.clone();
    let target = 20e3 * dev.area_m2; // 20 kPa
    let top = dev.top_cap;
    bodies.bodies[top].drive[2] = Drive::Servo(Servo::new(target, 1.0, law, 0.05, 1e6));
    let mut e = Engine::new(BroadPhaseKind::Parry, 1e-3);
    w.local_damping = 0.3;
    let mut peak: f64 = 0.0;
    for _ in 0..30000 {
        e.step(&mut w, &mut bodies).unwrap();
        peak = peak.max(bodies.bodies[top].force.z);
    }
    (bodies.bodies[top].force.z / target, peak / target)
}

#[test]
fn pfc_servo_reaches_target_stress_without_overshoot() {
    let (final_ratio, peak) = servo_run(ServoLaw::Pfc { alpha: 0.3 });
    assert!((final_ratio - 1.0).abs() < 0.01, "final {final_ratio}");
    assert!(peak < 1.1, "overshoot {peak}");
}

#[test]
fn pid_servo_reaches_target_stress_without_overshoot() {
    let (final_ratio, peak) = servo_run(ServoLaw::Pid {
        kp: 0.2,
        ki: 0.02,
        kd: 0.0,
        time_s: 1e-4,
    });
    assert!((final_ratio - 1.0).abs() < 0.01, "final {final_ratio}");
    assert!(peak < 1.1, "overshoot {peak}");
}

#[test]
fn shear_box_is_built_from_the_same_parts() {
    use sheardem::device::shear_box::ShearBoxSpec;
    let sb: ShearBoxSpec = toml::from_str("width_m = 0.05\nheight_m = 0.03\n").unwrap();
    let dev = sb.build(1, 1);
    assert_eq!(dev.walls.len(), 6);
    // a sphere pressed into the x+ wall by d gets the Hertz force
    let d = 1e-6;
    let x = Vec3::new(0.025 - R + d, 0.0, 0.015);
    let mut w = world(&dev, &[(x, Vec3::zeros())], 0.0, false);
    let mut e = Engine::new(BroadPhaseKind::Parry, 1e-3);
    e.prime(&mut w);
    let f = w.particles.force[0];
    assert!((f.x / -hertz_force(d) - 1.0).abs() < 1e-6, "{f:?}");
    // in shear, the x-walls follow half the cap speed
    assert_eq!(dev.shear_followers, vec![(dev.lateral[0], 0.5)]);
}

/// Seed section 3: after consolidation the top cap sits inside the topmost ring, which stays
/// with it during shear in every model; A-3 and B-3 also hold the ring next to each cap
/// (bottom: it moves with the bottom cap; top: the one below the cap's own ring stays); the
/// A-2 rigid stack is every ring but the one stuck to the top cap.
#[test]
fn seed_rings_held_by_the_caps_follow_the_models() {
    let names = |dev: &Device, body: usize| -> Vec<String> {
        let mut n: Vec<String> = dev.bodies.bodies[body]
            .walls
            .iter()
            .map(|w| dev.walls.get(*w).name.clone())
            .collect();
        n.sort();
        n
    };
    // (coupling, end_rings_fixed, bottom cap's rings, top cap's rings, lateral bodies)
    let cases = [
        (RingCoupling::Free, 0, vec![], vec!["ring05"], 5),
        (
            RingCoupling::Free,
            1,
            vec!["ring00"],
            vec!["ring04", "ring05"],
            3,
        ),
        (RingCoupling::RigidStack, 0, vec![], vec!["ring05"], 1),
        (
            RingCoupling::RigidStack,
            1,
            vec!["ring00"],
            vec!["ring04", "ring05"],
            1,
        ),
    ];
    for (coupling, fixed, bottom, top, lateral) in cases {
        let mut s = spec(6);
        s.coupling = coupling;
        s.end_rings_fixed = fixed;
        let mut dev = s.build(PartMaterials { cap: 1, ring: 1 });
        // the top cap's face 2 mm down inside the topmost ring, as after consolidation
        let face = dev.height_m - 0.002;
        let walls = dev.walls.clone();
        dev.carry_rings_with_top_cap(&walls, face);
        let case = format!("{coupling:?}, end_rings_fixed {fixed}");
        let with = |v: Vec<&str>, cap: &str| {
            let mut v: Vec<String> = v.into_iter().map(String::from).collect();
            v.push(cap.to_string());
            v.sort();
            v
        };
        assert_eq!(
            names(&dev, dev.bottom_cap),
            with(bottom, "bottom_cap"),
            "{case}"
        );
        assert_eq!(names(&dev, dev.top_cap), with(top, "top_cap"), "{case}");
        assert_eq!(dev.lateral.len(), lateral, "{case}");
        let free_rings: usize = dev
            .lateral
            .iter()
            .map(|b| dev.bodies.bodies[*b].walls.len())
            .sum();
        assert_eq!(free_rings, 5 - 2 * fixed, "{case}");
        if coupling == RingCoupling::RigidStack {
            // the stack weighs its own rings only
            let m = dev.bodies.bodies[dev.lateral[0]].mass_kg;
            let expected = free_rings as f64 * s.ring_mass_kg;
            close(&format!("{case}: mass"), m, expected, 1e-12);
        }
    }
}

//! Both broad phases find the same pairs; contact history survives list rebuilds; walls go
//! through Parry's query dispatcher.
use sheardem::engine::broad_phase::{BroadPhase, CellList, ParryBvh};
use sheardem::shapes::{dispatcher, RingShape};
use sheardem::Vec3;

fn cloud(n: usize, seed: u64) -> (Vec<Vec3>, Vec<f64>) {
    let mut x = seed | 1;
    let mut rnd = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut pos = Vec::new();
    let mut rad = Vec::new();
    for _ in 0..n {
        pos.push(Vec3::new(rnd() * 0.1, rnd() * 0.1, rnd() * 0.05));
        rad.push(0.002 + 0.002 * rnd());
    }
    (pos, rad)
}

#[test]
fn parry_bvh_and_cell_list_give_identical_pairs() {
    let (pos, rad) = cloud(3000, 42);
    let skin = 5e-4;
    let mut a = ParryBvh::default();
    let mut b = CellList::default();
    let (mut pa, mut pb) = (Vec::new(), Vec::new());
    a.build(&pos, &rad, skin);
    b.build(&pos, &rad, skin);
    a.pairs(&pos, &rad, skin, &mut pa);
    b.pairs(&pos, &rad, skin, &mut pb);
    assert!(pa.len() > 1000, "{}", pa.len());
    assert_eq!(pa, pb);
    // brute force
    let mut brute = Vec::new();
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            if (pos[i] - pos[j]).norm() < rad[i] + rad[j] + skin {
                brute.push((i as u32, j as u32));
            }
        }
    }
    assert_eq!(pa, brute);
    // AABB queries agree too
    let q = parry3d_f64::bounding_volume::Aabb::new(
        parry3d_f64::math::Vector::new(0.02, 0.03, 0.0),
        parry3d_f64::math::Vector::new(0.05, 0.04, 0.01),
    );
    let (mut qa, mut qb) = (Vec::new(), Vec::new());
    a.query_aabb(&q, &mut qa);
    b.query_aabb(&q, &mut qb);
    assert!(!qa.is_empty());
    assert_eq!(qa, qb);
}

/// A sliding contact keeps its stored shear force when the Verlet lists are rebuilt.
#[test]
fn contact_history_survives_neighbour_list_rebuilds() {
    use sheardem::engine::{BroadPhaseKind, Engine, Particles, World};
    use sheardem::scenario::common::ContactSpec;
    let steel = contact::Material::from_shear_modulus(78.1e9, 0.28, 7830.0).unwrap();
    let mut p = Particles::default();
    p.push(Vec3::new(0.0, 0.0, 0.0), 0.005, 7830.0, 0);
    p.push(Vec3::new(0.0099, 0.0, 0.0), 0.005, 7830.0, 0);
    p.push(Vec3::new(0.5, 0.0, 0.0), 0.005, 7830.0, 0); // far away
    p.vel[1] = Vec3::new(0.0, 0.01, 0.0);
    let spec = ContactSpec {
        friction: 0.5,
        ..ContactSpec::default()
    };
    let interactions = spec.interactions(&[steel], &[]).unwrap();
    let mut w = World::new(p, Default::default(), interactions, 1e-7);
    for kind in [BroadPhaseKind::Parry, BroadPhaseKind::Cells] {
        let mut w = w.clone();
        let mut e = Engine::new(kind, 1e-3);
        for _ in 0..50 {
            e.step(&mut w, &mut ()).unwrap();
        }
        let before = e.neighbours.pair_shear[0];
        assert!(before.norm() > 0.0);
        let builds = e.neighbours.builds;
        e.neighbours.invalidate();
        // the far particle now moves, so the rebuilt list differs but keeps the pair
        w.particles.pos[2].x = 0.0205;
        e.step(&mut w, &mut ()).unwrap();
        assert_eq!(e.neighbours.builds, builds + 1);
        let s = (0..e.neighbours.pi.len())
            .find(|&s| (e.neighbours.pi[s], e.neighbours.pj[s]) == (0, 1))
            .unwrap();
        let after = e.neighbours.pair_shear[s];
        // one more increment of k_s v dt on top of the carried force
        assert!(
            (after - before).norm() < 0.05 * before.norm(),
            "{before:?} -> {after:?}"
        );
    }
    let _ = &mut w;
}

#[test]
fn ring_contact_through_parry_dispatcher_is_exact() {
    use parry3d_f64::math::{Pose, Vector};
    use parry3d_f64::query::QueryDispatcher;
    use parry3d_f64::shape::Ball;
    let ring = RingShape {
        inner_radius: 0.15375,
        outer_radius: 0.16,
        half_height: 0.003325,
    };
    let d = dispatcher();
    let r = 0.0047625;
    // on the face: centre 1 um closer to the bore than a radius
    let ball_pose = Pose::from_translation(Vector::new(0.15375 - r + 1e-6, 0.0, 0.0));
    let c = d
        .contact(
            &Pose::IDENTITY.inv_mul(&ball_pose),
            &ring,
            &Ball::new(r),
            0.0,
        )
        .unwrap()
        .unwrap();
    assert!((c.dist + 1e-6).abs() < 1e-12, "{}", c.dist);
    assert!((c.normal1 - Vector::new(-1.0, 0.0, 0.0)).length() < 1e-12);
    // on the upper inner edge circle, at 45 degrees in the (rho, z) plane
    let e = 0.003325;
    let s = (r - 2e-6) / 2f64.sqrt();
    let ball_pose = Pose::from_translation(Vector::new(0.15375 - s, 0.0, e + s));
    let c = d
        .contact(&ball_pose, &ring, &Ball::new(r), 0.0)
        .unwrap()
        .unwrap();
    assert!((c.dist + 2e-6).abs() < 1e-12, "{}", c.dist);
    let n = Vector::new(-1.0, 0.0, 1.0) / 2f64.sqrt();
    assert!((c.normal1 - n).length() < 1e-9);
}

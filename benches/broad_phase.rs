//! Broad phase: Parry's Bvh against the hand-written cell list, build + pair enumeration, on
//! the ringpack packing (or a generated cloud when the shared packing is absent).
use criterion::{criterion_group, criterion_main, Criterion};
use sheardem::engine::broad_phase::{BroadPhase, CellList, ParryBvh};
use sheardem::Vec3;
use std::path::Path;

fn packing() -> (Vec<Vec3>, Vec<f64>) {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/data/ringpack.xyzr");
    let s = sheardem::bench::read_ringpack(&p).expect("benches/data/ringpack.xyzr");
    (
        s.iter().map(|x| x.0).collect(),
        s.iter().map(|x| x.1).collect(),
    )
}

fn bench(c: &mut Criterion) {
    let (pos, rad) = packing();
    let skin = 1e-3;
    let mut g = c.benchmark_group("broad_phase_ringpack");
    g.sample_size(20);
    let mut out = Vec::new();
    let mut bvh = ParryBvh::default();
    g.bench_function("parry_build_and_pairs", |b| {
        b.iter(|| {
            bvh.build(&pos, &rad, skin);
            bvh.pairs(&pos, &rad, skin, &mut out);
            out.len()
        })
    });
    let mut cells = CellList::default();
    g.bench_function("cells_build_and_pairs", |b| {
        b.iter(|| {
            cells.build(&pos, &rad, skin);
            cells.pairs(&pos, &rad, skin, &mut out);
            out.len()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

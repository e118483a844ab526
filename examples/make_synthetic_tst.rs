//! Writes `scenarios/gravel/tst-synthetic.csv`, the synthetic TST table of the pea gravel.
//! Run: cargo run --release --example make_synthetic_tst
use sheardem::specimen::tst;

fn main() {
    let rows = tst::synthetic_table();
    let comment = "SYNTHETIC TST table of pea gravel, made by sheardem (examples/make_synthetic_tst.rs).\n\
                   It is not a measurement: no TST table ships with the dissertation. It honours the\n\
                   published facts: 10 images of 2,550 particles; for 14 kg at G_s = 2.65 it gives\n\
                   21,978 equivalent spheres of at least 3.7 mm (the rest < 1 % of the volume), D50\n\
                   near 9.5 mm, most common mu_r = 0.3 (1 - S_A) about 0.105, and 17 % by number and\n\
                   about 20 % by volume with mu_r < 0.09.";
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/gravel/tst-synthetic.csv");
    std::fs::write(&path, tst::to_csv(&rows, comment)).expect("write table");
    println!("wrote {} rows to {}", rows.len(), path.display());
}

//! Fuzzing of the parsers (scenario TOML with `--set` overrides, TST tables, measured-data
//! CSVs): random and mutated inputs must give a result or an error, never a panic. The case
//! count is proptest's: 256 by default (CI); `PROPTEST_CASES=100000 cargo test --release fuzz`
//! runs a longer campaign by hand.
use proptest::prelude::*;
use std::path::Path;

fn valid_scenario() -> String {
    std::fs::read_to_string(format!(
        "{}/scenarios/quick/steel/A-1.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

const TST: &str = "# synthetic\nd1_mm,d2_mm,aspect_ratio,sphericity\n12.0,8.0,1.5,0.85\n9.0,6.0,1.5,0.9\n15.0,10.0,1.5,0.8\n";
const MEASURED: &str =
    "gamma_pct,tau_kpa,sigma_v_kpa,ru\n0,0,100,0\n0.5,20,95,0.05\n1.0,35,90,0.1\n";

/// A mutation of `base`: characters replaced, deleted or inserted at random places.
fn mutated(base: &'static str) -> impl Strategy<Value = String> {
    let n = base.len();
    prop::collection::vec((0..n.max(1), 0u8..3, any::<char>()), 1..12).prop_map(move |edits| {
        let mut s: Vec<char> = base.chars().collect();
        for (at, kind, c) in edits {
            let at = at.min(s.len().saturating_sub(1));
            match kind {
                0 if !s.is_empty() => s[at] = c,
                1 if !s.is_empty() => {
                    s.remove(at);
                }
                _ => s.insert(at, c),
            }
        }
        s.into_iter().collect()
    })
}

/// A TOML-ish value: numbers of every kind, strings, booleans, arrays, garbage.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|x| format!("{x:e}")),
        any::<i64>().prop_map(|x| x.to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-0.0".to_string()),
        Just("1e400".to_string()),
        Just("[]".to_string()),
        Just("[1.0, 2.0]".to_string()),
        Just("true".to_string()),
        "[a-z_]{0,8}",
        ".{0,12}",
    ]
}

/// A dotted key, often a real one.
fn key() -> impl Strategy<Value = String> {
    let real = [
        "simulation.dt_s",
        "simulation.skin_m",
        "simulation.max_speed_m_s",
        "specimen.count",
        "specimen.diameter_m",
        "specimen.type",
        "materials.0.poisson_ratio",
        "materials.5.density_kg_m3",
        "device.stacked_ring.rings",
        "device.stacked_ring.inner_diameter_m",
        "device.type",
        "contact.friction",
        "contact.normal",
        "preparation.initial_radius_fraction",
        "consolidation.sigma_v_kpa",
        "consolidation.increments",
        "shear.mode",
        "shear.csr",
        "measurement.ms_diameter_d50",
        "effects.vertical_compliance.stiffness_n_m",
        "device.ring_friction",
        "effects.nonexistent.x",
        "kind",
    ];
    prop_oneof![
        prop::sample::select(real.to_vec()).prop_map(String::from),
        "[a-z_.0-9]{0,20}",
    ]
}

proptest! {
    #[test]
    fn scenario_parser_never_panics_on_mutated_text(text in mutated(Box::leak(valid_scenario().into_boxed_str()))) {
        let _ = sheardem::scenario::parse(&text, Path::new("fuzz.toml"), &[]);
    }

    #[test]
    fn scenario_overrides_never_panic(sets in prop::collection::vec((key(), value()), 1..4)) {
        let sets: Vec<String> = sets.into_iter().map(|(k, v)| format!("{k}={v}")).collect();
        let text = valid_scenario();
        if let Ok(sheardem::scenario::Scenario::Shear(s)) =
            sheardem::scenario::parse(&text, Path::new("fuzz.toml"), &sets)
        {
            // what validates must also make its device and grains, or say why not
            let _ = s.build_device();
            let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/quick/steel");
            let _ = s.specimen.grains(&dir, 1);
        }
    }

    #[test]
    fn override_syntax_never_panics(spec in ".{0,40}") {
        let mut t = toml::Table::new();
        let _ = sheardem::scenario::apply_override(&mut t, &spec);
    }

    #[test]
    fn tst_parser_never_panics(text in prop_oneof![mutated(TST), ".{0,200}"]) {
        if let Ok(rows) = sheardem::specimen::tst::parse(&text) {
            // what it accepts is physical
            for r in rows {
                prop_assert!(r.d2_mm > 0.0 && r.d2_mm.is_finite() && r.aspect_ratio.is_finite());
                prop_assert!(r.sphericity > 0.0 && r.sphericity <= 1.0);
            }
        }
    }

    #[test]
    fn measured_parser_never_panics(text in prop_oneof![mutated(MEASURED), ".{0,200}"]) {
        if let Ok(samples) = sheardem::lab::measured::parse(&text) {
            for s in samples {
                prop_assert!(s.gamma_pct.is_finite() && s.tau_kpa.is_finite() && s.sigma_v_kpa.is_finite());
            }
        }
    }
}

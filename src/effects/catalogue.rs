//! The built-in catalogue: one row per effect (its structs live in `knobs` and `runtime`).
use super::knobs::{
    EndRingsFixed, RollingResistance, ShapeRollingResistance, ViscousDamping, WallFriction,
};
use super::runtime::{
    CapGlue, DeviceFriction, FrictionSchedule, RingRingFriction, VerticalCompliance,
};
use super::{Catalogue, EffectInfo, KnobKey, KnobValue, Param};
use crate::scenario::shear::{CAP_FRICTION_RANGE, RING_FRICTION_RANGE};

fn p(
    name: &'static str,
    unit: &'static str,
    default: Option<f64>,
    min: f64,
    max: f64,
    probe: f64,
) -> Param {
    Param {
        name,
        unit,
        default,
        min,
        max,
        probe,
    }
}

fn switch() -> Vec<Param> {
    Vec::new()
}

/// A knob's key set to its parameter `param`.
fn key(key: &'static str, param: &'static str) -> KnobKey {
    KnobKey {
        key,
        value: KnobValue::Param(param),
    }
}

/// A knob's key set to a fixed TOML value.
fn fixed(key: &'static str, value: &'static str) -> KnobKey {
    KnobKey {
        key,
        value: KnobValue::Fixed(value),
    }
}

/// The catalogue of built-in effects.
pub fn builtin() -> Catalogue {
    let mut c = Catalogue::empty();
    contact_and_device(&mut c);
    runtime(&mut c);
    c
}

/// The knobs over contact and device keys (the dashpots among them), and the ring-to-ring
/// friction.
fn contact_and_device(c: &mut Catalogue) {
    c.register(
        EffectInfo {
            name: "rolling_resistance",
            params: vec![p("mu_r", "-", Some(0.0), 0.0, 1.0, 0.1)],
            physics: "Uniform rolling resistance (rrlinear bend spring, M_r <= mu_r R* F_n) at every particle contact: stands for grain angularity that spheres lack.",
            signature: "Higher peak and residual tau/sigma'_v, stiffer small-strain response, more dilation (smaller r_u) after phase transformation.",
            shear_only: false,
            keys: vec![fixed("contact.rolling", "\"rrlinear\""), key("specimen.mu_r", "mu_r")],
        },
        |v| Ok(Box::new(RollingResistance { mu_r: v["mu_r"] })),
    );
    c.register(
        EffectInfo {
            name: "shape_rolling_resistance",
            params: vec![p("multiplier", "-", Some(0.0), 0.0, 1.0, 0.3)],
            physics: "Per-particle mu_r = multiplier (1 - sphericity) from the TST table (seed eq. 4.4): rolling resistance distributed by shape.",
            signature: "Like uniform rolling resistance but with a broader fabric: changes the cycles to liquefaction and post-peak softening more than the peak.",
            shear_only: false,
            keys: vec![fixed("contact.rolling", "\"rrlinear\""), key("specimen.mu_r_multiplier", "multiplier")],
        },
        |v| Ok(Box::new(ShapeRollingResistance { multiplier: v["multiplier"] })),
    );
    c.register(
        EffectInfo {
            name: "cap_friction",
            params: vec![p("mu", "-", None, CAP_FRICTION_RANGE.0, CAP_FRICTION_RANGE.1, 0.5)],
            physics: "Particle-cap friction: how much shear the caps can transmit into the specimen (seed groups A, B, C, D).",
            signature: "Low friction: tau limited by sliding at the caps, early plateau, ring profile with gaps at the caps; high friction: simple shear reaches the specimen.",
            shear_only: false,
            keys: vec![key("device.cap_friction", "mu")],
        },
        |v| Ok(Box::new(WallFriction { caps: true, mu: v.get("mu").copied() })),
    );
    c.register(
        EffectInfo {
            name: "ring_friction",
            params: vec![p("mu", "-", None, RING_FRICTION_RANGE.0, RING_FRICTION_RANGE.1, 0.2)],
            physics: "Particle-ring friction (Teflon-coated rings are frictionless in the seed): shear carried by the rings instead of the specimen.",
            signature: "tau rises more slowly at small strain, sigma'_v drops less; K changes.",
            shear_only: false,
            keys: vec![key("device.ring_friction", "mu")],
        },
        |v| Ok(Box::new(WallFriction { caps: false, mu: v.get("mu").copied() })),
    );
    c.register(
        EffectInfo {
            name: "ring_ring_friction",
            params: vec![p("mu", "-", Some(0.0), 0.0, 1.0, 0.2)],
            physics: "Coulomb friction between adjacent rings under the weight of the rings above: the stack resists being sheared.",
            signature: "Rings lag behind the caps (displacement gaps), tau slightly higher at small strain.",
            shear_only: true,
            keys: Vec::new(),
        },
        |v| Ok(Box::new(RingRingFriction { mu: v["mu"] })),
    );
    c.register(
        EffectInfo {
            name: "end_rings_fixed",
            params: vec![p("count", "rings", None, 0.0, 10.0, 1.0)],
            physics:
                "Rings held by each cap (seed A-3, B-3): at the bottom the ones next to it move with it, at the top the ones below the ring the cap sits in stay with it.",
            signature:
                "Better shear transfer: smaller gaps at the caps, higher tau after the peak.",
            shear_only: false,
            keys: vec![KnobKey {
                key: "device.stacked_ring.end_rings_fixed",
                value: KnobValue::Whole("count"),
            }],
        },
        |v| {
            Ok(Box::new(EndRingsFixed {
                count: v.get("count").copied(),
            }))
        },
    );
    c.register(
        EffectInfo {
            name: "viscous_damping",
            params: vec![p("beta", "-", None, 0.0, 1.0, 0.1)],
            physics: "Contact dashpots in the normal and shear directions with damping ratio beta, in place of the scenario's restitution or damping ratios.",
            signature: "Rate-dependent extra tau that grows with the shear rate; quieter curves.",
            shear_only: false,
            keys: vec![
                KnobKey {
                    key: "contact.restitution",
                    value: KnobValue::Remove,
                },
                key("contact.normal_damping_ratio", "beta"),
                key("contact.shear_damping_ratio", "beta"),
            ],
        },
        |v| Ok(Box::new(ViscousDamping { beta: v.get("beta").copied() })),
    );
}

/// The runtime effects of the cap, the device and the friction schedule.
fn runtime(c: &mut Catalogue) {
    c.register(
        EffectInfo {
            name: "cap_glue",
            params: switch(),
            physics: "Spheres touching the caps at the end of consolidation cannot slide: their x and y move with the cap (seed A-5).",
            signature: "Ring profile follows ideal simple shear; typical undrained response with a clear phase transformation.",
            shear_only: true,
            keys: Vec::new(),
        },
        |_| Ok(Box::new(CapGlue { glue: true })),
    );
    c.register(
        EffectInfo {
            name: "cap_rotation_lock",
            params: switch(),
            physics: "Spheres touching the caps at the end of consolidation cannot rotate (seed A-4).",
            signature: "With low cap friction less shear reaches the specimen; the ring profile freezes early.",
            shear_only: true,
            keys: Vec::new(),
        },
        |_| Ok(Box::new(CapGlue { glue: false })),
    );
    c.register(
        EffectInfo {
            name: "vertical_compliance",
            params: vec![p("stiffness_n_m", "N/m", Some(0.0), 0.0, 1e12, 1e7)],
            physics: "The top cap rests on a spring during shear (0 = rigid): constant volume is imperfect, the specimen can dilate or contract a little.",
            signature: "Smaller excursions of r_u (both signs), softer stress path.",
            shear_only: true,
            keys: Vec::new(),
        },
        |v| Ok(Box::new(VerticalCompliance::new(v["stiffness_n_m"]))),
    );
    c.register(
        EffectInfo {
            name: "device_friction",
            params: vec![p("force_n", "N", Some(0.0), 0.0, 1e4, 20.0)],
            physics: "Coulomb friction in the horizontal drive, added to the measured shear force (in the direction of motion).",
            signature: "A constant offset of tau that flips sign with the direction of shear; largest relative error at small strain.",
            shear_only: true,
            keys: Vec::new(),
        },
        |v| Ok(Box::new(DeviceFriction { force: v["force_n"] })),
    );
    c.register(
        EffectInfo {
            name: "friction_schedule",
            params: switch(),
            physics: "The seed's gravel friction during shear: 0.5 falling to 0.365 by 0.5 % strain, 0.325 from about 1 to 2.5 %, back to 0.365 after 3 % (cyclic: 0.5 falling to 0.365 through the first cycle, by its stress path, then constant). Caps follow the particles.",
            signature: "Higher tau at small strain, a dip at medium strain, recovery at large strain.",
            shear_only: true,
            keys: Vec::new(),
        },
        |_| Ok(Box::new(FrictionSchedule)),
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::effects::Effect;
    use crate::error::Result;
    use std::collections::BTreeMap;

    #[test]
    fn catalogue_checks_names_and_ranges() {
        let c = builtin();
        let t: toml::Table = toml::from_str("mu = 0.4").unwrap();
        assert!(c.make("cap_friction", &t).unwrap().is_some());
        let bad: toml::Table = toml::from_str("mu = 7.0").unwrap();
        let err = |r: Result<Option<Box<dyn Effect>>>| r.err().expect("an error").to_string();
        assert!(err(c.make("cap_friction", &bad)).contains("outside"));
        let unknown: toml::Table = toml::from_str("grip = 1").unwrap();
        assert!(err(c.make("cap_friction", &unknown)).contains("grip"));
        assert!(c.make("warp_drive", &toml::Table::new()).is_err());
        let off: toml::Table = toml::from_str("enabled = false").unwrap();
        assert!(c.make("cap_glue", &off).unwrap().is_none());
    }

    /// A knob reaches the model two ways: diagnose sets it on the typed scenario, a
    /// calibrated.toml (and `--set`) writes its keys into the file. Both give one scenario.
    #[test]
    fn a_knobs_keys_and_its_probe_set_the_same_scenario() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/quick/steel/A-1.toml");
        let shear = |set: &[String]| match crate::scenario::load(&path, set).unwrap() {
            crate::scenario::Scenario::Shear(s) => s,
            _ => panic!("A-1 is a shear scenario"),
        };
        let c = builtin();
        let mut seen = 0;
        for info in c.infos().filter(|i| i.is_knob()) {
            let values: BTreeMap<String, f64> = info
                .params
                .iter()
                .map(|p| (p.name.to_string(), p.probe))
                .collect();
            let table: toml::Table = values
                .iter()
                .map(|(k, v)| (k.clone(), toml::Value::Float(*v)))
                .collect();
            let mut probed = shear(&[]);
            let knob = c.make(info.name, &table).unwrap().unwrap();
            if knob.configure(&mut probed).is_err() {
                continue; // a knob this specimen cannot take (the TST table's shape)
            }
            let written = shear(&info.overrides(&values));
            assert_eq!(
                format!("{probed:?}"),
                format!("{written:?}"),
                "{}: its keys {:?} and its probe differ",
                info.name,
                info.overrides(&values)
            );
            seen += 1;
        }
        assert!(seen >= 5, "only {seen} knobs compared");
    }
}

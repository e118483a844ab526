//! Servo laws for wall bodies: a velocity from the error between measured and target force.
//!
//! The error is `e = F - s * target`, with F the force the particles exert on the body along
//! the servo's axis and `s` the sign that makes `s * target` the force the particles exert
//! when the target is met (+1 for a top cap pressed up by the specimen, -1 for a bottom cap
//! that must be pushed against it). A positive error moves the body along +axis.
//!
//! Both laws divide by the force one step of motion at speed v adds, per unit v: k dt from
//! the contacts' springs (k their summed normal stiffness) and, at once, c from their
//! dashpots (c their summed normal dashpot coefficient). So the scale is k_eff dt with
//! k_eff = k + c / dt. PFC's servo counts the springs only; with dashpots of damping ratio
//! beta the instant part is c / (k dt) = 2 beta / (omega dt) times the spring part (omega the
//! contact's frequency), tens of times beta for a DEM timestep, and a servo that ignores it
//! overshoots every step and chatters at its speed limit instead of settling: on one
//! contact its error obeys e' = (1 - alpha (1 + g)) e + alpha g e_prev with g = c / (k dt),
//! whose roots leave the unit circle once g > (2 - alpha) / (2 alpha).

/// Which law turns the force error into a velocity.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ServoLaw {
    /// PFC's servo: v = alpha e / (k_eff dt), with k_eff the summed normal stiffness of the
    /// body's contacts, plus their dashpot coefficients over dt where the servo counts them
    /// (module documentation); alpha is PFC's relaxation factor. On PFC's scale (springs
    /// only) the loop is stable while c / (k dt) < (2 - alpha) / (2 alpha).
    Pfc {
        /// Relaxation factor alpha (0 < alpha <= 1).
        alpha: f64,
    },
    /// PID on the same scale: v = (Kp e + Ki (1/T) integral(e) dt + Kd T de/dt) / (k_eff dt).
    /// With Ki = Kd = 0 it is the PFC servo with alpha = Kp.
    Pid {
        /// Proportional gain (dimensionless).
        kp: f64,
        /// Integral gain (dimensionless).
        ki: f64,
        /// Derivative gain (dimensionless).
        kd: f64,
        /// Time scale T of the integral and derivative terms (s).
        time_s: f64,
    },
}

/// A servo on one axis of a body.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Servo {
    /// Target force magnitude (N).
    pub target_n: f64,
    /// Sign s of the particle force at the target (see the module documentation).
    pub sign: f64,
    /// Law.
    pub law: ServoLaw,
    /// Largest speed the servo may command (m/s).
    pub max_speed: f64,
    /// Stiffness used when the body has no contacts (N/m).
    pub min_stiffness: f64,
    /// Whether the scale counts the contacts' dashpots (k + c/dt) or their springs only (k,
    /// PFC's scale: the default, as in the scenarios' `servo_dashpots`).
    pub dashpots: bool,
    integral: f64,
    previous: Option<f64>,
}

impl Servo {
    /// A servo on `target_n` with sign `sign`.
    pub fn new(
        target_n: f64,
        sign: f64,
        law: ServoLaw,
        max_speed: f64,
        min_stiffness: f64,
    ) -> Self {
        Self {
            target_n,
            sign,
            law,
            max_speed,
            min_stiffness,
            dashpots: false,
            integral: 0.0,
            previous: None,
        }
    }

    /// The same servo with its scale counting the dashpots (`true`) or on PFC's scale.
    pub fn with_dashpots(self, dashpots: bool) -> Self {
        Self { dashpots, ..self }
    }

    /// The largest dashpot share g = c / (k dt) of the loop gain that this servo stands
    /// when its scale counts the springs only (module documentation): (2 - a) / (2 a), with
    /// a the relaxation factor (PFC) or the proportional gain (PID); `None` when the scale
    /// counts the dashpots, which stands any.
    pub fn stable_dashpot_share(&self) -> Option<f64> {
        if self.dashpots {
            return None;
        }
        let a = match self.law {
            ServoLaw::Pfc { alpha } => alpha,
            ServoLaw::Pid { kp, .. } => kp,
        };
        Some((2.0 - a) / (2.0 * a))
    }

    /// Force error e = F - s * target (N).
    pub fn error(&self, force: f64) -> f64 {
        force - self.sign * self.target_n
    }

    /// Velocity for this step from the measured `force`, the contacts' summed normal
    /// `stiffness` (N/m) and their summed normal dashpot coefficient `damping` (N s/m).
    pub fn velocity(&mut self, force: f64, stiffness: f64, damping: f64, dt: f64) -> f64 {
        let e = self.error(force);
        let c = if self.dashpots { damping } else { 0.0 };
        let k = stiffness.max(self.min_stiffness) + c / dt;
        let gain = 1.0 / (k * dt);
        let v = match self.law {
            ServoLaw::Pfc { alpha } => alpha * e * gain,
            ServoLaw::Pid { kp, ki, kd, time_s } => {
                self.integral += e * dt;
                let de = self.previous.map_or(0.0, |p| (e - p) / dt);
                self.previous = Some(e);
                (kp * e + ki * self.integral / time_s + kd * time_s * de) * gain
            }
        };
        v.clamp(-self.max_speed, self.max_speed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cap on one spring-dashpot contact (k, c): the particles push it up with
    /// F = k delta + c (approach speed), delta = d0 - z. Returns the force errors, relative to
    /// the target, of the last 100 of `steps` steps, with the servo told the dashpot's
    /// coefficient or not.
    fn last_errors(law: ServoLaw, c: f64, tell_damping: bool, steps: usize) -> Vec<f64> {
        let (k, dt, target) = (1e6, 1e-6, 100.0);
        let mut servo = Servo::new(target, 1.0, law, 1000.0, 1.0).with_dashpots(tell_damping);
        let (mut z, mut v) = (0.0, 0.0);
        let mut errors = Vec::new();
        for n in 0..steps {
            let force = k * (0.0 - z) + c * (-v);
            if n >= steps - 100 {
                errors.push((force - target) / target);
            }
            v = servo.velocity(force, k, c, dt);
            z += v * dt;
        }
        errors
    }

    #[test]
    fn the_servo_settles_on_dashpots_it_counts() {
        // c / (k dt) = 3: what a dashpot of damping ratio 0.1 adds at a DEM timestep
        let worst = |e: Vec<f64>| e.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for law in [
            ServoLaw::Pfc { alpha: 0.8 },
            ServoLaw::Pid {
                kp: 0.5,
                ki: 0.0,
                kd: 0.0,
                time_s: 1e-3,
            },
        ] {
            let counted = worst(last_errors(law, 3.0, true, 2000));
            assert!(
                counted < 1e-9,
                "{law:?}: error {counted} with the dashpot counted"
            );
            // the scale is what one step of motion adds: from rest, the first step removes
            // exactly the fraction alpha (Kp) of the error, for any dashpot
            let first = last_errors(law, 3.0, true, 101)[0];
            let alpha = match law {
                ServoLaw::Pfc { alpha } => alpha,
                ServoLaw::Pid { kp, .. } => kp,
            };
            assert!((first - (alpha - 1.0)).abs() < 1e-12, "{law:?}: {first}");
            // the spring-only scale overshoots every step: the cap chatters at its speed
            // limit around the target instead of settling
            let ignored = worst(last_errors(law, 3.0, false, 2000));
            assert!(
                ignored > 0.1,
                "{law:?}: error {ignored} with the dashpot ignored"
            );
            // PFC's scale is stable up to c / (k dt) = (2 - alpha) / (2 alpha), 0.75 at
            // alpha 0.8 (and 1.5 for the PID at Kp 0.5): just below it still settles, just
            // above it chatters; the servo states its own bound
            let springs_only = Servo::new(1.0, 1.0, law, 1.0, 1.0);
            let bound = springs_only.stable_dashpot_share().expect("springs only");
            let expected = if let ServoLaw::Pfc { .. } = law {
                0.75
            } else {
                1.5
            };
            assert!((bound - expected).abs() < 1e-12, "{law:?}: {bound}");
            assert!(worst(last_errors(law, 0.93 * bound, false, 4000)) < 1e-9);
            assert!(worst(last_errors(law, 1.07 * bound, false, 2000)) > 0.1);
            assert_eq!(
                springs_only.with_dashpots(true).stable_dashpot_share(),
                None
            );
            // without dashpots the two scales are the same
            assert_eq!(
                last_errors(law, 0.0, true, 500),
                last_errors(law, 0.0, false, 500)
            );
        }
    }
}

//! Servo laws for wall bodies: a velocity from the error between measured and target force.
//!
//! The error is `e = F - s * target`, with F the force the particles exert on the body along
//! the servo's axis and `s` the sign that makes `s * target` the force the particles exert
//! when the target is met (+1 for a top cap pressed up by the specimen, -1 for a bottom cap
//! that must be pushed against it). A positive error moves the body along +axis.

/// Which law turns the force error into a velocity.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ServoLaw {
    /// PFC's servo: v = alpha e / (k dt), with k the summed normal stiffness of the body's
    /// contacts; alpha <= 0.5 keeps it stable (PFC's relaxation factor).
    Pfc {
        /// Relaxation factor alpha (0 < alpha <= 1).
        alpha: f64,
    },
    /// PID on the same scale: v = (Kp e + Ki (1/T) integral(e) dt + Kd T de/dt) / (k dt).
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
            integral: 0.0,
            previous: None,
        }
    }

    /// Force error e = F - s * target (N).
    pub fn error(&self, force: f64) -> f64 {
        force - self.sign * self.target_n
    }

    /// Velocity for this step from the measured `force` and the contacts' summed `stiffness`.
    pub fn velocity(&mut self, force: f64, stiffness: f64, dt: f64) -> f64 {
        let e = self.error(force);
        let k = stiffness.max(self.min_stiffness);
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

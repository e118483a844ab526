//! Progress on a terminal: stage, strain or cycle, steps per second, ETA. Silent when stderr
//! is not a terminal or when `--quiet` is given.
use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// A progress line printer.
pub struct Progress {
    enabled: bool,
    start: Instant,
    last: Instant,
    last_steps: u64,
    stage: String,
}

impl Progress {
    /// Enabled when stderr is a terminal and not `quiet`.
    pub fn new(quiet: bool) -> Self {
        let now = Instant::now();
        Self {
            enabled: !quiet && std::io::stderr().is_terminal(),
            start: now,
            last: now,
            last_steps: 0,
            stage: String::new(),
        }
    }

    /// A silent printer.
    pub fn silent() -> Self {
        let mut p = Self::new(true);
        p.enabled = false;
        p
    }

    /// Report `fraction` (0..1) done of `stage`, with `what` (strain, cycle...), at `steps`.
    pub fn update(&mut self, stage: &str, what: &str, fraction: f64, steps: u64) {
        if !self.enabled {
            return;
        }
        let now = Instant::now();
        if self.stage != stage {
            self.stage = stage.to_string();
            self.start = now;
        }
        if now - self.last < Duration::from_millis(500) {
            return;
        }
        let rate = (steps - self.last_steps.min(steps)) as f64 / (now - self.last).as_secs_f64();
        self.last = now;
        self.last_steps = steps;
        let elapsed = (now - self.start).as_secs_f64();
        let eta = if fraction > 1e-6 {
            format!("{:.0} s", elapsed * (1.0 - fraction) / fraction)
        } else {
            "?".into()
        };
        let mut e = std::io::stderr();
        let _ = write!(
            e,
            "\r\x1b[2K{stage}: {what} ({:.0} %), {:.0} steps/s, stage ETA {eta}",
            100.0 * fraction.clamp(0.0, 1.0),
            rate
        );
        let _ = e.flush();
    }

    /// Show `text` as the current line (a study's round: how many runs are done).
    pub fn status(&mut self, text: &str) {
        if !self.enabled {
            return;
        }
        let mut e = std::io::stderr();
        let _ = write!(e, "\r\x1b[2K{text}");
        let _ = e.flush();
    }

    /// End the current line.
    pub fn finish_line(&mut self) {
        if self.enabled {
            eprintln!();
        }
    }
}

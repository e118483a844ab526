//! Progress on a terminal: stage, strain or cycle, steps per second, the stage's ETA, drawn by
//! indicatif. Silent when stderr is not a terminal or when `--quiet` is given, so that a
//! pipe or a log file gets nothing but the command's own output.
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Resolution of the bar: a stage's fraction done in thousandths.
const TICKS: u64 = 1000;

/// A progress line.
pub struct Progress {
    bar: Option<ProgressBar>,
    last: Instant,
    last_steps: u64,
    stage: String,
    /// Whether the line shows a status text rather than a stage.
    status: bool,
}

fn stage_style() -> ProgressStyle {
    ProgressStyle::with_template("{prefix}: {msg} [{bar:24}] {percent:>3} %, stage ETA {eta}")
        .expect("a valid template")
        .progress_chars("=> ")
}

fn status_style() -> ProgressStyle {
    ProgressStyle::with_template("{msg}").expect("a valid template")
}

impl Progress {
    /// Drawn when stderr is a terminal and not `quiet`.
    pub fn new(quiet: bool) -> Self {
        let enabled = !quiet && std::io::stderr().is_terminal();
        Self {
            bar: enabled.then(Self::bar),
            last: Instant::now(),
            last_steps: 0,
            stage: String::new(),
            status: false,
        }
    }

    /// A silent one.
    pub fn silent() -> Self {
        Self::new(true)
    }

    fn bar() -> ProgressBar {
        let bar = ProgressBar::with_draw_target(Some(TICKS), ProgressDrawTarget::stderr());
        bar.set_style(stage_style());
        bar
    }

    /// Report `fraction` (0..1) done of `stage`, with `what` (strain, cycle...), at `steps`.
    pub fn update(&mut self, stage: &str, what: &str, fraction: f64, steps: u64) {
        let Some(bar) = &self.bar else { return };
        let now = Instant::now();
        if self.stage != stage || self.status {
            self.stage = stage.to_string();
            self.status = false;
            bar.reset();
            bar.set_style(stage_style());
            bar.set_prefix(stage.to_string());
        }
        if now - self.last < Duration::from_millis(500) {
            return;
        }
        let rate = (steps - self.last_steps.min(steps)) as f64 / (now - self.last).as_secs_f64();
        self.last = now;
        self.last_steps = steps;
        bar.set_message(format!("{what}, {rate:.0} steps/s"));
        bar.set_position((fraction.clamp(0.0, 1.0) * TICKS as f64) as u64);
    }

    /// Show `text` as the current line (a study's round: how many runs are done).
    pub fn status(&mut self, text: &str) {
        let Some(bar) = &self.bar else { return };
        if !self.status {
            self.status = true;
            bar.set_style(status_style());
        }
        bar.set_message(text.to_string());
    }

    /// End the current line; the next update starts a new one.
    pub fn finish_line(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish();
            self.bar = Some(Self::bar());
            self.stage.clear();
            self.status = false;
        }
    }

    /// Whether anything is drawn.
    pub fn is_drawn(&self) -> bool {
        self.bar.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::Progress;

    #[test]
    fn quiet_and_silent_draw_nothing() {
        let mut p = Progress::new(true);
        p.update("shear", "1.0 %", 0.1, 100);
        p.status("3 of 8 runs");
        p.finish_line();
        assert!(!p.is_drawn());
        assert!(!Progress::silent().is_drawn());
    }
}

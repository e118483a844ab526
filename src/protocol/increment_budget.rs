//! The step budget of one consolidation increment: when an increment that has not reached
//! its target stops, goes on, or fails.

/// How the end of an increment's step budget is judged.
pub(super) enum Judged {
    /// The budget is given again.
    Extended,
    /// Close enough to go on: at one step's `force`, or at the mean force over its last
    /// `mean_of` steps.
    CloseEnough { force: f64, mean_of: Option<u64> },
    /// Too far from the target: the mean force over the last `mean_of` steps.
    Short { mean: f64, mean_of: u64 },
}

/// An increment's step budget: `max` steps, given again from the step at which the cap
/// first began to carry a tenth of the target (the cap may have spent most of it following
/// a packing still settling). An increment that would fail at the end of that is judged
/// again by the mean force over the budget's last tenth (one step's force dips far below
/// the mean while a frictionless bed rearranges under the cap) and, still short, gets the
/// budget once more from the last time the cap began to carry a tenth of the target (the
/// cap may have travelled most of its budget down to a loose bed at its speed limit, and a
/// grain it hit on the way made the first). An increment that went on before goes on the
/// same way: the lab suite's packings were drawn with it.
pub(super) struct Budget {
    max: u64,
    limit: u64,
    tail: u64,
    tail_sum: f64,
    tail_n: u64,
    first: Option<u64>,
    last: Option<u64>,
    carrying: bool,
    late: bool,
}

impl Budget {
    pub(super) fn new(max: u64) -> Self {
        Self {
            max,
            limit: max,
            tail: (max / 10).max(1),
            tail_sum: 0.0,
            tail_n: 0,
            first: None,
            last: None,
            carrying: false,
            late: false,
        }
    }

    /// The step at which the budget now ends.
    pub(super) fn limit(&self) -> u64 {
        self.limit
    }

    /// The cap's force at step `n`.
    pub(super) fn step(&mut self, n: u64, force: f64) {
        if n + self.tail > self.limit {
            self.tail_sum += force;
            self.tail_n += 1;
        }
    }

    /// The end of a hold window at step `n`: whether the cap carried a tenth of the target.
    pub(super) fn window(&mut self, n: u64, carrying: bool) {
        if carrying && !self.carrying {
            self.first = self.first.or(Some(n));
            self.last = Some(n);
        }
        self.carrying = carrying;
    }

    /// At the end of the budget (`n` steps, the cap's `force` now): go on, stop, or fail.
    pub(super) fn judge(&mut self, n: u64, force: f64, target: f64, within: f64) -> Judged {
        let far = |f: f64| ((f - target) / target).abs() >= within;
        if !far(force) {
            return Judged::CloseEnough {
                force,
                mean_of: None,
            };
        }
        let budget = |r: &u64| r + self.max > n;
        if let Some(r) = self.first.filter(budget) {
            self.limit = r + self.max;
            return Judged::Extended;
        }
        let mean = self.tail_sum / self.tail_n.max(1) as f64;
        if !far(mean) {
            return Judged::CloseEnough {
                force: mean,
                mean_of: Some(self.tail_n),
            };
        }
        if let Some(r) = self.last.filter(budget).filter(|_| !self.late) {
            self.late = true;
            self.limit = r + self.max;
            (self.tail_sum, self.tail_n) = (0.0, 0);
            return Judged::Extended;
        }
        Judged::Short {
            mean,
            mean_of: self.tail_n,
        }
    }
}

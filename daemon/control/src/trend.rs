//! The reference's recent course, w(k+d−i) − w(k+d) for i = 1 … MAX_N: what
//! the law's feed-forward needs to know of a moving reference. The
//! controller keeps it a tick at a time from the w(k+d) it is fed; a held
//! reference resets it, so the paper's step sees a flat course and no
//! feed-forward at all.

use crate::orders::MAX_N;

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReferenceTrend {
    /// w(k+d), w(k+d−1), … as fed forward on this tick and the ones before.
    ahead_counts: [f64; MAX_N + 1],
}

impl ReferenceTrend {
    /// A reference at rest at `counts` since ever (after a step, an enable).
    pub fn rest_at(&mut self, counts: f64) {
        self.ahead_counts = [counts; MAX_N + 1];
    }

    /// This tick's w(k+d).
    pub fn push(&mut self, ahead_counts: f64) {
        self.ahead_counts.copy_within(0..MAX_N, 1);
        self.ahead_counts[0] = ahead_counts;
    }

    /// As saved in a controller state.
    pub fn from_ahead_counts(ahead_counts: [f64; MAX_N + 1]) -> ReferenceTrend {
        ReferenceTrend { ahead_counts }
    }

    pub fn ahead_counts(&self) -> [f64; MAX_N + 1] {
        self.ahead_counts
    }

    /// w(k+d−i) − w(k+d), for i = 1 …
    pub fn behind_counts(&self, i: usize) -> f64 {
        self.ahead_counts[i] - self.ahead_counts[0]
    }

    /// True when the reference has not moved over the window.
    pub fn is_flat(&self) -> bool {
        self.ahead_counts.iter().all(|&w| w == self.ahead_counts[0])
    }
}

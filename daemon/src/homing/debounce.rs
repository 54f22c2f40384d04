//! Switch levels that count only once they have held for a while, and
//! where the axis stood when the level that held first appeared: a bouncing
//! contact moves its edge by at most the bounce, not by the wait.

/// One switch, debounced.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Debounced {
    /// Periods a level must hold (0: at once).
    periods: u32,
    /// The level that counts.
    level: bool,
    /// The level last read, and for how many periods it has held.
    candidate: bool,
    held_periods: u32,
    /// Where the candidate first appeared, counts.
    candidate_at_counts: i64,
    /// Where the level that counts first appeared, counts.
    edge_counts: i64,
    started: bool,
}

impl Debounced {
    pub fn new(periods: u32) -> Debounced {
        Debounced {
            periods,
            ..Debounced::default()
        }
    }

    /// Takes this tick's raw level; `elapsed_periods` have passed since the
    /// last one. The first reading counts at once (there is no edge to time).
    pub fn update(&mut self, raw: bool, position_counts: i64, elapsed_periods: u32) {
        if !self.started {
            self.started = true;
            *self = Debounced {
                level: raw,
                candidate: raw,
                candidate_at_counts: position_counts,
                edge_counts: position_counts,
                ..*self
            };
            return;
        }
        if raw != self.candidate {
            self.candidate = raw;
            self.held_periods = 0;
            self.candidate_at_counts = position_counts;
        } else {
            self.held_periods = self.held_periods.saturating_add(elapsed_periods.max(1));
        }
        if self.candidate != self.level && self.held_periods >= self.periods {
            self.level = self.candidate;
            self.edge_counts = self.candidate_at_counts;
        }
    }

    /// The level that counts: true = pressed.
    pub fn pressed(&self) -> bool {
        self.level
    }

    /// Where the axis stood when the present level first appeared, counts.
    pub fn edge_counts(&self) -> i64 {
        self.edge_counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_level_counts_once_it_holds_and_keeps_its_first_position() {
        let mut switch = Debounced::new(3);
        switch.update(false, 0, 0);
        assert!(!switch.pressed());
        // Bounce: on, off, on, then held.
        for (raw, position) in [(true, 10), (false, 11), (true, 12), (true, 13), (true, 14)] {
            switch.update(raw, position, 1);
            assert!(!switch.pressed(), "not yet held at {position}");
        }
        switch.update(true, 15, 1);
        assert!(switch.pressed());
        assert_eq!(switch.edge_counts(), 12, "where the level that held began");
    }

    #[test]
    fn no_debounce_takes_every_level_at_once() {
        let mut switch = Debounced::new(0);
        switch.update(false, 0, 0);
        switch.update(true, 5, 1);
        assert!(switch.pressed());
        assert_eq!(switch.edge_counts(), 5);
        switch.update(false, 4, 1);
        assert!(!switch.pressed());
        assert_eq!(switch.edge_counts(), 4);
    }
}

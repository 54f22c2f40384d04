//! On target, as a stage controller reports it (PI's ONT?): the reference
//! has come to rest and the position has stayed within a window of it for
//! a settling time.

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnTarget {
    window_counts: f64,
    settle_periods: u32,
    inside_periods: u32,
}

impl OnTarget {
    pub fn new(window_counts: f64, settle_periods: u32) -> OnTarget {
        OnTarget {
            window_counts,
            settle_periods,
            inside_periods: 0,
        }
    }

    /// One tick `periods` long: whether the axis is now on target.
    pub fn update(&mut self, at_rest: bool, error_counts: f64, periods: u32) -> bool {
        if at_rest && error_counts.abs() <= self.window_counts {
            self.inside_periods = self.inside_periods.saturating_add(periods);
        } else {
            self.inside_periods = 0;
        }
        self.inside_periods >= self.settle_periods
    }

    /// Forget the time spent inside (a new target, or the drive went off).
    pub fn clear(&mut self) {
        self.inside_periods = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn on_target_needs_rest_the_window_and_the_settling_time() {
        let mut on_target = OnTarget::new(1.0, 3);
        assert!(!on_target.update(true, 0.5, 1));
        assert!(!on_target.update(true, -1.0, 1));
        assert!(on_target.update(true, 0.0, 1));
        assert!(!on_target.update(true, 1.5, 1), "outside the window");
        assert!(
            !on_target.update(false, 0.0, 2),
            "the reference still moves"
        );
        assert!(on_target.update(true, 0.0, 3), "missed periods count");
    }
}

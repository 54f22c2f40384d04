//! How well a wave was followed, from the state samples alone: one
//! definition for `usmd simulate --track`, `usmd reproduce tracking` and
//! `usmctl track --wait`. The error is reference − position on each tick
//! on the wave, counted from one wave period after it starts (the first
//! period is the approach's and the adaptation's) to its end.

use crate::state::{MotionCode, StateSample};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingError {
    /// Ticks on the wave not counted: one period of it.
    skip_ticks: u64,
    wave_ticks: u64,
    sum_squares: f64,
    max_abs_counts: f64,
    counted_ticks: u64,
}

impl TrackingError {
    pub fn new(frequency_hz: f64, period_s: f64) -> TrackingError {
        TrackingError {
            skip_ticks: (1.0 / (frequency_hz * period_s)).ceil() as u64,
            wave_ticks: 0,
            sum_squares: 0.0,
            max_abs_counts: 0.0,
            counted_ticks: 0,
        }
    }

    pub fn observe(&mut self, sample: &StateSample) {
        if sample.motion() != Some(MotionCode::Tracking) {
            return;
        }
        self.wave_ticks += 1;
        if self.wave_ticks <= self.skip_ticks {
            return;
        }
        let error = sample.reference_counts - sample.position_counts as f64;
        self.sum_squares += error * error;
        self.max_abs_counts = self.max_abs_counts.max(error.abs());
        self.counted_ticks += 1;
    }

    /// Root mean square, counts; None before a tick was counted.
    pub fn rms_counts(&self) -> Option<f64> {
        (self.counted_ticks > 0).then(|| (self.sum_squares / self.counted_ticks as f64).sqrt())
    }

    /// Largest |reference − position| counted, counts.
    pub fn max_counts(&self) -> f64 {
        self.max_abs_counts
    }

    pub fn counted_ticks(&self) -> u64 {
        self.counted_ticks
    }

    /// Ticks seen on the wave, counted or not.
    pub fn wave_ticks(&self) -> u64 {
        self.wave_ticks
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_ticks_on_the_wave_after_its_first_period_count() {
        let mut tracking = TrackingError::new(100.0, 0.001);
        let mut sample = StateSample {
            motion: MotionCode::Moving.code(),
            reference_counts: 5.0,
            ..StateSample::default()
        };
        tracking.observe(&sample);
        sample.motion = MotionCode::Tracking.code();
        for _ in 0..10 {
            tracking.observe(&sample);
        }
        assert_eq!(tracking.rms_counts(), None, "the first period is skipped");
        sample.reference_counts = 3.0;
        sample.position_counts = 1;
        tracking.observe(&sample);
        sample.reference_counts = -2.0;
        sample.position_counts = 0;
        tracking.observe(&sample);
        assert_eq!(tracking.counted_ticks(), 2);
        assert_eq!(tracking.max_counts(), 2.0);
        assert_eq!(tracking.rms_counts(), Some(2.0));
    }
}

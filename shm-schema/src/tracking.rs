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
    period_s: f64,
    /// The first and the last sample on the wave, ns.
    on_wave_ns: Option<(u64, u64)>,
}

impl TrackingError {
    pub fn new(frequency_hz: f64, period_s: f64) -> TrackingError {
        TrackingError {
            skip_ticks: (1.0 / (frequency_hz * period_s)).ceil() as u64,
            wave_ticks: 0,
            sum_squares: 0.0,
            max_abs_counts: 0.0,
            counted_ticks: 0,
            period_s,
            on_wave_ns: None,
        }
    }

    pub fn observe(&mut self, sample: &StateSample) {
        if sample.motion() != Some(MotionCode::Tracking) {
            return;
        }
        self.wave_ticks += 1;
        let (first_ns, _) = *self
            .on_wave_ns
            .get_or_insert((sample.timestamp_ns, sample.timestamp_ns));
        self.on_wave_ns = Some((first_ns, sample.timestamp_ns));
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

    /// How long the reference was on the wave, seconds, from the samples'
    /// timestamps (a sample the client missed does not shorten it): the
    /// wave's own length, or less where a stop or another command ended it.
    pub fn seconds_on_wave(&self) -> f64 {
        self.on_wave_ns.map_or(0.0, |(first_ns, last_ns)| {
            last_ns.saturating_sub(first_ns) as f64 * 1e-9 + self.period_s
        })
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

    #[test]
    fn the_time_on_the_wave_runs_from_its_first_sample_to_its_last() {
        let mut tracking = TrackingError::new(1.0, 0.001);
        assert_eq!(tracking.seconds_on_wave(), 0.0);
        let at = |timestamp_ns: u64, motion: MotionCode| StateSample {
            timestamp_ns,
            motion: motion.code(),
            ..StateSample::default()
        };
        tracking.observe(&at(1_000_000, MotionCode::Moving));
        // 0.5 s on the wave, a sample missed in the middle.
        tracking.observe(&at(2_000_000, MotionCode::Tracking));
        tracking.observe(&at(3_000_000, MotionCode::Tracking));
        tracking.observe(&at(501_000_000, MotionCode::Tracking));
        tracking.observe(&at(502_000_000, MotionCode::Stopping));
        assert!(
            (tracking.seconds_on_wave() - 0.5).abs() < 1e-9,
            "{tracking:?}"
        );
    }
}

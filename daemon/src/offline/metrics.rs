//! Step-response figures, computed while a run goes (no need to keep the
//! samples), with one definition used everywhere:
//!
//! * **response time**: from the tick that applied the step to the first
//!   tick from which the position stays within ±1 count of the target until
//!   the end of the run (so a run must be long enough to show it stays);
//! * **rise time**: from the first tick at 10 % of the step to the first at 90 %;
//! * **overshoot**: the furthest the position went past the target, counts;
//! * **final error**: target − position at the end of the run, counts.
//!
//! On a noisy encoder the band and the final position may be judged on the
//! mean of the last few readings ([`StepObserver::averaging`]): the noise
//! alone leaves a ±1-count band long after the rotor has stopped.

use serde::Serialize;
use usm_shm_schema::StateSample;

use crate::runner::StateSink;

/// Half-width of the band the position must settle in, counts.
pub const SETTLE_BAND_COUNTS: i64 = 1;
/// The most readings a judgement may average.
pub const MAX_AVERAGED_READINGS: usize = 16;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepMetrics {
    /// None when the run ends outside the band.
    pub response_time_s: Option<f64>,
    /// None when 90 % of the step was never reached.
    pub rise_time_s: Option<f64>,
    pub overshoot_counts: i64,
    pub final_error_counts: i64,
    pub final_position_counts: i64,
    pub from_counts: i64,
    pub to_counts: i64,
    pub ticks: u64,
}

/// Watches one step from `from` to `to`, applied by command `command_id`.
#[derive(Debug, Clone)]
pub struct StepObserver {
    from: i64,
    to: i64,
    command_id: u64,
    period_s: f64,
    applied_tick: Option<u64>,
    /// First tick of the present stay inside the band.
    inside_since: Option<u64>,
    rise_10: Option<u64>,
    rise_90: Option<u64>,
    beyond_max: i64,
    ticks: u64,
    /// The last readings, newest at `ticks % len`; judged on their mean
    /// when more than one.
    readings: [i64; MAX_AVERAGED_READINGS],
    averaged: usize,
    /// Every sample, when asked to keep them.
    pub samples: Option<Vec<StateSample>>,
}

impl StepObserver {
    pub fn new(
        from: i64,
        to: i64,
        command_id: u64,
        period_s: f64,
        keep_samples: bool,
    ) -> StepObserver {
        StepObserver {
            from,
            to,
            command_id,
            period_s,
            applied_tick: None,
            inside_since: None,
            rise_10: None,
            rise_90: None,
            beyond_max: 0,
            ticks: 0,
            readings: [0; MAX_AVERAGED_READINGS],
            averaged: 1,
            samples: keep_samples.then(Vec::new),
        }
    }

    /// Judges the band and the final position on the mean of the last
    /// `readings` readings (1 to [`MAX_AVERAGED_READINGS`]), rounded.
    pub fn averaging(self, readings: usize) -> StepObserver {
        StepObserver {
            averaged: readings.clamp(1, MAX_AVERAGED_READINGS),
            ..self
        }
    }

    /// The position the band and the final error are judged on.
    fn judged_position(&self) -> i64 {
        let count = (self.ticks as usize).min(self.averaged).max(1);
        let sum: i64 = self.readings[..count].iter().sum();
        (sum as f64 / count as f64).round() as i64
    }

    pub fn observe(&mut self, sample: &StateSample) {
        self.readings[self.ticks as usize % self.averaged] = sample.position_counts;
        self.ticks += 1;
        if let Some(samples) = &mut self.samples {
            samples.push(*sample);
        }
        if self.applied_tick.is_none() {
            if sample.last_command_id < self.command_id {
                return;
            }
            self.applied_tick = Some(sample.tick);
        }
        let position = sample.position_counts;
        let direction = (self.to - self.from).signum();
        let progress = (position - self.from) * direction;
        let span = (self.to - self.from).abs();
        if self.rise_10.is_none() && 10 * progress >= span {
            self.rise_10 = Some(sample.tick);
        }
        if self.rise_90.is_none() && 10 * progress >= 9 * span {
            self.rise_90 = Some(sample.tick);
        }
        if direction != 0 {
            self.beyond_max = self.beyond_max.max((position - self.to) * direction);
        }
        if (self.judged_position() - self.to).abs() <= SETTLE_BAND_COUNTS {
            self.inside_since.get_or_insert(sample.tick);
        } else {
            self.inside_since = None;
        }
    }

    pub fn finish(&self) -> StepMetrics {
        let seconds = |from: u64, to: u64| to.saturating_sub(from) as f64 * self.period_s;
        let final_position = if self.ticks > 0 {
            self.judged_position()
        } else {
            self.from
        };
        let applied = self.applied_tick;
        StepMetrics {
            response_time_s: match (applied, self.inside_since) {
                (Some(applied), Some(inside)) => Some(seconds(applied, inside)),
                _ => None,
            },
            rise_time_s: match (self.rise_10, self.rise_90) {
                (Some(ten), Some(ninety)) => Some(seconds(ten, ninety)),
                _ => None,
            },
            overshoot_counts: self.beyond_max.max(0),
            final_error_counts: self.to - final_position,
            final_position_counts: final_position,
            from_counts: self.from,
            to_counts: self.to,
            ticks: self.ticks,
        }
    }
}

impl StateSink for StepObserver {
    fn publish(&mut self, sample: &StateSample) {
        self.observe(sample);
    }
}

/// Figures of every step of a run with many setpoints: each step is
/// measured from the tick that applied it to the tick the next one applied.
#[derive(Debug, Clone)]
pub struct StepSeries {
    /// (command id, target) of the steps not yet begun, in order.
    upcoming: std::collections::VecDeque<(u64, i64)>,
    current: Option<StepObserver>,
    last_target: i64,
    period_s: f64,
    pub steps: Vec<StepMetrics>,
}

impl StepSeries {
    /// `steps` are (command id, target) in the order they are commanded; the
    /// motor starts at `start_counts`.
    pub fn new(start_counts: i64, steps: &[(u64, i64)], period_s: f64) -> StepSeries {
        StepSeries {
            upcoming: steps.iter().copied().collect(),
            current: None,
            last_target: start_counts,
            period_s,
            steps: Vec::new(),
        }
    }

    pub fn observe(&mut self, sample: &StateSample) {
        while let Some(&(id, target)) = self.upcoming.front() {
            if sample.last_command_id < id {
                break;
            }
            self.upcoming.pop_front();
            if let Some(done) = self.current.take() {
                self.steps.push(done.finish());
            }
            self.current = Some(StepObserver::new(
                self.last_target,
                target,
                id,
                self.period_s,
                false,
            ));
            self.last_target = target;
        }
        if let Some(current) = &mut self.current {
            current.observe(sample);
        }
    }

    /// All steps, the last one measured to the end of the run.
    pub fn finish(mut self) -> Vec<StepMetrics> {
        if let Some(done) = self.current.take() {
            self.steps.push(done.finish());
        }
        self.steps
    }
}

impl StateSink for StepSeries {
    fn publish(&mut self, sample: &StateSample) {
        self.observe(sample);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(positions: &[i64]) -> StepMetrics {
        let mut observer = StepObserver::new(0, 100, 1, 0.001, false);
        for (tick, &position) in positions.iter().enumerate() {
            observer.observe(&StateSample {
                tick: tick as u64,
                position_counts: position,
                last_command_id: u64::from(tick >= 1),
                ..StateSample::default()
            });
        }
        observer.finish()
    }

    #[test]
    fn figures_follow_their_definitions() {
        // Applied at tick 1; 10 % at tick 2, 90 % at tick 4; past by 3; settles at tick 7.
        let m = run(&[0, 0, 10, 50, 95, 103, 98, 99, 100, 100, 101]);
        assert_eq!(m.rise_time_s, Some(0.002));
        assert_eq!(m.overshoot_counts, 3);
        assert_eq!(m.response_time_s, Some(0.006));
        assert_eq!(m.final_error_counts, -1);
        assert_eq!(m.ticks, 11);
    }

    #[test]
    fn a_series_splits_at_each_command() {
        let mut series = StepSeries::new(0, &[(1, 10), (2, 0)], 0.001);
        let positions = [0, 5, 10, 10, 10, 6, 1, 0, 0];
        for (tick, &position) in positions.iter().enumerate() {
            let id = match tick {
                0 => 0,
                1..=4 => 1,
                _ => 2,
            };
            series.observe(&StateSample {
                tick: tick as u64,
                position_counts: position,
                last_command_id: id,
                ..StateSample::default()
            });
        }
        let steps = series.finish();
        assert_eq!(steps.len(), 2);
        assert_eq!((steps[0].from_counts, steps[0].to_counts), (0, 10));
        // Within ±1 of 10 from tick 2; applied at tick 1.
        assert_eq!(steps[0].response_time_s, Some(0.001));
        assert_eq!(steps[0].ticks, 4);
        assert_eq!((steps[1].from_counts, steps[1].to_counts), (10, 0));
        assert_eq!(steps[1].response_time_s, Some(0.001));
        assert_eq!(steps[1].final_error_counts, 0);
    }

    #[test]
    fn a_run_that_ends_outside_the_band_has_no_response_time() {
        let m = run(&[0, 0, 50, 97]);
        assert_eq!(m.response_time_s, None);
        assert_eq!(m.final_error_counts, 3);
        assert_eq!(m.overshoot_counts, 0);
    }
}

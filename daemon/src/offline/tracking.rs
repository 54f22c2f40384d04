//! A wave on the virtual clock and its tracking figures, as
//! `usm_shm_schema::tracking` defines them (reference − position, from one
//! wave period after the wave starts to its end).

use serde::Serialize;
use usm_control::PositionController;
use usm_control::motion::{Kinematic, MotionLimits, Profile, Waveform};
use usm_control::motor::MotorParams;
use usm_shm_schema::StateSample;
use usm_shm_schema::tracking::TrackingError;

use super::scenario::{ScenarioError, run_observed};
use crate::loop_body::LoopCommand;
use crate::runner::StateSink;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrackingMetrics {
    /// Root mean square of reference − position, counts (NaN if the wave
    /// was shorter than a period).
    pub tracking_rms_counts: f64,
    /// Largest |reference − position|, counts.
    pub tracking_max_counts: f64,
    /// Ticks counted.
    pub counted_ticks: u64,
    /// Ticks in the run.
    pub ticks: u64,
}

/// Watches a wave's samples.
#[derive(Debug, Clone)]
pub struct TrackingObserver {
    error: TrackingError,
    ticks: u64,
    pub samples: Option<Vec<StateSample>>,
}

impl TrackingObserver {
    pub fn new(wave: &Waveform, period_s: f64, keep_samples: bool) -> TrackingObserver {
        TrackingObserver {
            error: TrackingError::new(wave.frequency_hz, period_s),
            ticks: 0,
            samples: keep_samples.then(Vec::new),
        }
    }

    pub fn finish(&self) -> TrackingMetrics {
        TrackingMetrics {
            tracking_rms_counts: self.error.rms_counts().unwrap_or(f64::NAN),
            tracking_max_counts: self.error.max_counts(),
            counted_ticks: self.error.counted_ticks(),
            ticks: self.ticks,
        }
    }
}

impl StateSink for TrackingObserver {
    fn publish(&mut self, sample: &StateSample) {
        self.ticks += 1;
        self.error.observe(sample);
        if let Some(samples) = &mut self.samples {
            samples.push(*sample);
        }
    }
}

/// One wave, its figures, and (if asked) every sample.
#[derive(Debug, Clone)]
pub struct TrackRun {
    pub metrics: TrackingMetrics,
    pub samples: Vec<StateSample>,
}

/// Ticks a run needs: the approach from rest at `from_counts`, the wave,
/// and a little for the stop after it.
pub fn track_ticks(from_counts: i64, wave: &Waveform, limits: &MotionLimits, period_s: f64) -> u64 {
    let approach = Profile::to_target(
        Kinematic::at_rest(from_counts as f64),
        wave.start_counts(),
        limits,
    )
    .duration_s();
    ((approach + wave.duration_s + 0.2) / period_s).ceil() as u64 + 2
}

/// The motor starts at rest at its initial position, the wave is commanded
/// at tick 1, and the run lasts until the wave is over (see [`track_ticks`]).
pub fn run_track_into<C: PositionController, S: StateSink>(
    motor: MotorParams,
    controller: C,
    period_ns: u32,
    (wave, limits): (Waveform, MotionLimits),
    keep_samples: bool,
    sink: S,
) -> Result<(TrackRun, S), ScenarioError> {
    motor.validate()?;
    let period_s = f64::from(period_ns) * 1e-9;
    let ticks = track_ticks(motor.initial_position_counts, &wave, &limits, period_s);
    let script = vec![(
        1,
        LoopCommand::Track {
            id: 1,
            wave,
            limits,
        },
    )];
    let observer = TrackingObserver::new(&wave, period_s, keep_samples);
    let (observer, sink) = run_observed(
        (motor, controller, period_ns),
        script,
        ticks,
        observer,
        sink,
    )?;
    let run = TrackRun {
        metrics: observer.finish(),
        samples: observer.samples.unwrap_or_default(),
    };
    Ok((run, sink))
}

//! Past the paper: following a sine. The self-tuning controller (with its
//! feed-forward), the PID baseline tuned on the cold motor's step, and the
//! paper's controller as printed, over amplitudes 1–30° and frequencies
//! 0.2–5 Hz, each wave about 0.72° for at least 5 s and three periods.
//! The error is reference − position from one period in (`offline::tracking`).

use serde::Serialize;
use usm_control::motion::{MotionLimits, WaveShape, Waveform};
use usm_control::motor::MotorParams;
use usm_control::{ControllerConfig, PidController, PositionController, SelfTuningController};

use super::pid_tuning::{TunedPid, tune_on_cold_motor};
use super::table2::ReproduceError;
use super::{PAPER_FROM_COUNTS, PERIOD_NS, paper_controller};
use crate::motion_config::MotionConfig;
use crate::offline::{TrackRun, run_track_into};
use crate::runner::NullSink;

pub const AMPLITUDES_DEG: [f64; 4] = [1.0, 3.0, 10.0, 30.0];
pub const FREQUENCIES_HZ: [f64; 5] = [0.2, 0.5, 1.0, 2.0, 5.0];

/// One controller on one wave.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Tracked {
    /// None when the wave was shorter than a period (not here) or diverged.
    pub rms_counts: Option<f64>,
    pub max_counts: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct TrackingRow {
    pub amplitude_deg: f64,
    pub frequency_hz: f64,
    /// 2π·A·f: above the motor's top speed no controller can follow.
    pub peak_speed_deg_per_s: f64,
    pub self_tuning: Tracked,
    pub pid: Tracked,
    pub paper: Tracked,
}

#[derive(Debug, Clone, Serialize)]
pub struct TrackingReport {
    pub motor_max_speed_deg_per_s: f64,
    pub pid: TunedPid,
    pub rows: Vec<TrackingRow>,
}

/// The wave of one row: about the paper's start, at least 5 s and 3 periods.
pub fn wave(motor: &MotorParams, amplitude_deg: f64, frequency_hz: f64) -> Waveform {
    Waveform {
        shape: WaveShape::Sine,
        center_counts: PAPER_FROM_COUNTS as f64,
        amplitude_counts: amplitude_deg * f64::from(motor.counts_per_rev) / 360.0,
        frequency_hz,
        duration_s: (3.0 / frequency_hz).max(5.0),
    }
}

/// One controller on `wave`, every sample kept when asked.
pub fn track<C: PositionController>(
    motor: MotorParams,
    controller: C,
    wave: Waveform,
    keep_samples: bool,
) -> Result<TrackRun, ReproduceError> {
    let motor = MotorParams {
        initial_position_counts: PAPER_FROM_COUNTS,
        ..motor
    };
    let limits: MotionLimits = MotionConfig::default().rules(motor.counts_per_rev).default;
    let (run, _) = run_track_into(
        motor,
        controller,
        PERIOD_NS,
        (wave, limits),
        keep_samples,
        NullSink,
    )?;
    Ok(run)
}

/// The RMS and maximum of a wave run.
pub fn tracked(run: &TrackRun) -> Tracked {
    let m = run.metrics;
    Tracked {
        rms_counts: m
            .tracking_rms_counts
            .is_finite()
            .then_some(m.tracking_rms_counts),
        max_counts: m.tracking_max_counts,
    }
}

/// The three controllers on every wave of the grid.
pub fn reproduce(
    motor: MotorParams,
    base: &ControllerConfig,
) -> Result<TrackingReport, ReproduceError> {
    let pid = tune_on_cold_motor(motor)?;
    let paper = paper_controller(base, 2, 1, 1, super::PAPER_KP)?;
    let mut rows = Vec::new();
    for amplitude_deg in AMPLITUDES_DEG {
        for frequency_hz in FREQUENCIES_HZ {
            let wave = wave(&motor, amplitude_deg, frequency_hz);
            rows.push(TrackingRow {
                amplitude_deg,
                frequency_hz,
                peak_speed_deg_per_s: std::f64::consts::TAU * amplitude_deg * frequency_hz,
                self_tuning: tracked(&track(
                    motor,
                    SelfTuningController::new(*base)?,
                    wave,
                    false,
                )?),
                pid: tracked(&track(
                    motor,
                    PidController::new(pid.config())?,
                    wave,
                    false,
                )?),
                paper: tracked(&track(
                    motor,
                    SelfTuningController::new(paper)?,
                    wave,
                    false,
                )?),
            });
        }
    }
    Ok(TrackingReport {
        motor_max_speed_deg_per_s: motor.max_speed_deg_per_s,
        pid,
        rows,
    })
}

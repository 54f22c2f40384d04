//! Past the paper, 2: a motor with several times the calibrated dead-zone.
//! The paper's fixed Kp leaves a steady error; learning the dead-zone online
//! brings the final error back to 0 counts without overshoot.

use serde::Serialize;

use super::series::SeriesSummary;
use super::table2::ReproduceError;
use super::thermal::run_profile;
use usm_control::motor::MotorParams;
use usm_control::{ControllerConfig, SelfTuningController};

/// The wide dead-zone is this many times the calibrated one.
pub const WIDENING: f64 = 4.0;
/// Steps every 0.512 s for a minute.
pub const STEP_EVERY_TICKS: u64 = 500;
pub const RUN_TICKS: u64 = 58_594;

#[derive(Debug, Clone, Serialize)]
pub struct DeadZoneRun {
    pub name: String,
    pub summary: SeriesSummary,
    pub final_errors_counts: Vec<i64>,
    pub overshoots_counts: Vec<i64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct DeadZoneReport {
    pub dead_zone_deg: f64,
    pub calibrated_dead_zone_deg: f64,
    pub runs: Vec<DeadZoneRun>,
}

pub fn wide(motor: MotorParams) -> MotorParams {
    MotorParams {
        dead_zone_deg: motor.dead_zone_deg * WIDENING,
        ..motor
    }
}

/// `base` learning the dead-zone, or the paper's fixed Kp without it.
pub fn with_learning(base: &ControllerConfig, learning: bool) -> ControllerConfig {
    if learning {
        ControllerConfig {
            dead_zone_learning: true,
            ..*base
        }
    } else {
        super::fixed_kp(base)
    }
}

pub fn reproduce(
    motor: MotorParams,
    base: &ControllerConfig,
    ticks: u64,
) -> Result<DeadZoneReport, ReproduceError> {
    let wide_motor = wide(motor);
    let mut runs = Vec::new();
    for (name, learning) in [
        ("self-tuning, fixed Kp = 3 (the paper)", false),
        ("self-tuning + dead-zone learning", true),
    ] {
        let controller = SelfTuningController::new(with_learning(base, learning))?;
        let steps = run_profile(wide_motor, controller, ticks, STEP_EVERY_TICKS, None)?;
        runs.push(DeadZoneRun {
            name: name.to_string(),
            summary: SeriesSummary::of(&steps),
            final_errors_counts: steps.iter().map(|s| s.final_error_counts).collect(),
            overshoots_counts: steps.iter().map(|s| s.overshoot_counts).collect(),
        });
    }
    Ok(DeadZoneReport {
        dead_zone_deg: wide_motor.dead_zone_deg,
        calibrated_dead_zone_deg: motor.dead_zone_deg,
        runs,
    })
}

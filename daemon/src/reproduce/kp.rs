//! Figs. 5 and 9–10 of the paper: Kp = 3 reaches the target, Kp = 2 stops in
//! the dead-zone short of it (n = 2, m = 1, d = 1).

use serde::Serialize;

use super::table2::ReproduceError;
use super::{paper_controller, paper_step};
use crate::offline::StepRun;
use usm_control::motor::MotorParams;
use usm_control::{ControllerConfig, SelfTuningController};

#[derive(Debug, Clone, Serialize)]
pub struct KpCase {
    pub kp: f64,
    pub response_time_s: Option<f64>,
    pub overshoot_counts: i64,
    pub final_error_counts: i64,
    pub final_position_counts: i64,
    /// |phase| at the end of the run, degrees, and whether it lies in the dead-zone.
    pub final_phase_deg: f64,
    pub final_phase_in_dead_zone: bool,
}

/// The step of the paper's Figs. 5–10 with gain `kp`, every sample kept.
pub fn run(
    motor: MotorParams,
    base: &ControllerConfig,
    kp: f64,
) -> Result<StepRun, ReproduceError> {
    let controller = SelfTuningController::new(paper_controller(base, 2, 1, 1, kp)?)?;
    Ok(paper_step(motor, controller, true)?)
}

pub fn case(
    motor: MotorParams,
    base: &ControllerConfig,
    kp: f64,
) -> Result<KpCase, ReproduceError> {
    let run = run(motor, base, kp)?;
    let final_phase = run.samples.last().map_or(0.0, |s| s.phase_deg);
    Ok(KpCase {
        kp,
        response_time_s: run.metrics.response_time_s,
        overshoot_counts: run.metrics.overshoot_counts,
        final_error_counts: run.metrics.final_error_counts,
        final_position_counts: run.metrics.final_position_counts,
        final_phase_deg: final_phase,
        final_phase_in_dead_zone: final_phase.abs() < motor.dead_zone_deg,
    })
}

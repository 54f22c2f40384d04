//! Table 2 of the paper: response time of the 0.72° → 36° step for eleven
//! (n, m, d), Kp = 3.

use serde::Serialize;
use thiserror::Error;

use super::{paper_controller, paper_step};
use crate::offline::{ScenarioError, StepMetrics};
use usm_control::motor::MotorParams;
use usm_control::{
    ControllerConfig, ControllerConfigError, ModelOrdersError, PidConfigError, SelfTuningController,
};

/// (n, m, d, response time in s) as printed in the paper, in its order.
pub const PAPER_TABLE2: [(usize, usize, usize, f64); 11] = [
    (2, 2, 2, 0.2273),
    (3, 3, 2, 0.2273),
    (3, 3, 3, 0.2304),
    (2, 1, 2, 0.2273),
    (2, 2, 1, 0.2253),
    (1, 1, 1, 0.3400),
    (1, 2, 1, 0.3379),
    (1, 2, 2, 0.4004),
    (2, 2, 3, 0.2304),
    (1, 1, 2, 0.4024),
    (2, 1, 1, 0.2253),
];

#[derive(Debug, Error)]
pub enum ReproduceError {
    #[error(transparent)]
    Orders(#[from] ModelOrdersError),
    #[error(transparent)]
    Controller(#[from] ControllerConfigError),
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(transparent)]
    Pid(#[from] PidConfigError),
}

#[derive(Debug, Clone, Serialize)]
pub struct Table2Row {
    pub n: usize,
    pub m: usize,
    pub d: usize,
    pub paper_s: f64,
    /// None when the step did not settle within the run.
    pub response_time_s: Option<f64>,
    /// ours / paper.
    pub ratio: Option<f64>,
    pub overshoot_counts: i64,
    pub final_error_counts: i64,
}

#[derive(Debug, Clone, Serialize)]
pub struct Table2 {
    pub rows: Vec<Table2Row>,
    /// Mean of |ours − paper| / paper over the rows that settled.
    pub mean_relative_difference: f64,
    /// Slowest n = 1 row's time over the (2, 1, 1) row's, and the fastest's.
    pub n1_slowdown_min: f64,
    pub n1_slowdown_max: f64,
}

/// One row's step.
pub fn step(
    motor: MotorParams,
    base: &ControllerConfig,
    n: usize,
    m: usize,
    d: usize,
    kp: f64,
) -> Result<StepMetrics, ReproduceError> {
    let controller = SelfTuningController::new(paper_controller(base, n, m, d, kp)?)?;
    let run = paper_step(motor, controller, false)?;
    Ok(run.metrics)
}

pub fn reproduce(motor: MotorParams, base: &ControllerConfig) -> Result<Table2, ReproduceError> {
    let mut rows = Vec::new();
    for (n, m, d, paper_s) in PAPER_TABLE2 {
        let metrics = step(motor, base, n, m, d, super::PAPER_KP)?;
        rows.push(Table2Row {
            n,
            m,
            d,
            paper_s,
            response_time_s: metrics.response_time_s,
            ratio: metrics.response_time_s.map(|t| t / paper_s),
            overshoot_counts: metrics.overshoot_counts,
            final_error_counts: metrics.final_error_counts,
        });
    }
    let differences: Vec<f64> = rows
        .iter()
        .filter_map(|r| r.response_time_s.map(|t| (t - r.paper_s).abs() / r.paper_s))
        .collect();
    let mean_relative_difference = if differences.len() == rows.len() {
        differences.iter().sum::<f64>() / differences.len() as f64
    } else {
        f64::INFINITY
    };
    let reference = rows
        .iter()
        .find(|r| (r.n, r.m, r.d) == (2, 1, 1))
        .and_then(|r| r.response_time_s)
        .unwrap_or(f64::NAN);
    let n1: Vec<f64> = rows
        .iter()
        .filter(|r| r.n == 1)
        .map(|r| r.response_time_s.unwrap_or(f64::INFINITY) / reference)
        .collect();
    Ok(Table2 {
        rows,
        mean_relative_difference,
        n1_slowdown_min: n1.iter().copied().fold(f64::INFINITY, f64::min),
        n1_slowdown_max: n1.iter().copied().fold(0.0, f64::max),
    })
}

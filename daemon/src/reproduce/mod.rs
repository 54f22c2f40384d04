//! The paper's experiments on the simulated motor, with the paper's figures
//! beside ours, and the runs that go past it. Each returns plain data; the
//! `usmd reproduce` command line prints it and draws it.
//!
//! Runs of the paper use its controller exactly as printed
//! (`u0_history = commanded`, eq. (3), Kp = 3, λ = 1, ρ = 0.99, no
//! feed-forward) on the calibrated motor, stepping 0.72° → 36° (20 → 1000
//! counts).

pub mod dead_zone;
pub mod family;
mod family_by_load;
pub mod family_figures;
pub mod family_starts;
pub mod figures;
pub mod kp;
pub mod pid_tuning;
pub mod series;
pub mod standstill;
pub mod table2;
pub mod thermal;
pub mod tracking;
pub mod tracking_figures;

use crate::config::DEFAULT_PERIOD_NS;
use crate::offline::{ScenarioError, StepRun, run_step};
use usm_control::motor::MotorParams;
use usm_control::{ControllerConfig, ModelOrdersError, PositionController, U0History};

/// The paper's experiment: 0.72° → 36°.
pub const PAPER_FROM_COUNTS: i64 = 20;
pub const PAPER_TO_COUNTS: i64 = 1000;

/// Control period of every run, ns.
pub const PERIOD_NS: u32 = DEFAULT_PERIOD_NS as u32;

/// Ticks of one paper step run: 1.5 s, long enough to show the position stays.
pub const STEP_TICKS: u64 = 1465;

/// The paper's dead-zone gain, which its reproduction keeps whatever the
/// default is.
pub const PAPER_KP: f64 = 3.0;

/// `base` with the paper's fixed gain against the dead-zone: Kp = 3, no
/// dead-zone learning, no braking (the rows that show what the learning
/// and the braking change).
pub fn fixed_kp(base: &ControllerConfig) -> ControllerConfig {
    ControllerConfig {
        kp: PAPER_KP,
        dead_zone_learning: false,
        braking: false,
        ..*base
    }
}

/// The paper's controller with the given orders and gain; the other keys
/// (λ, ρ, P0, the trace bound, θ0) come from `base`.
pub fn paper_controller(
    base: &ControllerConfig,
    n: usize,
    m: usize,
    d: usize,
    kp: f64,
) -> Result<ControllerConfig, ModelOrdersError> {
    let config = ControllerConfig {
        n,
        m,
        d,
        kp,
        u0_history: U0History::Commanded,
        dead_zone_learning: false,
        feedforward: false,
        braking: false,
        ..*base
    };
    config.orders()?;
    Ok(config)
}

/// The paper's step, 20 → 1000 counts over 1.5 s, under any controller.
pub fn paper_step<C: PositionController>(
    motor: MotorParams,
    controller: C,
    keep_samples: bool,
) -> Result<StepRun, ScenarioError> {
    run_step(
        motor,
        controller,
        PERIOD_NS,
        PAPER_FROM_COUNTS,
        PAPER_TO_COUNTS,
        STEP_TICKS,
        keep_samples,
    )
}

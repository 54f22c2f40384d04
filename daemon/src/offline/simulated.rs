//! The loop body on a simulated motor: what tests, benchmarks and offline
//! runs build (the daemon builds its loop with `LoopBody::from_config`).

use thiserror::Error;
use usm_control::motor::{MotorParams, MotorParamsError};
use usm_control::{
    ControllerConfig, ControllerConfigError, PositionController, SelfTuningController,
};

use crate::backend::SimBackend;
use crate::loop_body::{LoopBody, LoopSettings};

#[derive(Debug, Error)]
pub enum SimulatedLoopError {
    #[error(transparent)]
    Motor(#[from] MotorParamsError),
    #[error(transparent)]
    Controller(#[from] ControllerConfigError),
}

/// The self-tuning controller on a simulated motor, default supervision.
pub fn simulated_loop(
    motor: MotorParams,
    controller: ControllerConfig,
    period_ns: u32,
    start_enabled: bool,
) -> Result<LoopBody<SimBackend>, SimulatedLoopError> {
    let controller = SelfTuningController::new(controller)?;
    Ok(simulated_loop_with(
        motor,
        controller,
        period_ns,
        start_enabled,
    )?)
}

/// The simulated motor under any position controller (e.g. the PID baseline).
pub fn simulated_loop_with<C: PositionController>(
    motor: MotorParams,
    controller: C,
    period_ns: u32,
    start_enabled: bool,
) -> Result<LoopBody<SimBackend, C>, MotorParamsError> {
    let backend = SimBackend::from_params(motor, period_ns)?;
    Ok(LoopBody::new(
        backend,
        controller,
        LoopSettings::new(period_ns, start_enabled),
    ))
}

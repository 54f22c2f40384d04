//! The simulated motor as a backend, and the loop body built around it.

use thiserror::Error;

use super::{Backend, BackendError, DriveCommand, Reading};
use crate::control::{
    ControllerConfig, ControllerConfigError, PositionController, SelfTuningController,
};
use crate::loop_body::LoopBody;
use crate::motor::{MotorParams, MotorParamsError, SimulatedMotor};

#[derive(Debug, Error)]
pub enum SimulatedLoopError {
    #[error(transparent)]
    Motor(#[from] MotorParamsError),
    #[error(transparent)]
    Controller(#[from] ControllerConfigError),
}

impl LoopBody<SimBackend> {
    /// The loop body on a simulated motor: what the daemon runs with
    /// `--backend sim`, and what tests, benchmarks and offline runs use.
    pub fn simulated(
        motor: MotorParams,
        controller: ControllerConfig,
        period_ns: u32,
        start_enabled: bool,
    ) -> Result<LoopBody<SimBackend>, SimulatedLoopError> {
        let controller = SelfTuningController::new(controller)?;
        LoopBody::simulated_with(motor, controller, period_ns, start_enabled)
    }
}

impl<C: PositionController> LoopBody<SimBackend, C> {
    /// The simulated motor under any position controller (e.g. the PID baseline).
    pub fn simulated_with(
        motor: MotorParams,
        controller: C,
        period_ns: u32,
        start_enabled: bool,
    ) -> Result<LoopBody<SimBackend, C>, SimulatedLoopError> {
        let backend = SimBackend::new(SimulatedMotor::new(motor)?, f64::from(period_ns) * 1e-9);
        Ok(LoopBody::new(backend, controller, period_ns, start_enabled))
    }
}

pub struct SimBackend {
    motor: SimulatedMotor,
    period_s: f64,
    drive: DriveCommand,
}

impl SimBackend {
    pub fn new(motor: SimulatedMotor, period_s: f64) -> SimBackend {
        SimBackend {
            motor,
            period_s,
            drive: DriveCommand::OFF,
        }
    }

    pub fn motor(&self) -> &SimulatedMotor {
        &self.motor
    }
}

impl Backend for SimBackend {
    fn name(&self) -> &'static str {
        "sim"
    }

    fn counts_per_rev(&self) -> u32 {
        self.motor.params().counts_per_rev
    }

    fn read(&mut self, elapsed_periods: u32) -> Result<Reading, BackendError> {
        self.motor
            .advance(f64::from(elapsed_periods) * self.period_s, self.drive);
        Ok(Reading {
            position_counts: self.motor.encoder_counts(),
        })
    }

    fn write(&mut self, command: DriveCommand) -> Result<(), BackendError> {
        self.drive = command;
        Ok(())
    }
}

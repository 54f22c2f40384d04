//! The simulated motor as a backend.

use super::{AxisInputs, Backend, BackendError, DriveCommand, Reading};
use usm_control::motor::{MotorParams, MotorParamsError, SimulatedMotor};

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

    /// A motor with these parameters, integrated over `period_ns` per tick.
    pub fn from_params(motor: MotorParams, period_ns: u32) -> Result<SimBackend, MotorParamsError> {
        Ok(SimBackend::new(
            SimulatedMotor::new(motor)?,
            f64::from(period_ns) * 1e-9,
        ))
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
            inputs: AxisInputs::default(),
        })
    }

    fn write(&mut self, command: DriveCommand) -> Result<(), BackendError> {
        self.drive = command;
        Ok(())
    }
}

//! The simulated motor as a backend.

use super::{Backend, BackendError, DriveCommand, Reading};
use crate::motor::SimulatedMotor;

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

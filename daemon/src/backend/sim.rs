//! The simulated motor as a backend, with the index and switches of its
//! `[motor]` marks read beside the encoder.

use super::{Backend, BackendError, DriveCommand, Reading};
use usm_control::motor::{MarkSensor, MotorParams, MotorParamsError, SimulatedMotor};

pub struct SimBackend {
    motor: SimulatedMotor,
    marks: MarkSensor,
    period_s: f64,
    drive: DriveCommand,
}

impl SimBackend {
    pub fn new(motor: SimulatedMotor, period_s: f64) -> SimBackend {
        // The marks follow the rotor, not the encoder's read noise.
        let marks = MarkSensor::new(motor.params(), motor.rotor_counts());
        SimBackend {
            motor,
            marks,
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

    fn has_reference_inputs(&self) -> bool {
        true
    }

    fn read(&mut self, elapsed_periods: u32) -> Result<Reading, BackendError> {
        let dt_s = f64::from(elapsed_periods) * self.period_s;
        self.motor.advance(dt_s, self.drive);
        Ok(Reading {
            position_counts: self.motor.encoder_counts(),
            inputs: self.marks.sense(self.motor.rotor_counts(), dt_s),
        })
    }

    fn write(&mut self, command: DriveCommand) -> Result<(), BackendError> {
        self.drive = command;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn driven_across_the_index_the_sim_backend_latches_it() {
        let params = MotorParams {
            index_at: Some(250),
            home_switch: Some(100),
            ..MotorParams::default()
        };
        let mut backend = SimBackend::from_params(params, 1_024_000).unwrap();
        assert!(backend.has_reference_inputs());
        let first = backend.read(1).unwrap();
        assert_eq!(first.inputs.index_events, 0);
        assert!(!first.inputs.switches.home);
        backend
            .write(DriveCommand {
                enabled: true,
                phase_deg: 30.0,
            })
            .unwrap();
        let mut reading = first;
        while reading.position_counts < 400 {
            reading = backend.read(1).unwrap();
        }
        assert_eq!(reading.inputs.index_events, 1);
        assert_eq!(reading.inputs.index_position_counts, 250);
        assert!(reading.inputs.switches.home);
        // And back down across it: a second event, the same mark.
        backend
            .write(DriveCommand {
                enabled: true,
                phase_deg: -30.0,
            })
            .unwrap();
        while reading.position_counts > 0 {
            reading = backend.read(1).unwrap();
        }
        assert_eq!(
            (
                reading.inputs.index_events,
                reading.inputs.index_position_counts
            ),
            (2, 250)
        );
        assert!(!reading.inputs.switches.home);
    }

    #[test]
    fn read_noise_does_not_fire_the_index() {
        // The rotor rests mid-count 0, the mark's edge one count above it.
        let params = MotorParams {
            index_at: Some(1),
            encoder_noise_counts: 3.0,
            ..MotorParams::default()
        };
        let mut backend = SimBackend::from_params(params, 1_024_000).unwrap();
        let readings: Vec<Reading> = (0..1_000).map(|_| backend.read(1).unwrap()).collect();
        assert!(readings.iter().any(|r| r.position_counts >= 1));
        assert!(readings.iter().all(|r| r.inputs.index_events == 0));
    }

    #[test]
    fn without_marks_the_sim_backend_reads_no_inputs() {
        let mut backend = SimBackend::from_params(MotorParams::default(), 1_024_000).unwrap();
        backend
            .write(DriveCommand {
                enabled: true,
                phase_deg: 90.0,
            })
            .unwrap();
        for _ in 0..500 {
            assert_eq!(
                backend.read(1).unwrap().inputs,
                usm_control::AxisInputs::default()
            );
        }
    }
}

//! A register-level stand-in for the FPGA core, for development and tests:
//! it reads CONTROL, PHASE_COMMAND and WATCHDOG_KICK like the core would,
//! drives the simulated motor, counts its encoder into ENCODER_COUNT (with
//! the 2³² wrap), and trips the watchdog, turning the drive off, when the
//! kick stops changing for longer than WATCHDOG_TIMEOUT_US.

use std::path::Path;

use serde::Serialize;

use super::map::{MapError, RegisterMap};
use super::regs::*;
use crate::backend::DriveCommand;
use usm_control::motor::{MotorParams, MotorParamsError, SimulatedMotor};

pub struct FpgaEmulator {
    /// The register file; each access borrows a `Registers` view of it.
    map: RegisterMap,
    motor: SimulatedMotor,
    initial_count: u32,
    last_kick: u32,
    since_kick_s: f64,
    watchdog_was_enabled: bool,
    latched: u32,
}

#[derive(Debug, thiserror::Error)]
pub enum EmulatorError {
    #[error(transparent)]
    Map(#[from] MapError),
    #[error(transparent)]
    Motor(#[from] MotorParamsError),
}

/// What the registers say, for `usm-fpga-emu --status`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RegisterState {
    pub id: u32,
    pub version_major: u32,
    pub version_minor: u32,
    /// STATUS.DRIVE_ACTIVE: the phases are being driven.
    pub drive_enabled: bool,
    /// CONTROL.DRIVE_ENABLE: what the daemon asks for.
    pub drive_enable_requested: bool,
    pub watchdog_enabled: bool,
    pub watchdog_tripped: bool,
    pub encoder_fault: bool,
    pub drive_fault: bool,
    pub encoder_count: u32,
    pub phase_deg: f64,
    pub drive_frequency_hz: u32,
    pub watchdog_timeout_us: u32,
    pub watchdog_kick: u32,
}

impl RegisterState {
    pub fn read(registers: &Registers<'_>) -> RegisterState {
        let control = registers.read(CONTROL);
        let status = registers.read(STATUS);
        let version = registers.read(VERSION);
        RegisterState {
            id: registers.read(ID),
            version_major: version >> 16,
            version_minor: version & 0xFFFF,
            drive_enabled: status & STATUS_DRIVE_ACTIVE != 0,
            drive_enable_requested: control & CONTROL_DRIVE_ENABLE != 0,
            watchdog_enabled: control & CONTROL_WATCHDOG_ENABLE != 0,
            watchdog_tripped: status & STATUS_WATCHDOG_TRIPPED != 0,
            encoder_fault: status & STATUS_ENCODER_FAULT != 0,
            drive_fault: status & STATUS_DRIVE_FAULT != 0,
            encoder_count: registers.read(ENCODER_COUNT),
            phase_deg: register_to_phase(registers.read(PHASE_COMMAND)),
            drive_frequency_hz: registers.read(DRIVE_FREQUENCY_HZ),
            watchdog_timeout_us: registers.read(WATCHDOG_TIMEOUT_US),
            watchdog_kick: registers.read(WATCHDOG_KICK),
        }
    }
}

impl FpgaEmulator {
    /// Creates the register file at `path`, the encoder starting at `initial_count`.
    pub fn create(
        path: &Path,
        motor: MotorParams,
        initial_count: u32,
    ) -> Result<FpgaEmulator, EmulatorError> {
        let map = RegisterMap::create_file(path)?;
        let registers = map.registers();
        registers.write(ENCODER_COUNT, initial_count);
        let motor = SimulatedMotor::new(MotorParams {
            initial_position_counts: 0,
            ..motor
        })?;
        Ok(FpgaEmulator {
            map,
            motor,
            initial_count,
            last_kick: 0,
            since_kick_s: 0.0,
            watchdog_was_enabled: false,
            latched: 0,
        })
    }

    pub fn state(&self) -> RegisterState {
        RegisterState::read(&self.map.registers())
    }

    /// Plays the core for `dt_s` seconds.
    pub fn step(&mut self, dt_s: f64) {
        let registers = self.map.registers();
        let mut control = registers.read(CONTROL);
        if control & CONTROL_FAULT_CLEAR != 0 {
            self.latched = 0;
            control &= !CONTROL_FAULT_CLEAR;
            registers.write(CONTROL, control);
        }
        let kick = registers.read(WATCHDOG_KICK);
        let watchdog = control & CONTROL_WATCHDOG_ENABLE != 0;
        if kick != self.last_kick || !self.watchdog_was_enabled {
            self.last_kick = kick;
            self.since_kick_s = 0.0;
        } else {
            self.since_kick_s += dt_s;
        }
        self.watchdog_was_enabled = watchdog;
        let timeout_s = f64::from(registers.read(WATCHDOG_TIMEOUT_US)) * 1e-6;
        if watchdog && self.since_kick_s > timeout_s {
            self.latched |= STATUS_WATCHDOG_TRIPPED;
        }
        let active = control & CONTROL_DRIVE_ENABLE != 0 && self.latched == 0;
        let drive = DriveCommand {
            enabled: active,
            phase_deg: register_to_phase(registers.read(PHASE_COMMAND)),
        };
        self.motor.advance(dt_s, drive);
        let count = self
            .initial_count
            .wrapping_add(self.motor.encoder_counts() as u32);
        registers.write(ENCODER_COUNT, count);
        registers.write(
            STATUS,
            self.latched | if active { STATUS_DRIVE_ACTIVE } else { 0 },
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::{Backend, MmapBackend, MmapConfig};

    fn config(path: &Path) -> MmapConfig {
        MmapConfig {
            device: path.to_path_buf(),
            address: None,
            counts_per_rev: 10_000,
            watchdog_timeout_us: 5_000,
            drive_frequency_hz: DEFAULT_DRIVE_FREQUENCY_HZ,
        }
    }

    #[test]
    fn backend_and_emulator_meet_through_the_file() {
        let path = std::env::temp_dir().join(format!("usm-emu-{}.regs", std::process::id()));
        let mut emulator =
            FpgaEmulator::create(&path, MotorParams::default(), u32::MAX - 100).unwrap();
        let mut backend = MmapBackend::open(&config(&path)).unwrap();
        emulator.step(1e-3);
        let start = backend.read(1).unwrap().position_counts;
        assert_eq!(start, -101, "the first raw count is taken as signed");
        // Drive forward across the wrap, kicking the watchdog every tick.
        for _ in 0..100 {
            backend
                .write(DriveCommand {
                    enabled: true,
                    phase_deg: 90.0,
                })
                .unwrap();
            emulator.step(1e-3);
            backend.read(1).unwrap();
        }
        let moved = backend.read(1).unwrap().position_counts;
        assert!(moved > 200, "moved to {moved}");
        assert!(
            emulator.state().encoder_count < 1000,
            "the raw count wrapped"
        );
        assert!(emulator.state().drive_enabled);
        // No kick for longer than the 5 ms timeout: tripped, drive off, reported.
        for _ in 0..10 {
            emulator.step(1e-3);
        }
        let state = emulator.state();
        assert!(state.watchdog_tripped && !state.drive_enabled, "{state:?}");
        assert_eq!(
            backend.read(1),
            Err(crate::backend::BackendError::Hardware(
                crate::backend::HardwareFault::Watchdog
            ))
        );
        drop(backend);
        emulator.step(1e-3);
        assert!(
            !emulator.state().drive_enable_requested,
            "dropping the backend turns the drive off"
        );
        std::fs::remove_file(&path).unwrap();
    }
}

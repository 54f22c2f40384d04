//! A register-level stand-in for the FPGA core, for development and tests:
//! it reads CONTROL, PHASE_COMMAND and WATCHDOG_KICK like the core would,
//! drives the simulated motor, counts its encoder into ENCODER_COUNT (with
//! the 2³² wrap), and trips the watchdog, turning the drive off, when the
//! kick stops changing for longer than WATCHDOG_TIMEOUT_US. On a 1.1 map it
//! also latches the `[motor]` index marks into INDEX_COUNT / INDEX_EVENTS and
//! shows the switches in INPUTS.

use std::path::Path;

use serde::Serialize;

use super::map::{MapError, RegisterMap};
use super::regs::*;
use crate::backend::DriveCommand;
use usm_control::motor::{MarkSensor, MotorParams, MotorParamsError, SimulatedMotor};

/// How the emulated core starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EmulatorOptions {
    /// ENCODER_COUNT at start.
    pub initial_count: u32,
    /// The register map's minor version: 1 (the default) has the index and
    /// the switches, 0 plays an older core without them.
    pub version_minor: u32,
}

impl Default for EmulatorOptions {
    fn default() -> Self {
        EmulatorOptions {
            initial_count: 0,
            version_minor: VERSION_MINOR,
        }
    }
}

/// The index mark at raw register count `index_raw` in the emulator's
/// unwrapped counts: the one nearest `initial_count` (the marks repeat every
/// revolution from there).
pub fn index_at_raw(index_raw: u32, initial_count: u32) -> i64 {
    i64::from(initial_count) + i64::from(index_raw.wrapping_sub(initial_count) as i32)
}

pub struct FpgaEmulator {
    /// The register file; each access borrows a `Registers` view of it.
    map: RegisterMap,
    motor: SimulatedMotor,
    /// The `[motor]` marks, in the emulator's unwrapped raw counts
    /// (`initial_count` + the motor's travel).
    marks: MarkSensor,
    reference_inputs: bool,
    index_events: u32,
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
    /// INDEX_COUNT (0 on a 1.0 block).
    pub index_count: u32,
    /// INDEX_EVENTS (0 on a 1.0 block).
    pub index_events: u32,
    /// INPUTS bits: the switches pressed (false on a 1.0 block).
    pub limit_negative: bool,
    pub limit_positive: bool,
    pub home_switch: bool,
}

impl RegisterState {
    pub fn read(registers: &Registers<'_>) -> RegisterState {
        let control = registers.read(CONTROL);
        let status = registers.read(STATUS);
        let version = registers.read(VERSION);
        // Reserved on 1.0: not read there.
        let (index_count, index_events, inputs) = if version & 0xFFFF >= MINOR_REFERENCE_INPUTS {
            (
                registers.read(INDEX_COUNT),
                registers.read(INDEX_EVENTS),
                registers.read(INPUTS),
            )
        } else {
            (0, 0, 0)
        };
        let switches = register_to_switches(inputs);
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
            index_count,
            index_events,
            limit_negative: switches.limit_negative,
            limit_positive: switches.limit_positive,
            home_switch: switches.home,
        }
    }
}

impl FpgaEmulator {
    /// Creates the register file at `path`, the encoder starting at
    /// `initial_count`, a 1.1 map.
    pub fn create(
        path: &Path,
        motor: MotorParams,
        initial_count: u32,
    ) -> Result<FpgaEmulator, EmulatorError> {
        FpgaEmulator::create_with(
            path,
            motor,
            EmulatorOptions {
                initial_count,
                ..EmulatorOptions::default()
            },
        )
    }

    /// Creates the register file at `path` as `options` say. The marks of
    /// `motor` (index, limits, home switch) are in the emulator's unwrapped
    /// raw counts: `initial_count` plus the motor's travel.
    pub fn create_with(
        path: &Path,
        motor: MotorParams,
        options: EmulatorOptions,
    ) -> Result<FpgaEmulator, EmulatorError> {
        let EmulatorOptions {
            initial_count,
            version_minor,
        } = options;
        let motor = SimulatedMotor::new(MotorParams {
            initial_position_counts: 0,
            ..motor
        })?;
        let map =
            RegisterMap::create_file_version(path, version_value(VERSION_MAJOR, version_minor))?;
        let registers = map.registers();
        registers.write(ENCODER_COUNT, initial_count);
        let marks = MarkSensor::new(
            motor.params(),
            i64::from(initial_count) + motor.rotor_counts(),
        );
        let reference_inputs = version_minor >= MINOR_REFERENCE_INPUTS;
        if reference_inputs {
            registers.write(INPUTS, switches_to_register(marks.inputs().switches));
        }
        Ok(FpgaEmulator {
            map,
            motor,
            marks,
            reference_inputs,
            index_events: 0,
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
        let motor_counts = self.motor.encoder_counts();
        let count = self.initial_count.wrapping_add(motor_counts as u32);
        registers.write(ENCODER_COUNT, count);
        if self.reference_inputs {
            // The marks follow the rotor, not the encoder's read noise.
            let inputs = self.marks.sense(
                i64::from(self.initial_count) + self.motor.rotor_counts(),
                dt_s,
            );
            // COUNT before EVENTS, as the core does: a reader that sees the
            // new event count sees its latch.
            if inputs.index_events != self.index_events {
                registers.write(INDEX_COUNT, inputs.index_position_counts as u32);
                registers.write(INDEX_EVENTS, inputs.index_events);
                self.index_events = inputs.index_events;
            }
            registers.write(INPUTS, switches_to_register(inputs.switches));
        }
        registers.write(
            STATUS,
            self.latched | if active { STATUS_DRIVE_ACTIVE } else { 0 },
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::{Backend, MmapBackend, MmapConfig, Switches};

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

    fn temp_file(tag: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!("usm-emu-{tag}-{}.regs", std::process::id()))
    }

    const FORWARD: DriveCommand = DriveCommand {
        enabled: true,
        phase_deg: 90.0,
    };

    /// Drives one way until the backend reads `until`, a tick of 1 ms at a time.
    fn drive_until(
        emulator: &mut FpgaEmulator,
        backend: &mut MmapBackend,
        command: DriveCommand,
        until: impl Fn(&crate::backend::Reading) -> bool,
    ) -> crate::backend::Reading {
        for _ in 0..5_000 {
            backend.write(command).unwrap();
            emulator.step(1e-3);
            let reading = backend.read(1).unwrap();
            if until(&reading) {
                return reading;
            }
        }
        panic!("never reached");
    }

    #[test]
    fn the_index_latch_is_exact_across_the_wrap() {
        let path = temp_file("index-wrap");
        let initial_count = 4_294_966_000;
        let motor = MotorParams {
            index_at: Some(index_at_raw(4_294_967_000, initial_count)),
            ..MotorParams::default()
        };
        let options = EmulatorOptions {
            initial_count,
            ..EmulatorOptions::default()
        };
        let mut emulator = FpgaEmulator::create_with(&path, motor, options).unwrap();
        let mut backend = MmapBackend::open(&config(&path)).unwrap();
        assert!(backend.has_reference_inputs());
        assert_eq!(backend.version_minor(), 1);
        emulator.step(1e-3);
        let first = backend.read(1).unwrap();
        assert_eq!(first.position_counts, -1_296);
        assert_eq!(first.inputs, crate::backend::AxisInputs::default());
        // Across the mark at raw 4294967000 and on across the 2³² wrap.
        let reading = drive_until(&mut emulator, &mut backend, FORWARD, |r| {
            r.position_counts > 500
        });
        assert_eq!(reading.inputs.index_events, 1);
        assert_eq!(reading.inputs.index_position_counts, -296);
        let state = emulator.state();
        assert_eq!((state.index_count, state.index_events), (4_294_967_000, 1));
        assert!(state.encoder_count < 1_000, "the raw count wrapped");
        // The next revolution's mark, 10 000 counts on, latched as exactly.
        let reading = drive_until(&mut emulator, &mut backend, FORWARD, |r| {
            r.inputs.index_events == 2
        });
        assert_eq!(reading.inputs.index_position_counts, 9_704);
        // After the wrap raw and unwrapped counts agree: 4294977000 mod 2³².
        assert_eq!(emulator.state().index_count, 9_704);
        drop(backend);
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn index_events_count_from_when_the_backend_opened() {
        let path = temp_file("index-open");
        let motor = MotorParams {
            index_at: Some(100),
            ..MotorParams::default()
        };
        let mut emulator = FpgaEmulator::create(&path, motor, 0).unwrap();
        {
            // An earlier run moved the axis over the mark.
            let mut backend = MmapBackend::open(&config(&path)).unwrap();
            let reading = drive_until(&mut emulator, &mut backend, FORWARD, |r| {
                r.position_counts > 200
            });
            assert_eq!(reading.inputs.index_events, 1);
        }
        emulator.step(0.1);
        assert_eq!(emulator.state().index_events, 1);
        let mut backend = MmapBackend::open(&config(&path)).unwrap();
        let reading = backend.read(1).unwrap();
        assert_eq!(reading.inputs.index_events, 0);
        assert_eq!(reading.inputs.index_position_counts, 0);
        // Back down over it: the first event of this run, the same mark.
        let reading = drive_until(
            &mut emulator,
            &mut backend,
            DriveCommand {
                enabled: true,
                phase_deg: -90.0,
            },
            |r| r.position_counts < 0,
        );
        assert_eq!(
            (
                reading.inputs.index_events,
                reading.inputs.index_position_counts
            ),
            (1, 100)
        );
        drop(backend);
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn the_switches_reach_the_backend_through_inputs() {
        let path = temp_file("inputs");
        let motor = MotorParams {
            limits: Some([-50, 400]),
            home_switch: Some(150),
            ..MotorParams::default()
        };
        let mut emulator = FpgaEmulator::create(&path, motor, 0).unwrap();
        let mut backend = MmapBackend::open(&config(&path)).unwrap();
        emulator.step(1e-3);
        assert_eq!(
            backend.read(1).unwrap().inputs.switches,
            Switches::default()
        );
        let reading = drive_until(&mut emulator, &mut backend, FORWARD, |r| {
            r.inputs.switches.home
        });
        assert!(reading.position_counts >= 150 && !reading.inputs.switches.limit_positive);
        let reading = drive_until(&mut emulator, &mut backend, FORWARD, |r| {
            r.inputs.switches.limit_positive
        });
        assert!(reading.position_counts >= 400);
        let state = emulator.state();
        assert!(state.limit_positive && state.home_switch && !state.limit_negative);
        assert_eq!(
            emulator.map.registers().read(INPUTS),
            INPUTS_LIMIT_POSITIVE | INPUTS_HOME
        );
        let reading = drive_until(
            &mut emulator,
            &mut backend,
            DriveCommand {
                enabled: true,
                phase_deg: -90.0,
            },
            |r| r.inputs.switches.limit_negative,
        );
        assert!(reading.position_counts <= -50);
        assert!(!reading.inputs.switches.home && !reading.inputs.switches.limit_positive);
        drop(backend);
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn a_1_0_block_has_no_reference_inputs_but_gpio_switches_still_count() {
        let path = temp_file("v1-0");
        let motor = MotorParams {
            index_at: Some(100),
            home_switch: Some(0),
            ..MotorParams::default()
        };
        let options = EmulatorOptions {
            version_minor: 0,
            ..EmulatorOptions::default()
        };
        let mut emulator = FpgaEmulator::create_with(&path, motor, options).unwrap();
        let state = emulator.state();
        assert_eq!((state.version_major, state.version_minor), (1, 0));
        let mut backend = MmapBackend::open(&config(&path)).unwrap();
        assert!(!backend.has_reference_inputs());
        assert_eq!(backend.version_minor(), 0);
        let reading = drive_until(&mut emulator, &mut backend, FORWARD, |r| {
            r.position_counts > 300
        });
        assert_eq!(reading.inputs, crate::backend::AxisInputs::default());
        for offset in [INDEX_COUNT, INDEX_EVENTS, INPUTS] {
            assert_eq!(emulator.map.registers().read(offset), 0, "{offset:#x}");
        }
        // A home line on GPIO, on the same old block.
        let gpio = std::sync::Arc::new(std::sync::atomic::AtomicU32::new(INPUTS_HOME));
        let mut backend = backend.with_gpio_switches(gpio.clone());
        assert!(!backend.has_reference_inputs());
        let switches = backend.read(1).unwrap().inputs.switches;
        assert!(switches.home && !switches.limit_negative && !switches.limit_positive);
        gpio.store(INPUTS_LIMIT_NEGATIVE, std::sync::atomic::Ordering::Relaxed);
        let inputs = backend.read(1).unwrap().inputs;
        assert!(inputs.switches.limit_negative && !inputs.switches.home);
        assert_eq!(inputs.index_events, 0);
        drop(backend);
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn gpio_switches_are_ored_with_the_block_s() {
        let path = temp_file("or");
        let motor = MotorParams {
            home_switch: Some(-10),
            ..MotorParams::default()
        };
        let mut emulator = FpgaEmulator::create(&path, motor, 0).unwrap();
        let gpio = std::sync::Arc::new(std::sync::atomic::AtomicU32::new(INPUTS_LIMIT_POSITIVE));
        let mut backend = MmapBackend::open(&config(&path))
            .unwrap()
            .with_gpio_switches(gpio);
        emulator.step(1e-3);
        let switches = backend.read(1).unwrap().inputs.switches;
        assert!(switches.home && switches.limit_positive && !switches.limit_negative);
        drop(backend);
        std::fs::remove_file(&path).unwrap();
    }
}

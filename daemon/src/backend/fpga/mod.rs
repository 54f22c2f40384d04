//! The hardware backend: the FPGA encoder/drive core's registers, memory
//! mapped. Per tick it reads STATUS and ENCODER_COUNT (and on a 1.1 block
//! INDEX_EVENTS, INDEX_COUNT and INPUTS) and writes PHASE_COMMAND and
//! WATCHDOG_KICK (CONTROL only when the drive is switched): volatile 32-bit
//! accesses to mapped memory, no system call.

pub mod emulator;
mod gpio;
mod map;
pub mod regs;

pub use gpio::{
    GpioError, GpiocdevLines, LineFlags, LineId, LineSpec, LineSpecs, SafetyLines,
    spawn_line_supervisor,
};
pub use map::{MapError, RegisterMap};

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use regs::*;

use super::{AxisInputs, Backend, BackendError, DriveCommand, HardwareFault, Reading};

#[derive(Debug, Clone, PartialEq)]
pub struct MmapConfig {
    pub device: PathBuf,
    /// Physical address, for /dev/mem.
    pub address: Option<u64>,
    pub counts_per_rev: u32,
    pub watchdog_timeout_us: u32,
    pub drive_frequency_hz: u32,
}

pub struct MmapBackend {
    /// The mapping; each access borrows a `Registers` view of it (a pointer
    /// copy), so no view can outlive it.
    map: RegisterMap,
    counts_per_rev: u32,
    /// Last raw count and the unwrapped position it stands for.
    last_raw: Option<u32>,
    position_counts: i64,
    kick: u32,
    control: u32,
    /// Set by the GPIO supervisor when the fault / e-stop line is asserted.
    external_fault: Option<Arc<AtomicBool>>,
    /// Read by the GPIO supervisor to drive the enable line.
    drive_wanted: Option<Arc<AtomicBool>>,
    /// The block is 1.1 or later: it has INDEX_COUNT, INDEX_EVENTS, INPUTS.
    reference_inputs: bool,
    version_minor: u32,
    /// INDEX_EVENTS when the block was opened (events are counted from there)
    /// and at the last read.
    index_events_at_open: u32,
    last_index_events: u32,
    /// The index part of the last reading, kept until a new pulse.
    inputs: AxisInputs,
    /// Switch levels from GPIO lines, INPUTS bits, kept by the supervisor.
    gpio_switches: Option<Arc<AtomicU32>>,
}

impl MmapBackend {
    /// Maps the block, checks it, and puts it in a known state: drive off,
    /// phase 0, stale latched faults cleared, the watchdog's timeout set. The
    /// watchdog is armed by the first tick's write, with the first kick, so
    /// the time from here to the loop's first tick cannot trip it.
    pub fn open(config: &MmapConfig) -> Result<MmapBackend, MapError> {
        let map = RegisterMap::open(&config.device, config.address)?;
        let registers = map.registers();
        registers.write(PHASE_COMMAND, phase_to_register(0.0));
        registers.write(DRIVE_FREQUENCY_HZ, config.drive_frequency_hz);
        registers.write(WATCHDOG_TIMEOUT_US, config.watchdog_timeout_us);
        registers.write(CONTROL, CONTROL_FAULT_CLEAR);
        let version_minor = map.version_minor();
        let reference_inputs = version_minor >= MINOR_REFERENCE_INPUTS;
        // On 1.0 the offset is reserved: never read.
        let index_events_at_open = if reference_inputs {
            registers.read(INDEX_EVENTS)
        } else {
            0
        };
        Ok(MmapBackend {
            map,
            counts_per_rev: config.counts_per_rev,
            last_raw: None,
            position_counts: 0,
            kick: 0,
            control: 0,
            external_fault: None,
            drive_wanted: None,
            reference_inputs,
            version_minor,
            index_events_at_open,
            last_index_events: index_events_at_open,
            inputs: AxisInputs::default(),
            gpio_switches: None,
        })
    }

    /// Connects the switch levels the GPIO supervisor reads (INPUTS bits),
    /// ORed into every reading's switches, on a 1.0 block too.
    pub fn with_gpio_switches(mut self, switches: Arc<AtomicU32>) -> MmapBackend {
        self.gpio_switches = Some(switches);
        self
    }

    /// The block's register map minor version (major 1).
    pub fn version_minor(&self) -> u32 {
        self.version_minor
    }

    /// Connects the GPIO supervisor's flags (fault in, drive wanted out).
    pub fn with_safety_lines(
        mut self,
        external_fault: Arc<AtomicBool>,
        drive_wanted: Arc<AtomicBool>,
    ) -> MmapBackend {
        self.external_fault = Some(external_fault);
        self.drive_wanted = Some(drive_wanted);
        self
    }

    pub fn device(&self) -> &std::path::Path {
        self.map.device()
    }

    /// The position a new raw count stands for: the first read is taken as
    /// a signed 32-bit count, later ones move by the wrapping difference.
    fn unwrap(&mut self, raw: u32) -> i64 {
        self.position_counts = match self.last_raw {
            None => i64::from(raw as i32),
            Some(last) => self.position_counts + i64::from(raw.wrapping_sub(last) as i32),
        };
        self.last_raw = Some(raw);
        self.position_counts
    }
}

impl Backend for MmapBackend {
    fn name(&self) -> &'static str {
        "mmap"
    }

    fn counts_per_rev(&self) -> u32 {
        self.counts_per_rev
    }

    /// The block is 1.1: an index latch and switch inputs (GPIO switch
    /// lines alone give no index, so they do not count).
    fn has_reference_inputs(&self) -> bool {
        self.reference_inputs
    }

    fn read(&mut self, _elapsed_periods: u32) -> Result<Reading, BackendError> {
        let status = self.map.registers().read(STATUS);
        if status & STATUS_WATCHDOG_TRIPPED != 0 {
            return Err(BackendError::Hardware(HardwareFault::Watchdog));
        }
        if status & STATUS_ENCODER_FAULT != 0 {
            return Err(BackendError::Hardware(HardwareFault::Encoder));
        }
        if status & STATUS_DRIVE_FAULT != 0 {
            return Err(BackendError::Hardware(HardwareFault::Drive));
        }
        if self
            .external_fault
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
        {
            return Err(BackendError::Hardware(HardwareFault::EmergencyStop));
        }
        let raw = self.map.registers().read(ENCODER_COUNT);
        let position_counts = self.unwrap(raw);
        let mut switch_bits = 0;
        if self.reference_inputs {
            let registers = self.map.registers();
            // EVENTS before COUNT: the core writes COUNT first, so a changed
            // event count comes with its own latch or a newer one, never an
            // older one.
            let events = registers.read(INDEX_EVENTS);
            let index_raw = registers.read(INDEX_COUNT);
            switch_bits = registers.read(INPUTS);
            if events != self.last_index_events {
                self.last_index_events = events;
                self.inputs.index_events = events.wrapping_sub(self.index_events_at_open);
                self.inputs.index_position_counts =
                    position_counts + i64::from(index_raw.wrapping_sub(raw) as i32);
            }
        }
        if let Some(gpio) = &self.gpio_switches {
            switch_bits |= gpio.load(Ordering::Relaxed);
        }
        self.inputs.switches = register_to_switches(switch_bits);
        Ok(Reading {
            position_counts,
            inputs: self.inputs,
        })
    }

    fn write(&mut self, command: DriveCommand) -> Result<(), BackendError> {
        let phase = if command.enabled {
            command.phase_deg
        } else {
            0.0
        };
        let registers = self.map.registers();
        registers.write(PHASE_COMMAND, phase_to_register(phase));
        // Kick first: when this write arms the watchdog, it starts from a fresh kick.
        self.kick = self.kick.wrapping_add(1);
        registers.write(WATCHDOG_KICK, self.kick);
        let control = CONTROL_WATCHDOG_ENABLE
            | if command.enabled {
                CONTROL_DRIVE_ENABLE
            } else {
                0
            };
        if control != self.control {
            registers.write(CONTROL, control);
            self.control = control;
        }
        if let Some(wanted) = &self.drive_wanted {
            wanted.store(command.enabled, Ordering::Relaxed);
        }
        Ok(())
    }
}

impl Drop for MmapBackend {
    /// Leaves the block with the drive off and the watchdog disarmed.
    fn drop(&mut self) {
        let registers = self.map.registers();
        registers.write(PHASE_COMMAND, phase_to_register(0.0));
        registers.write(CONTROL, 0);
        if let Some(wanted) = &self.drive_wanted {
            wanted.store(false, Ordering::Relaxed);
        }
    }
}

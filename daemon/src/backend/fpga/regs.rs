//! The register block of the FPGA encoder/drive core (docs/fpga-registers.md):
//! one 4 KiB page of 32-bit little-endian registers, accessed only with
//! aligned 32-bit volatile loads and stores. Shared by the mmap backend and
//! the emulator, so both read the same map.

use std::marker::PhantomData;

use crate::backend::Switches;

/// Size of the register page.
pub const BLOCK_BYTES: usize = 4096;

/// `ID`, read-only: "USM1" in ASCII, little-endian.
pub const ID: usize = 0x000;
/// `VERSION`, read-only: major << 16 | minor.
pub const VERSION: usize = 0x004;
/// `CONTROL`, read-write: the `CONTROL_*` bits.
pub const CONTROL: usize = 0x008;
/// `STATUS`, read-only: the `STATUS_*` bits.
pub const STATUS: usize = 0x00C;
/// `ENCODER_COUNT`, read-only: ×4 quadrature count, free-running, wraps at 2³².
pub const ENCODER_COUNT: usize = 0x010;
/// `PHASE_COMMAND`, read-write: phase difference, signed Q16.16 degrees, limited to ±90°.
pub const PHASE_COMMAND: usize = 0x014;
/// `DRIVE_FREQUENCY_HZ`, read-write: the two phases' frequency.
pub const DRIVE_FREQUENCY_HZ: usize = 0x018;
/// `WATCHDOG_TIMEOUT_US`, read-write.
pub const WATCHDOG_TIMEOUT_US: usize = 0x01C;
/// `WATCHDOG_KICK`, read-write: writing a value different from the last restarts the watchdog.
pub const WATCHDOG_KICK: usize = 0x020;
/// `INDEX_COUNT`, read-only, since 1.1: the raw ENCODER_COUNT latched at the last index pulse.
pub const INDEX_COUNT: usize = 0x024;
/// `INDEX_EVENTS`, read-only, since 1.1: index pulses seen, wraps at 2³².
/// The core writes INDEX_COUNT before it.
pub const INDEX_EVENTS: usize = 0x028;
/// `INPUTS`, read-only, since 1.1: the `INPUTS_*` switch levels, 1 = pressed.
pub const INPUTS: usize = 0x02C;

pub const ID_VALUE: u32 = u32::from_le_bytes(*b"USM1");
pub const VERSION_MAJOR: u32 = 1;
/// The map this usmd writes (the emulator) and reads in full; usmd also
/// drives any other minor of major 1, reading only what 1.0 had below 1.1.
pub const VERSION_MINOR: u32 = 1;
pub const VERSION_VALUE: u32 = version_value(VERSION_MAJOR, VERSION_MINOR);
/// The first minor with INDEX_COUNT, INDEX_EVENTS and INPUTS.
pub const MINOR_REFERENCE_INPUTS: u32 = 1;

/// The VERSION register for a major and minor.
pub const fn version_value(major: u32, minor: u32) -> u32 {
    (major << 16) | (minor & 0xFFFF)
}

pub const CONTROL_DRIVE_ENABLE: u32 = 1 << 0;
pub const CONTROL_WATCHDOG_ENABLE: u32 = 1 << 1;
/// Write 1 to clear the latched faults; the core clears the bit itself.
pub const CONTROL_FAULT_CLEAR: u32 = 1 << 2;

/// The two phases are being driven (drive enabled, no fault latched).
pub const STATUS_DRIVE_ACTIVE: u32 = 1 << 0;
/// Latched: the quadrature decoder saw an illegal transition or lost a channel.
pub const STATUS_ENCODER_FAULT: u32 = 1 << 1;
/// Latched: the watchdog was not kicked in time; the core turned the drive off.
pub const STATUS_WATCHDOG_TRIPPED: u32 = 1 << 2;
/// Latched: any other fault of the power stage (over-current, over-temperature).
pub const STATUS_DRIVE_FAULT: u32 = 1 << 3;
pub const STATUS_LATCHED: u32 = STATUS_ENCODER_FAULT | STATUS_WATCHDOG_TRIPPED | STATUS_DRIVE_FAULT;

/// The negative limit switch is pressed.
pub const INPUTS_LIMIT_NEGATIVE: u32 = 1 << 0;
/// The positive limit switch is pressed.
pub const INPUTS_LIMIT_POSITIVE: u32 = 1 << 1;
/// The home switch is pressed.
pub const INPUTS_HOME: u32 = 1 << 2;

/// Switch levels → INPUTS bits.
pub fn switches_to_register(switches: Switches) -> u32 {
    (if switches.limit_negative {
        INPUTS_LIMIT_NEGATIVE
    } else {
        0
    }) | (if switches.limit_positive {
        INPUTS_LIMIT_POSITIVE
    } else {
        0
    }) | (if switches.home { INPUTS_HOME } else { 0 })
}

/// INPUTS bits → switch levels (other bits ignored).
pub fn register_to_switches(value: u32) -> Switches {
    Switches {
        limit_negative: value & INPUTS_LIMIT_NEGATIVE != 0,
        limit_positive: value & INPUTS_LIMIT_POSITIVE != 0,
        home: value & INPUTS_HOME != 0,
    }
}

/// The paper's 51.5 kHz.
pub const DEFAULT_DRIVE_FREQUENCY_HZ: u32 = 51_500;
/// 10 ms: about ten control periods.
pub const DEFAULT_WATCHDOG_TIMEOUT_US: u32 = 10_000;

const Q16: f64 = 65_536.0;

/// Degrees → the PHASE_COMMAND register (limited to ±90°, NaN → 0).
pub fn phase_to_register(phase_deg: f64) -> u32 {
    let limited = if phase_deg.is_finite() {
        phase_deg.clamp(-90.0, 90.0)
    } else {
        0.0
    };
    ((limited * Q16).round() as i32) as u32
}

/// The PHASE_COMMAND register → degrees.
pub fn register_to_phase(value: u32) -> f64 {
    f64::from(value as i32) / Q16
}

/// A view of a mapped register page, borrowed from what owns the memory
/// (a [`RegisterMap`](super::RegisterMap)) for `'map`: the borrow checker
/// keeps the mapping alive for as long as the view can be used. Copying it
/// is copying a pointer, so owners build one per access.
#[derive(Debug, Clone, Copy)]
pub struct Registers<'map> {
    base: *mut u32,
    _memory: PhantomData<&'map [u32]>,
}

// The pointer is only used for aligned 32-bit volatile accesses, which the
// bus performs whole; the view can go wherever its borrow may.
unsafe impl Send for Registers<'_> {}

impl<'map> Registers<'map> {
    /// # Safety
    /// `base` must point to at least [`BLOCK_BYTES`] of readable and writable
    /// memory, 4-byte aligned, that stays mapped for all of `'map`.
    pub unsafe fn new(base: *mut u8) -> Registers<'map> {
        Registers {
            base: base.cast(),
            _memory: PhantomData,
        }
    }

    pub fn read(&self, offset: usize) -> u32 {
        debug_assert!(offset.is_multiple_of(4) && offset < BLOCK_BYTES);
        // SAFETY: in the page (the offsets above), aligned, per `new`'s contract.
        u32::from_le(unsafe { self.base.add(offset / 4).read_volatile() })
    }

    pub fn write(&self, offset: usize, value: u32) {
        debug_assert!(offset.is_multiple_of(4) && offset < BLOCK_BYTES);
        // SAFETY: as in `read`.
        unsafe { self.base.add(offset / 4).write_volatile(value.to_le()) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_fixed_point_round_trips_and_limits() {
        for phase in [0.0, 1.5, -36.25, 89.999, -90.0] {
            assert!((register_to_phase(phase_to_register(phase)) - phase).abs() < 1.0 / Q16);
        }
        assert_eq!(register_to_phase(phase_to_register(120.0)), 90.0);
        assert_eq!(register_to_phase(phase_to_register(f64::NAN)), 0.0);
        assert_eq!(phase_to_register(-1.0), 0xFFFF_0000);
    }

    #[test]
    fn inputs_bits_round_trip() {
        for bits in 0..8 {
            assert_eq!(switches_to_register(register_to_switches(bits)), bits);
        }
        let home = register_to_switches(INPUTS_HOME | 0xF0);
        assert!(home.home && !home.limit_negative && !home.limit_positive);
        assert_eq!(VERSION_VALUE, 0x0001_0001);
    }

    #[test]
    fn id_spells_usm1() {
        assert_eq!(&ID_VALUE.to_le_bytes(), b"USM1");
    }
}

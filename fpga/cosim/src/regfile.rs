//! The register file usmd maps (`usmd --backend mmap --device FILE`): one
//! 4 KiB page of 32-bit little-endian registers, laid out as
//! docs/fpga-registers.md says, the same file `usm-fpga-emu` makes. Here it
//! is shared memory between usmd and the bridge; the values come from the
//! RTL.

use std::fs::OpenOptions;
use std::path::{Path, PathBuf};
use std::ptr::NonNull;
use std::sync::atomic::{AtomicU32, Ordering};

pub const BLOCK_BYTES: usize = 4096;

pub const ID: u32 = 0x000;
pub const VERSION: u32 = 0x004;
pub const CONTROL: u32 = 0x008;
pub const STATUS: u32 = 0x00C;
pub const ENCODER_COUNT: u32 = 0x010;
pub const PHASE_COMMAND: u32 = 0x014;
pub const DRIVE_FREQUENCY_HZ: u32 = 0x018;
pub const WATCHDOG_TIMEOUT_US: u32 = 0x01C;
pub const WATCHDOG_KICK: u32 = 0x020;
pub const INDEX_COUNT: u32 = 0x024;
pub const INDEX_EVENTS: u32 = 0x028;
pub const INPUTS: u32 = 0x02C;

pub const ID_VALUE: u32 = u32::from_le_bytes(*b"USM1");

pub const CONTROL_WATCHDOG_ENABLE: u32 = 1 << 1;
pub const CONTROL_FAULT_CLEAR: u32 = 1 << 2;
pub const STATUS_ENCODER_FAULT: u32 = 1 << 1;
pub const STATUS_WATCHDOG_TRIPPED: u32 = 1 << 2;
pub const STATUS_DRIVE_FAULT: u32 = 1 << 3;

/// The registers usmd writes, in the order the bridge forwards a change:
/// usmd's own order (docs/fpga-registers.md: PHASE_COMMAND, then the kick,
/// then CONTROL, so an arming write starts from a fresh kick).
pub const WRITABLE: [u32; 5] = [
    PHASE_COMMAND,
    DRIVE_FREQUENCY_HZ,
    WATCHDOG_TIMEOUT_US,
    WATCHDOG_KICK,
    CONTROL,
];

/// The registers the core writes. INDEX_EVENTS is read from the RTL before
/// INDEX_COUNT, and INDEX_COUNT is stored in the file before INDEX_EVENTS:
/// the map's order rule, so a reader that sees a new event count sees its
/// latch or a newer one.
pub const READ_ORDER: [u32; 5] = [STATUS, ENCODER_COUNT, INDEX_EVENTS, INDEX_COUNT, INPUTS];
pub const STORE_ORDER: [u32; 5] = [INDEX_COUNT, INDEX_EVENTS, INPUTS, ENCODER_COUNT, STATUS];

#[derive(Debug)]
pub struct RegisterFile {
    base: NonNull<libc::c_void>,
    path: PathBuf,
    _file: std::fs::File,
}

impl RegisterFile {
    /// Creates (or truncates) `path` as one zeroed page and maps it shared.
    /// Nothing is a valid block until [`store`](Self::store) writes ID.
    pub fn create(path: &Path) -> Result<RegisterFile, String> {
        let shown = path.display();
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(true)
            .open(path)
            .map_err(|e| format!("cannot create the register file {shown}: {e}"))?;
        file.set_len(BLOCK_BYTES as u64)
            .map_err(|e| format!("cannot size the register file {shown}: {e}"))?;
        // SAFETY: a fresh shared mapping of a file of BLOCK_BYTES; unmapped in Drop.
        let base = unsafe {
            libc::mmap(
                std::ptr::null_mut(),
                BLOCK_BYTES,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_SHARED,
                std::os::fd::AsRawFd::as_raw_fd(&file),
                0,
            )
        };
        if base == libc::MAP_FAILED {
            return Err(format!(
                "cannot map the register file {shown}: {}",
                std::io::Error::last_os_error()
            ));
        }
        let base = NonNull::new(base).ok_or_else(|| format!("mmap of {shown} returned null"))?;
        Ok(RegisterFile {
            base,
            path: path.to_path_buf(),
            _file: file,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    fn word(&self, offset: u32) -> &AtomicU32 {
        assert!(offset.is_multiple_of(4) && (offset as usize) < BLOCK_BYTES);
        // SAFETY: in the page, 4-byte aligned (the page is), mapped for as
        // long as self; another process writes it only with aligned 32-bit
        // stores, which is what an AtomicU32 is.
        unsafe {
            &*(self
                .base
                .as_ptr()
                .cast::<AtomicU32>()
                .add(offset as usize / 4))
        }
    }

    pub fn load(&self, offset: u32) -> u32 {
        u32::from_le(self.word(offset).load(Ordering::SeqCst))
    }

    pub fn store(&self, offset: u32, value: u32) {
        self.word(offset).store(value.to_le(), Ordering::SeqCst);
    }

    /// Replaces `current` with `new` only if usmd has not written since it
    /// was read: how FAULT_CLEAR is cleared without losing a usmd write
    /// (the emulator's read-and-write-back can, docs/fpga-core.md).
    pub fn replace(&self, offset: u32, current: u32, new: u32) -> bool {
        self.word(offset)
            .compare_exchange(
                current.to_le(),
                new.to_le(),
                Ordering::SeqCst,
                Ordering::SeqCst,
            )
            .is_ok()
    }
}

impl Drop for RegisterFile {
    fn drop(&mut self) {
        // SAFETY: the mapping made in `create`, unmapped once.
        unsafe {
            libc::munmap(self.base.as_ptr(), BLOCK_BYTES);
        }
    }
}

//! Opens and maps the register block: a UIO device (`/dev/uioN`, its size
//! from sysfs), `/dev/mem` at a physical address, or any file of at least
//! one page (how the emulator is reached). Refuses, naming the device, what
//! it cannot use: a missing path, no permission, a block too small, an ID or
//! a version it does not drive.

use std::fs::{File, OpenOptions};
use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};
use std::ptr::NonNull;

use nix::sys::mman::{MapFlags, ProtFlags, mmap, munmap};
use thiserror::Error;

use super::regs::{BLOCK_BYTES, ID, ID_VALUE, Registers, VERSION, VERSION_MAJOR};

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum MapError {
    #[error("FPGA device {0} does not exist")]
    NotFound(String),
    #[error(
        "no permission to open FPGA device {0} for reading and writing: run usmd as a user allowed to (e.g. in the group that owns it)"
    )]
    PermissionDenied(String),
    #[error("cannot open FPGA device {device}: {cause}")]
    Open { device: String, cause: String },
    #[error("FPGA device {device} is {size} bytes; the register block needs {BLOCK_BYTES}")]
    TooSmall { device: String, size: u64 },
    #[error(
        "FPGA device {0} is /dev/mem: give the block's physical address with --address 0x… (page-aligned)"
    )]
    NeedsAddress(String),
    #[error("--address {address:#x} for {device} is not accepted: it must be a multiple of 4096")]
    BadAddress { device: String, address: u64 },
    #[error("cannot map FPGA device {device}: {cause}")]
    Map { device: String, cause: String },
    #[error("FPGA device {device} is not a usm encoder/drive block: ID reads {found:#010x} ({text:?}), expected {expected:#010x} (\"USM1\")", expected = ID_VALUE)]
    WrongId {
        device: String,
        found: u32,
        text: String,
    },
    #[error(
        "FPGA device {device} has register map version {major}.{minor}; this usmd drives version {VERSION_MAJOR}.x"
    )]
    WrongVersion {
        device: String,
        major: u32,
        minor: u32,
    },
}

/// A mapped register page; unmapped on drop.
pub struct RegisterMap {
    base: NonNull<core::ffi::c_void>,
    length: usize,
    device: PathBuf,
    _file: File,
}

// The mapping is plain shared memory; the loop thread may own it.
unsafe impl Send for RegisterMap {}

impl RegisterMap {
    /// Opens `device` (with `address` for /dev/mem) and checks ID and version.
    pub fn open(device: &Path, address: Option<u64>) -> Result<RegisterMap, MapError> {
        let shown = device.display().to_string();
        // What the address must be is known before the device is touched.
        let is_dev_mem = device == Path::new("/dev/mem");
        let offset = match (is_dev_mem, address) {
            (true, None) => return Err(MapError::NeedsAddress(shown)),
            (_, Some(address)) if address % BLOCK_BYTES as u64 != 0 => {
                return Err(MapError::BadAddress {
                    device: shown,
                    address,
                });
            }
            (_, Some(address)) => address,
            (false, None) => 0,
        };
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .open(device)
            .map_err(|error| match error.kind() {
                std::io::ErrorKind::NotFound => MapError::NotFound(shown.clone()),
                std::io::ErrorKind::PermissionDenied => MapError::PermissionDenied(shown.clone()),
                _ => MapError::Open {
                    device: shown.clone(),
                    cause: error.to_string(),
                },
            })?;
        let size = available_size(device, &file).map_err(|cause| MapError::Open {
            device: shown.clone(),
            cause,
        })?;
        if let Some(size) = size
            && size < BLOCK_BYTES as u64
        {
            return Err(MapError::TooSmall {
                device: shown,
                size,
            });
        }
        let map = RegisterMap::map_page(file, offset, device)?;
        map.check_identity()?;
        Ok(map)
    }

    /// Maps the one page of the block at `offset` of `file`, shared.
    fn map_page(file: File, offset: u64, device: &Path) -> Result<RegisterMap, MapError> {
        let shown = device.display().to_string();
        let length = NonZeroUsize::new(BLOCK_BYTES).ok_or_else(|| MapError::TooSmall {
            device: shown.clone(),
            size: 0,
        })?;
        // SAFETY: a fresh shared mapping of the file; nothing else in this
        // process aliases it, and it is unmapped only in Drop.
        let base = unsafe {
            mmap(
                None,
                length,
                ProtFlags::PROT_READ | ProtFlags::PROT_WRITE,
                MapFlags::MAP_SHARED,
                &file,
                offset as nix::libc::off_t,
            )
        }
        .map_err(|errno| MapError::Map {
            device: shown,
            cause: errno.to_string(),
        })?;
        Ok(RegisterMap {
            base,
            length: BLOCK_BYTES,
            device: device.to_path_buf(),
            _file: file,
        })
    }

    /// Creates (or truncates) a one-page register file with the ID, version
    /// and reset values a fresh core has: how the emulator makes its device.
    pub fn create_file(path: &Path) -> Result<RegisterMap, MapError> {
        RegisterMap::create_file_version(path, super::regs::VERSION_VALUE)
    }

    /// [`create_file`](Self::create_file) with another VERSION (the
    /// emulator's `--register-version 1.0` plays an older core).
    pub fn create_file_version(path: &Path, version: u32) -> Result<RegisterMap, MapError> {
        let shown = path.display().to_string();
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(true)
            .open(path)
            .map_err(|error| MapError::Open {
                device: shown.clone(),
                cause: error.to_string(),
            })?;
        file.set_len(BLOCK_BYTES as u64)
            .map_err(|error| MapError::Open {
                device: shown.clone(),
                cause: error.to_string(),
            })?;
        // Mapped without the identity check, which a blank file would fail.
        let map = RegisterMap::map_page(file, 0, path)?;
        let registers = map.registers();
        registers.write(super::regs::VERSION, version);
        registers.write(
            super::regs::DRIVE_FREQUENCY_HZ,
            super::regs::DEFAULT_DRIVE_FREQUENCY_HZ,
        );
        registers.write(
            super::regs::WATCHDOG_TIMEOUT_US,
            super::regs::DEFAULT_WATCHDOG_TIMEOUT_US,
        );
        // The ID last: a reader that sees it sees a complete block.
        registers.write(ID, ID_VALUE);
        Ok(map)
    }

    /// Volatile access to the page, for as long as the map is borrowed. The
    /// view is a pointer copy: keep the map and ask for one per access.
    ///
    /// ```no_run
    /// use usmd::backend::fpga::RegisterMap;
    /// use usmd::backend::fpga::regs::ID;
    ///
    /// let map = RegisterMap::create_file("/tmp/example.regs".as_ref()).unwrap();
    /// let id = map.registers().read(ID);
    /// # let _ = id;
    /// ```
    ///
    /// The view cannot outlive the mapping: reading after the map is dropped
    /// (unmapped) does not compile.
    ///
    /// ```compile_fail,E0505
    /// use usmd::backend::fpga::RegisterMap;
    /// use usmd::backend::fpga::regs::ID;
    ///
    /// let map = RegisterMap::create_file("/tmp/example.regs".as_ref()).unwrap();
    /// let registers = map.registers();
    /// drop(map);
    /// let _ = registers.read(ID);
    /// ```
    pub fn registers(&self) -> Registers<'_> {
        // SAFETY: the mapping is BLOCK_BYTES long and page-aligned, and it is
        // unmapped only when self drops, which the borrow in '_ rules out
        // while the view lives.
        unsafe { Registers::new(self.base.as_ptr().cast()) }
    }

    pub fn device(&self) -> &Path {
        &self.device
    }

    /// The block's minor version (its major was checked at open).
    pub fn version_minor(&self) -> u32 {
        self.registers().read(VERSION) & 0xFFFF
    }

    fn check_identity(&self) -> Result<(), MapError> {
        let registers = self.registers();
        let id = registers.read(ID);
        let device = self.device.display().to_string();
        if id != ID_VALUE {
            let text = String::from_utf8_lossy(&id.to_le_bytes()).into_owned();
            return Err(MapError::WrongId {
                device,
                found: id,
                text,
            });
        }
        let version = registers.read(VERSION);
        let (major, minor) = (version >> 16, version & 0xFFFF);
        if major != VERSION_MAJOR {
            return Err(MapError::WrongVersion {
                device,
                major,
                minor,
            });
        }
        Ok(())
    }
}

impl Drop for RegisterMap {
    fn drop(&mut self) {
        // SAFETY: the mapping made in `open`, unmapped once.
        let _ = unsafe { munmap(self.base, self.length) };
    }
}

/// The bytes the device offers: a regular file's length, a UIO map's size
/// from sysfs; None when it cannot be known (/dev/mem).
fn available_size(device: &Path, file: &File) -> Result<Option<u64>, String> {
    let metadata = file.metadata().map_err(|e| e.to_string())?;
    if metadata.is_file() {
        return Ok(Some(metadata.len()));
    }
    let name = device
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or_default();
    if let Some(number) = name.strip_prefix("uio") {
        let size_path = format!("/sys/class/uio/uio{number}/maps/map0/size");
        let text = std::fs::read_to_string(&size_path).map_err(|e| format!("{size_path}: {e}"))?;
        let size = u64::from_str_radix(text.trim().trim_start_matches("0x"), 16)
            .map_err(|_| format!("{size_path}: '{}' is not a size", text.trim()))?;
        return Ok(Some(size));
    }
    Ok(None)
}

//! The one interface between the loop and a motor: read the encoder, write
//! the drive. The simulated motor and the memory-mapped FPGA block
//! implement it, and the loop never knows which.

pub mod fpga;
mod sim;

pub use fpga::{MmapBackend, MmapConfig};
pub use sim::SimBackend;
/// Defined with the controller, below both it and the backends.
pub use usm_control::DriveCommand;
pub use usm_control::{AxisInputs, Switches};

use thiserror::Error;

/// One encoder reading.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reading {
    /// Unwrapped position, encoder counts.
    pub position_counts: i64,
    /// The index latch and the switches, read in the same tick.
    pub inputs: AxisInputs,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum BackendError {
    #[error("encoder read failed: {0}")]
    Read(&'static str),
    #[error("drive write failed: {0}")]
    Write(&'static str),
    #[error("{0}")]
    Hardware(HardwareFault),
}

/// Faults the hardware reports (latched in the FPGA, or a GPIO line).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
pub enum HardwareFault {
    #[error("the hardware watchdog tripped (the loop stopped kicking it) and turned the drive off")]
    Watchdog,
    #[error("the encoder interface reported a fault")]
    Encoder,
    #[error("the power stage reported a fault")]
    Drive,
    #[error("the fault / emergency-stop line is asserted")]
    EmergencyStop,
}

impl BackendError {
    /// The code the loop publishes for this error.
    pub fn fault_code(&self) -> usm_shm_schema::FaultCode {
        use usm_shm_schema::FaultCode;
        match self {
            BackendError::Read(_) | BackendError::Write(_) => FaultCode::Backend,
            BackendError::Hardware(HardwareFault::Watchdog) => FaultCode::Watchdog,
            BackendError::Hardware(HardwareFault::Encoder) => FaultCode::Encoder,
            BackendError::Hardware(HardwareFault::Drive) => FaultCode::Drive,
            BackendError::Hardware(HardwareFault::EmergencyStop) => FaultCode::EmergencyStop,
        }
    }
}

pub trait Backend {
    /// Short name for logs and the state header ("sim", "mmap").
    fn name(&self) -> &'static str;

    /// Encoder counts per revolution.
    fn counts_per_rev(&self) -> u32;

    /// Whether the backend has an index latch and switch inputs to home
    /// with (a register block 1.0 has neither).
    fn has_reference_inputs(&self) -> bool {
        false
    }

    /// Reads the encoder at the start of a tick. `elapsed_periods` control
    /// periods have passed since the previous read (1 unless deadlines were
    /// missed): real hardware moved on its own meanwhile and ignores it; a
    /// simulated motor integrates over exactly that time.
    fn read(&mut self, elapsed_periods: u32) -> Result<Reading, BackendError>;

    /// Applies the drive command until the next write.
    fn write(&mut self, command: DriveCommand) -> Result<(), BackendError>;
}

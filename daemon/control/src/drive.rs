//! What the drive is told on one tick: the type below both the controller
//! side (the simulated motor integrates it) and the backends (which write it).

/// One tick's drive command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveCommand {
    pub enabled: bool,
    /// Phase difference between the two drive phases, degrees.
    pub phase_deg: f64,
}

impl DriveCommand {
    pub const OFF: DriveCommand = DriveCommand {
        enabled: false,
        phase_deg: 0.0,
    };
}

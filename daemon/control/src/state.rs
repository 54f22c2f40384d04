//! The self-tuning controller's whole internal state, as plain data: saved
//! once a second so that a recording can be re-executed from it bit for bit.
//! The daemon converts it to the published `ControllerSnapshot` at its edge.

use crate::config::LiveSettings;
pub use crate::lag::LagState;
use crate::orders::{MAX_D, MAX_M, MAX_N};
use crate::rls::THETA_CAPACITY;
pub use crate::short_move::ShortMoveState;

/// Entries of the controller's input histories.
pub const HISTORY_LEN: usize = MAX_D + MAX_M + 1;

/// The dead-zone learner's state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DeadZoneState {
    /// φ̂ towards positive and towards negative, degrees.
    pub positive_deg: f64,
    pub negative_deg: f64,
    pub last_position: Option<f64>,
    pub last_error_sign: f64,
    pub ticks_without_motion: u32,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerState {
    pub theta: [f64; THETA_CAPACITY],
    /// P, column-major: `covariance[col][row]`; zero past θ's length.
    pub covariance: [[f64; THETA_CAPACITY]; THETA_CAPACITY],
    /// y(k), y(k−1), … as the next tick will see them.
    pub y_past: [f64; HISTORY_LEN],
    /// u0(k), u0(k−1), … as remembered.
    pub u0_past: [f64; HISTORY_LEN],
    pub estimator_resets: u64,
    pub covariance_resets: u64,
    pub ticks_at_rest: u32,
    /// The first measurement has filled the histories.
    pub primed: bool,
    pub dead_zone: DeadZoneState,
    /// The lag estimator's (for braking on a held reference).
    pub lag: LagState,
    /// The short move's planner's.
    pub short_move: ShortMoveState,
    /// w(k+d), w(k+d−1), … as fed to the law: the course its feed-forward reads.
    pub reference_past: [f64; REFERENCE_PAST_LEN],
    /// The gains and law in force (they change with `usmctl set`).
    pub live: LiveSettings,
}

/// Entries of the reference's course a controller state keeps.
pub const REFERENCE_PAST_LEN: usize = MAX_N + 1;

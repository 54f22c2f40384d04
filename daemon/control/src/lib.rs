//! The paper's self-tuning position controller as pure code: RLS
//! identification of A(q⁻¹)y = q⁻ᵈB(q⁻¹)u0, the Diophantine split, the
//! eq. (3) law and the dead-zone gain, beside the fixed-gain laws it is
//! compared with and falls back to, and the simulated motor. No I/O, no
//! clock, no allocation after construction: the real-time loop and the
//! offline simulator drive it alike, and this crate cannot name an I/O crate.

mod axis_inputs;
mod brake;
mod config;
mod controller;
mod course;
mod dead_zone;
mod diophantine;
mod drive;
mod fallback;
mod lag;
mod law;
pub mod motion;
pub mod motor;
mod orders;
mod pid;
mod position_controller;
mod rls;
mod short_move;
mod state;
mod trend;

pub use axis_inputs::{AxisInputs, Switches};
pub use config::{ControllerConfig, ControllerConfigError, LiveSettings, U0History};
pub use controller::SelfTuningController;
pub use dead_zone::DeadZoneLearner;
pub use diophantine::{Diophantine, multiply};
pub use drive::DriveCommand;
pub use fallback::FixedGainLaw;
pub use law::{Law, LawInputs, control_input};
pub use orders::{MAX_D, MAX_M, MAX_N, ModelOrders, ModelOrdersError};
pub use pid::{PidConfig, PidConfigError, PidController};
pub use position_controller::{
    ActiveLaw, Along, ControlOutput, Health, PositionController, Telemetry,
};
pub use rls::{Rls, RlsConfig, RlsUpdate, THETA_CAPACITY, Vector};
pub use short_move::GRID_WORDS;
pub use state::{
    ControllerState, DeadZoneState, HISTORY_LEN, LagState, REFERENCE_PAST_LEN, ShortMoveState,
};
pub use trend::ReferenceTrend;

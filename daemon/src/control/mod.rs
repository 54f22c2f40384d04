//! The paper's self-tuning position controller as pure code: RLS
//! identification of A(q⁻¹)y = q⁻ᵈB(q⁻¹)u0, the Diophantine split, the
//! eq. (3) law and the dead-zone gain. No I/O, no clock, no allocation after
//! construction: the real-time loop and the offline simulator drive it alike.

mod config;
mod controller;
mod dead_zone;
mod diophantine;
mod law;
mod orders;
mod pid;
mod position_controller;
mod rls;

pub use config::{ControllerConfig, ControllerConfigError, U0History};
pub use controller::{ControlOutput, SelfTuningController};
pub use dead_zone::DeadZoneLearner;
pub use diophantine::{Diophantine, multiply};
pub use law::{Law, LawInputs, control_input};
pub use orders::{MAX_D, MAX_M, MAX_N, ModelOrders, ModelOrdersError};
pub use pid::{PidConfig, PidConfigError, PidController};
pub use position_controller::{
    EstimatorBounds, LAW_CODE_FALLBACK, LAW_CODE_PID, PositionController,
};
pub use rls::{Rls, RlsConfig, RlsUpdate, Vector};

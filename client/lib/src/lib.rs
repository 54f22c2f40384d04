//! `usm-client`: what every client of `usmd` builds on (`usmctl`, the
//! Python package, bridges). It opens an instance's iceoryx2 services and
//! speaks the daemon's protocol; it links no daemon code, no real-time code,
//! no backend and no plotting.
//!
//! [`Axis`] is the handle a program holds; each operation has its own error
//! enum whose words say what went wrong and whose `source()` keeps the
//! typed cause. Nothing blocks without a timeout.
//!
//! ```no_run
//! use std::time::Duration;
//! use usm_client::{Axis, Position, WaitOptions};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let mut axis = Axis::open("default")?;
//! axis.enable()?;
//! let ticket = axis.move_to(Position::parse("36deg")?)?;
//! let settled = axis.wait_settled(ticket, &WaitOptions::default())?;
//! println!("at {} counts after {:.3} s", settled.sample.position_counts, settled.seconds);
//!
//! let state = axis.state()?;
//! println!("mode {:?}, error {} counts", state.mode(), state.error_counts);
//!
//! // Every sample, in order, with gaps counted.
//! let mut stream = axis.stream()?;
//! let mut batch = Vec::new();
//! stream.next_batch(&mut batch, Duration::from_millis(100))?;
//! println!("{} samples, {} missed", batch.len(), stream.missed());
//!
//! for event in axis.events(Duration::from_millis(200))? {
//!     println!("{}", event.describe());
//! }
//! let stats = axis.stats()?;
//! println!("{} ticks, {} overruns", stats.ticks, stats.overruns);
//! let (report, _pid) = axis.doctor()?;
//! println!("{}", report.to_text());
//! axis.disable()?;
//! # Ok(())
//! # }
//! ```
//!
//! `examples/move_and_watch.rs` is the same as a program:
//! `cargo run -p usm-client --example move_and_watch -- default 36deg`.

// `status --json` is one json! object with more keys than the default limit expands.
#![recursion_limit = "256"]

mod axis;
pub mod command_queue;
pub mod connection;
pub mod format;
mod homing;
pub mod json_command;
mod parameters;
#[cfg(feature = "remote")]
pub mod remote;
mod remote_error;
pub mod replay;
pub mod report;
mod stream;
mod trajectory;
mod wait;
pub mod wall_clock;

pub use axis::{
    Axis, CommandError, DoctorError, Interrupt, MoveError, MoveProfile, MoveTicket, OpenError,
    TransportError, Wave,
};
pub use connection::{
    ConnectError, Connection, ExchangeError, POLL_INTERVAL, ParametersError, RESPONSE_TIMEOUT,
};
pub use homing::HomeTicket;
pub use parameters::{Applied, SetError};
pub use remote_error::{RemoteError, ZenohCause, ZenohError};
pub use stream::StateStream;
pub use trajectory::{Point, PointsError, StreamError, StreamReport, parse_points};
pub use wait::{Settled, WaitError, WaitOptions};

pub use usm_shm_schema::{
    DoctorReport, FaultCode, HomingFailure, HomingMethod, HomingPhase, InstanceName, Mode,
    ModeEvent, MotionCode, Position, PositionUnit, Rate, RateKind, RejectReason, StateSample,
    StatsSample, WaveformCode,
};

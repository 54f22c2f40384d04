//! One module per subcommand.

pub mod completions;
pub mod disable;
pub mod doctor;
pub mod enable;
pub mod events;
pub mod foxglove;
pub mod get;
pub mod home;
pub mod list;
pub mod r#move;
pub mod plot;
pub mod record;
pub mod recover;
pub mod replay;
pub mod reset;
pub mod set;
pub mod setpoint;
pub mod stats;
pub mod status;
pub mod stop;
pub mod track;
pub mod watch;

use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result};
use usm_client::Axis;
use usm_client::remote::Remote;
use usm_shm_schema::InstanceName;

/// The subcommands that work through a gateway (`--connect`).
pub const REMOTE_COMMANDS: &str =
    "list, status, watch, events, stats, setpoint, move, stop, enable, disable, reset, record";

/// The axis a subcommand talks to: on this host, or through the gateways
/// of `--connect` (then no local shared memory is touched).
pub struct Target {
    pub instance: InstanceName,
    pub remote: Option<Remote>,
    /// `--host`: which host's instance, when several have one of that name.
    pub host: Option<String>,
}

impl Target {
    pub fn axis(&self) -> Result<Axis> {
        Ok(match &self.remote {
            None => Axis::open_instance(&self.instance)?,
            Some(remote) => Axis::open_remote(remote, self.host.as_deref(), &self.instance)?,
        })
    }
}

/// A flag that SIGINT or SIGTERM sets, for commands that run until stopped.
pub(crate) fn stop_flag() -> Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&stop))
            .context("cannot install signal handlers")?;
    }
    Ok(stop)
}

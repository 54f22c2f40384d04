//! Homing an axis: ask for it (`Axis::home`) and wait until the loop says
//! the axis is referenced, or why it is not.

use std::time::Duration;

use usm_shm_schema::{CommandRequest, HomingFailure, HomingMethod, HomingPhase, Rate};

use crate::axis::{Axis, CommandError};
use crate::format;
use crate::wait::{Settled, Verdict, WaitError};

/// A homing the daemon accepted: what [`Axis::wait_homed`] follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HomeTicket {
    pub command_id: u64,
    /// Homing attempts the daemon had finished before this one.
    pub attempts_before: u32,
}

impl Axis {
    /// Starts homing by `method` (None: `[homing] method`) searching at
    /// `velocity` (None: `[homing] search_velocity_deg_per_s`).
    pub fn home(
        &mut self,
        method: Option<HomingMethod>,
        velocity: Option<Rate>,
    ) -> Result<HomeTicket, CommandError> {
        let attempts_before = self.state()?.homing_attempts;
        let reply = self.accepted(CommandRequest::home(method, velocity))?;
        Ok(HomeTicket {
            command_id: reply.command_id,
            attempts_before,
        })
    }

    /// Follows the state until the homing of `ticket` has ended: `Ok` once
    /// the axis is referenced (`seconds` from the tick that applied the
    /// command), the failure's words otherwise (the axis is unreferenced).
    pub fn wait_homed(
        &mut self,
        ticket: HomeTicket,
        timeout: Duration,
    ) -> Result<Settled, WaitError> {
        self.follow_from(ticket.command_id, timeout, "finish homing", |sample| {
            let ended = sample.homing_attempts != ticket.attempts_before
                && sample.homing() == Some(HomingPhase::Idle);
            if !ended {
                return Verdict::Continue;
            }
            if sample.is_referenced() {
                return Verdict::Arrived(sample.timestamp_ns);
            }
            let mut words = sample.homing_failure().map_or_else(
                || format!("unknown reason code {}", sample.homing_failure),
                |failure| failure.describe().to_string(),
            );
            if sample.homing_failure() == Some(HomingFailure::Fault) || sample.fault_code != 0 {
                words.push_str(": ");
                words.push_str(&format::fault_words(sample));
            }
            Verdict::Fail(WaitError::HomingFailed { words })
        })
    }
}

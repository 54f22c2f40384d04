//! `usmctl set` and `get` in the command server: a change is checked here
//! (`crate::tuning`), handed to the loop in the same queue as the commands,
//! so it keeps its place among them, and the moves after it take its
//! `[motion]` defaults.

use usm_shm_schema::RejectReason;
use usm_shm_schema::parameters::{ParameterReply, ParameterRequest};

use super::CommandDispatcher;
use crate::loop_body::LoopCommand;

impl CommandDispatcher {
    /// Answers one `set` (text) or `get` (no text).
    pub fn tune(&mut self, request: &ParameterRequest) -> ParameterReply {
        if request.schema_version != usm_shm_schema::SCHEMA_VERSION {
            return ParameterReply::rejected(RejectReason::SchemaMismatch.describe());
        }
        let text = request.text();
        if text.trim().is_empty() {
            return ParameterReply::accepted(0, &self.tuning.to_json().to_string());
        }
        let tuned = match self.tuning.apply(&text) {
            Ok(tuned) => tuned,
            Err(error) => return ParameterReply::rejected(&error.to_string()),
        };
        let id = self.next_id;
        let command = LoopCommand::Tune {
            id,
            live: tuned.controller.live(),
            on_target_window_counts: tuned.motion.on_target_window_counts,
            on_target_settle_periods: tuned.motion.settle_periods(self.period_ns),
        };
        // Order matters across kinds: a setpoint before the change goes first.
        self.flush_setpoint();
        if self.to_loop.push(command).is_err() {
            return ParameterReply::rejected(RejectReason::Busy.describe());
        }
        self.next_id += 1;
        self.tuning = tuned;
        self.rules.moves = tuned.motion.rules(self.rules.counts_per_rev);
        self.counters.accepted += 1;
        ParameterReply::accepted(id, &tuned.to_json().to_string())
    }
}

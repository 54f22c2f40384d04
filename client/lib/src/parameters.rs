//! Live parameters: [`Axis::set_parameters`] (`usmctl set kp=4 …`) hands
//! a change to the daemon, which checks it with the config file's words
//! and applies it between two ticks; [`Axis::parameters`] reads the values
//! in force (`usmctl get`).

use std::time::{Duration, Instant};

use thiserror::Error;
use usm_shm_schema::parameters::{PARAMETER_TEXT_CAPACITY, ParameterRequest};

use crate::axis::Axis;
use crate::connection::{ConnectError, ExchangeError, POLL_INTERVAL, ParametersError};

#[derive(Debug, Error)]
pub enum SetError {
    #[error(transparent)]
    Transport(#[from] ParametersError),
    #[error(
        "{len} bytes of assignments are more than the {PARAMETER_TEXT_CAPACITY} a request holds; set fewer keys at once"
    )]
    TooLong { len: usize },
    #[error("usmd on instance '{instance}' refused the change: {words}")]
    Refused { instance: String, words: String },
    #[error("usmd on instance '{instance}' sent values that are not JSON: {cause}")]
    NotJson {
        instance: String,
        #[source]
        cause: serde_json::Error,
    },
    #[error(transparent)]
    State(#[from] ConnectError),
    #[error(transparent)]
    Exchange(#[from] ExchangeError),
    #[error(
        "usmd on instance '{instance}' accepted the change but its loop had not applied it after {seconds} s"
    )]
    NotApplied { instance: String, seconds: f64 },
    #[error("the wait for the change to apply was interrupted (the change stays sent)")]
    Interrupted,
}

/// A change the loop has applied.
#[derive(Debug, Clone, PartialEq)]
pub struct Applied {
    pub command_id: u64,
    /// The tick that first ran with it.
    pub tick: u64,
    /// The values in force now, as `usmctl get --json` prints them.
    pub values: serde_json::Value,
}

impl Axis {
    /// Sets `assignments` (`kp=4 lambda=0.5 velocity=80deg/s`) and waits,
    /// at most `timeout`, until the loop has applied them.
    pub fn set_parameters(
        &mut self,
        assignments: &str,
        timeout: Duration,
    ) -> Result<Applied, SetError> {
        // Subscribe first, so the tick that applies the change is seen.
        self.follow_state()?;
        let request = ParameterRequest::new(assignments).ok_or(SetError::TooLong {
            len: assignments.len(),
        })?;
        let (command_id, values) = self.exchange_parameters(request)?;
        let deadline = Instant::now() + timeout;
        let mut samples = Vec::with_capacity(1024);
        loop {
            samples.clear();
            self.drain_state(&mut samples)?;
            if let Some(sample) = samples.iter().find(|s| s.last_command_id >= command_id) {
                return Ok(Applied {
                    command_id,
                    tick: sample.tick,
                    values,
                });
            }
            if self.interrupted() {
                return Err(SetError::Interrupted);
            }
            if Instant::now() >= deadline {
                return Err(SetError::NotApplied {
                    instance: self.instance().to_string(),
                    seconds: timeout.as_secs_f64(),
                });
            }
            std::thread::sleep(POLL_INTERVAL);
        }
    }

    /// The values in force, as JSON (`controller` and `motion` sections).
    pub fn parameters(&mut self) -> Result<serde_json::Value, SetError> {
        let request = ParameterRequest::new("").ok_or(SetError::TooLong { len: 0 })?;
        Ok(self.exchange_parameters(request)?.1)
    }

    fn exchange_parameters(
        &mut self,
        request: ParameterRequest,
    ) -> Result<(u64, serde_json::Value), SetError> {
        let instance = self.instance().to_string();
        let reply = self.connection("set and get")?.parameters(request)?;
        if !reply.is_accepted() {
            return Err(SetError::Refused {
                instance,
                words: reply.text(),
            });
        }
        let values = serde_json::from_str(&reply.text())
            .map_err(|cause| SetError::NotJson { instance, cause })?;
        Ok((reply.command_id, values))
    }
}

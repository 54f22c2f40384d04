//! Waiting for a move to end: the position must hold within a tolerance of
//! the target for a hold time, from the tick that applied the command on.

use std::time::{Duration, Instant};

use thiserror::Error;
use usm_shm_schema::{Mode, StateSample};

use crate::axis::{Axis, MoveTicket};
use crate::connection::{ConnectError, ExchangeError, POLL_INTERVAL, RESPONSE_TIMEOUT};
use crate::format;

/// How a wait decides that the axis has arrived.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaitOptions {
    /// Within this many counts of the setpoint counts as "there".
    pub tolerance_counts: i64,
    /// How long the position must stay within the tolerance.
    pub hold: Duration,
    /// Give up after this long.
    pub timeout: Duration,
}

impl Default for WaitOptions {
    fn default() -> Self {
        WaitOptions {
            tolerance_counts: 1,
            hold: Duration::from_millis(100),
            timeout: Duration::from_secs(10),
        }
    }
}

/// A move that ended within the tolerance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settled {
    /// From the tick that applied the command to the first tick of the hold.
    pub seconds: f64,
    /// The sample that completed the hold.
    pub sample: StateSample,
}

#[derive(Debug, Error)]
pub enum WaitError {
    #[error(transparent)]
    Connect(#[from] ConnectError),
    #[error(transparent)]
    Exchange(#[from] ExchangeError),
    #[error("the axis left closed-loop control during the move: mode {mode}, fault: {fault}")]
    LeftClosedLoop { mode: String, fault: String },
    #[error("did not settle within ±{tolerance_counts} count in {seconds:.1} s: {detail}")]
    NotSettled {
        tolerance_counts: i64,
        seconds: f64,
        detail: String,
        last: Option<Box<StateSample>>,
    },
}

impl Axis {
    /// Follows the state until the move of `ticket` holds near its target.
    /// Call [`Axis::follow_state`] before sending the move to see its first
    /// ticks; this subscribes if that was not done.
    pub fn wait_settled(
        &mut self,
        ticket: MoveTicket,
        options: &WaitOptions,
    ) -> Result<Settled, WaitError> {
        self.follow_state()?;
        let instance = self.instance().to_string();
        let deadline = Instant::now() + options.timeout;
        let hold_ns = options.hold.as_nanos() as u64;
        let mut applied_ns: Option<u64> = None;
        let mut hold_start_ns: Option<u64> = None;
        let mut last: Option<StateSample> = None;
        let mut last_received = Instant::now();
        let mut samples = Vec::with_capacity(1024);
        loop {
            samples.clear();
            if self.connection().drain_state(&mut samples)? > 0 {
                last_received = Instant::now();
            }
            for sample in &samples {
                last = Some(*sample);
                if applied_ns.is_none() {
                    if sample.last_command_id < ticket.command_id {
                        continue;
                    }
                    applied_ns = Some(sample.timestamp_ns);
                }
                if sample.mode() != Some(Mode::Enabled) {
                    return Err(WaitError::LeftClosedLoop {
                        mode: format::mode_name(sample),
                        fault: format::fault_words(sample),
                    });
                }
                if sample.error_counts.abs() <= options.tolerance_counts {
                    let start = *hold_start_ns.get_or_insert(sample.timestamp_ns);
                    if sample.timestamp_ns.saturating_sub(start) >= hold_ns {
                        let applied = applied_ns.unwrap_or(start);
                        return Ok(Settled {
                            seconds: start.saturating_sub(applied) as f64 * 1e-9,
                            sample: *sample,
                        });
                    }
                } else {
                    hold_start_ns = None;
                }
            }
            if last_received.elapsed() > RESPONSE_TIMEOUT {
                return Err(ExchangeError::Timeout(instance).into());
            }
            if Instant::now() >= deadline {
                let detail = match last {
                    Some(s) => format!(
                        "position {} counts, setpoint {} counts, error {} counts",
                        s.position_counts, s.setpoint_counts, s.error_counts
                    ),
                    None => "no state received".to_string(),
                };
                return Err(WaitError::NotSettled {
                    tolerance_counts: options.tolerance_counts,
                    seconds: options.timeout.as_secs_f64(),
                    detail,
                    last: last.map(Box::new),
                });
            }
            std::thread::sleep(POLL_INTERVAL);
        }
    }
}

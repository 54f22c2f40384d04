//! Waiting for a move to end, from the tick that applied the command on:
//! the position holds within a tolerance of the target for a hold time, or
//! the daemon's own on-target flag comes up; or for a wave to end, with
//! how well it was followed.

use std::time::{Duration, Instant};

use thiserror::Error;
use usm_shm_schema::tracking::TrackingError;
use usm_shm_schema::{Mode, MotionCode, StateSample};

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
    #[error("homing failed, the axis is unreferenced: {words}")]
    HomingFailed { words: String },
    #[error(
        "the move to {target_counts} counts was stopped or superseded: the setpoint is now {setpoint_counts} counts, the position {position_counts} counts"
    )]
    StoppedShort {
        target_counts: i64,
        setpoint_counts: i64,
        position_counts: i64,
    },
    #[error("did not {criterion} in {seconds:.1} s: {detail}")]
    NotSettled {
        /// What was waited for, in words.
        criterion: String,
        seconds: f64,
        detail: String,
        last: Option<Box<StateSample>>,
    },
    #[error("the wait was interrupted (the command stays in force)")]
    Interrupted,
}

/// What one sample says of a wait.
pub(crate) enum Verdict {
    Continue,
    /// Arrived; the time the arrival counts from, ns.
    Arrived(u64),
    Fail(WaitError),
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
        let hold_ns = options.hold.as_nanos() as u64;
        let mut hold_start_ns: Option<u64> = None;
        let criterion = format!("settle within ±{} count", options.tolerance_counts);
        self.follow_until(
            ticket,
            options.timeout,
            &criterion,
            Some(ticket.target_counts),
            |sample| {
                if sample.error_counts.abs() > options.tolerance_counts {
                    hold_start_ns = None;
                    return None;
                }
                let start = *hold_start_ns.get_or_insert(sample.timestamp_ns);
                (sample.timestamp_ns.saturating_sub(start) >= hold_ns).then_some(start)
            },
        )
    }

    /// Follows the state until the daemon reports the axis on target after
    /// the move of `ticket` (its reference at rest and the position within
    /// `[motion] on_target_window_counts` for `on_target_settle_ms`).
    /// `seconds` runs from the tick that applied the move to that report.
    pub fn wait_on_target(
        &mut self,
        ticket: MoveTicket,
        timeout: Duration,
    ) -> Result<Settled, WaitError> {
        self.follow_until(
            ticket,
            timeout,
            "come on target",
            Some(ticket.target_counts),
            |sample| sample.is_on_target().then_some(sample.timestamp_ns),
        )
    }

    /// Follows the state until the wave of `ticket` is over and the
    /// reference at rest again; returns how well the wave was followed
    /// (as `usmd simulate --track` counts it: from one period in).
    pub fn wait_wave_done(
        &mut self,
        ticket: MoveTicket,
        frequency_hz: f64,
        timeout: Duration,
    ) -> Result<(Settled, TrackingError), WaitError> {
        let mut tracking: Option<TrackingError> = None;
        let settled = self.follow_until(ticket, timeout, "finish the wave", None, |sample| {
            let error = tracking.get_or_insert_with(|| {
                TrackingError::new(frequency_hz, f64::from(sample.period_ns) * 1e-9)
            });
            error.observe(sample);
            (error.wave_ticks() > 0 && sample.motion() == Some(MotionCode::Idle))
                .then_some(sample.timestamp_ns)
        })?;
        let tracking = tracking.unwrap_or_else(|| TrackingError::new(frequency_hz, 1e-3));
        Ok((settled, tracking))
    }

    /// Reads every state sample from the one that applied `ticket` on until
    /// `arrived` gives the time the arrival counts from; the axis leaving
    /// closed loop ends the wait, and so, given the `target` (a step's or
    /// a move's; a wave's setpoint is its own), does a setpoint that is no
    /// longer it (a stop, or a later command).
    fn follow_until(
        &mut self,
        ticket: MoveTicket,
        timeout: Duration,
        criterion: &str,
        target: Option<i64>,
        mut arrived: impl FnMut(&StateSample) -> Option<u64>,
    ) -> Result<Settled, WaitError> {
        self.follow_from(ticket.command_id, timeout, criterion, |sample| {
            if sample.mode() != Some(Mode::Enabled) {
                return Verdict::Fail(WaitError::LeftClosedLoop {
                    mode: format::mode_name(sample),
                    fault: format::fault_words(sample),
                });
            }
            if let Some(target_counts) = target.filter(|&t| t != sample.setpoint_counts) {
                return Verdict::Fail(WaitError::StoppedShort {
                    target_counts,
                    setpoint_counts: sample.setpoint_counts,
                    position_counts: sample.position_counts,
                });
            }
            match arrived(sample) {
                Some(at_ns) => Verdict::Arrived(at_ns),
                None => Verdict::Continue,
            }
        })
    }

    /// Reads every state sample from the one that applied command
    /// `command_id` on, until `judge` ends the wait.
    pub(crate) fn follow_from(
        &mut self,
        command_id: u64,
        timeout: Duration,
        criterion: &str,
        mut judge: impl FnMut(&StateSample) -> Verdict,
    ) -> Result<Settled, WaitError> {
        self.follow_state()?;
        let deadline = Instant::now() + timeout;
        let mut applied_ns: Option<u64> = None;
        let mut last: Option<StateSample> = None;
        let mut last_received = Instant::now();
        let mut samples = Vec::with_capacity(1024);
        loop {
            samples.clear();
            if self.drain_state(&mut samples)? > 0 {
                last_received = Instant::now();
            }
            for sample in &samples {
                last = Some(*sample);
                if sample.last_command_id < command_id {
                    continue;
                }
                let applied = *applied_ns.get_or_insert(sample.timestamp_ns);
                match judge(sample) {
                    Verdict::Continue => {}
                    Verdict::Arrived(at_ns) => {
                        return Ok(Settled {
                            seconds: at_ns.saturating_sub(applied) as f64 * 1e-9,
                            sample: *sample,
                        });
                    }
                    Verdict::Fail(error) => return Err(error),
                }
            }
            if self.interrupted() {
                return Err(WaitError::Interrupted);
            }
            if last_received.elapsed() > RESPONSE_TIMEOUT {
                return Err(self.silence().into());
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
                    criterion: criterion.to_string(),
                    seconds: timeout.as_secs_f64(),
                    detail,
                    last: last.map(Box::new),
                });
            }
            std::thread::sleep(POLL_INTERVAL);
        }
    }
}

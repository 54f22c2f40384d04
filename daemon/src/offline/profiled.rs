//! A profiled move on the virtual clock and its figures, with one
//! definition used by `usmd simulate --move` and the tests:
//!
//! * **move time**: from the tick that applied the move to the arrival, the
//!   first tick from which the encoder reads the target exactly until the
//!   loop reports on target;
//! * **on target**: from the same tick to that report;
//! * **peak speed**: the largest |Δposition| over any 50 ms of encoder
//!   counts (shorter windows see the ±1 count of quantisation as speed);
//! * **overshoot**: the furthest the position went past the target, counts;
//! * **final error**: target − position at the end of the run.

use std::collections::VecDeque;

use serde::Serialize;
use usm_control::PositionController;
use usm_control::motion::{Kinematic, MotionLimits, Profile};
use usm_control::motor::MotorParams;
use usm_shm_schema::StateSample;

use super::scenario::{ScenarioError, run_observed};
use crate::loop_body::LoopCommand;
use crate::runner::StateSink;

/// The window the peak speed is measured over, seconds.
pub const SPEED_WINDOW_S: f64 = 0.05;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MoveMetrics {
    /// The reference's own duration, seconds.
    pub profile_duration_s: f64,
    /// Command to arrival; None if never on target.
    pub move_time_s: Option<f64>,
    /// Command to the on-target report; None if never.
    pub on_target_s: Option<f64>,
    /// The on-target report this long after the profile's end; None if never.
    pub on_target_after_profile_s: Option<f64>,
    pub peak_speed_counts_per_s: f64,
    pub overshoot_counts: i64,
    pub final_error_counts: i64,
    pub final_position_counts: i64,
    pub from_counts: i64,
    pub to_counts: i64,
    pub ticks: u64,
}

/// Watches one move from `from` to `to`, applied by command `command_id`.
#[derive(Debug, Clone)]
pub struct MoveObserver {
    from: i64,
    to: i64,
    command_id: u64,
    period_s: f64,
    profile_duration_s: f64,
    applied_tick: Option<u64>,
    on_target_tick: Option<u64>,
    /// The first tick of the present stay exactly on the target.
    inside_since: Option<u64>,
    arrival_tick: Option<u64>,
    window: VecDeque<i64>,
    window_ticks: usize,
    peak_speed: f64,
    beyond_max: i64,
    last_position: i64,
    ticks: u64,
    pub samples: Option<Vec<StateSample>>,
}

impl MoveObserver {
    pub fn new(
        (from, to): (i64, i64),
        command_id: u64,
        period_s: f64,
        profile_duration_s: f64,
        keep_samples: bool,
    ) -> MoveObserver {
        let window_ticks = (SPEED_WINDOW_S / period_s).round().max(1.0) as usize;
        MoveObserver {
            from,
            to,
            command_id,
            period_s,
            profile_duration_s,
            applied_tick: None,
            on_target_tick: None,
            inside_since: None,
            arrival_tick: None,
            window: VecDeque::with_capacity(window_ticks + 1),
            window_ticks,
            peak_speed: 0.0,
            beyond_max: 0,
            last_position: from,
            ticks: 0,
            samples: keep_samples.then(Vec::new),
        }
    }

    pub fn finish(&self) -> MoveMetrics {
        let seconds = |ticks: u64| ticks as f64 * self.period_s;
        let since_applied = |tick: Option<u64>| match (self.applied_tick, tick) {
            (Some(applied), Some(tick)) => Some(seconds(tick.saturating_sub(applied))),
            _ => None,
        };
        let on_target_s = since_applied(self.on_target_tick);
        MoveMetrics {
            profile_duration_s: self.profile_duration_s,
            move_time_s: since_applied(self.arrival_tick),
            on_target_s,
            on_target_after_profile_s: on_target_s.map(|t| t - self.profile_duration_s),
            peak_speed_counts_per_s: self.peak_speed,
            overshoot_counts: self.beyond_max.max(0),
            final_error_counts: self.to - self.last_position,
            final_position_counts: self.last_position,
            from_counts: self.from,
            to_counts: self.to,
            ticks: self.ticks,
        }
    }
}

impl StateSink for MoveObserver {
    fn publish(&mut self, sample: &StateSample) {
        self.ticks += 1;
        self.last_position = sample.position_counts;
        if let Some(samples) = &mut self.samples {
            samples.push(*sample);
        }
        self.window.push_back(sample.position_counts);
        if self.window.len() > self.window_ticks {
            let oldest = self.window.pop_front().unwrap_or(sample.position_counts);
            let speed = (sample.position_counts - oldest).abs() as f64
                / (self.window_ticks as f64 * self.period_s);
            self.peak_speed = self.peak_speed.max(speed);
        }
        if sample.last_command_id < self.command_id {
            return;
        }
        let applied = *self.applied_tick.get_or_insert(sample.tick);
        let direction = (self.to - self.from).signum();
        if direction != 0 {
            self.beyond_max = self
                .beyond_max
                .max((sample.position_counts - self.to) * direction);
        }
        if sample.position_counts == self.to {
            self.inside_since.get_or_insert(sample.tick);
        } else {
            self.inside_since = None;
        }
        if self.on_target_tick.is_none() && sample.is_on_target() && sample.tick > applied {
            self.on_target_tick = Some(sample.tick);
            self.arrival_tick = self.inside_since;
        }
    }
}

/// One move, its figures, and (if asked) every sample.
#[derive(Debug, Clone)]
pub struct MoveRun {
    pub metrics: MoveMetrics,
    pub samples: Vec<StateSample>,
}

/// The motor starts at rest at `from_counts` (the loop holds it there),
/// the move to `to_counts` within `limits` is commanded at tick 1, and the
/// run lasts `ticks` ticks.
pub fn run_move_into<C: PositionController, S: StateSink>(
    motor: MotorParams,
    controller: C,
    period_ns: u32,
    (from_counts, to_counts, limits): (i64, i64, MotionLimits),
    (ticks, keep_samples): (u64, bool),
    sink: S,
) -> Result<(MoveRun, S), ScenarioError> {
    let motor = MotorParams {
        initial_position_counts: from_counts,
        ..motor
    };
    motor.validate()?;
    let period_s = f64::from(period_ns) * 1e-9;
    let profile = Profile::to_target(
        Kinematic::at_rest(from_counts as f64),
        to_counts as f64,
        &limits,
    );
    let script = vec![(
        1,
        LoopCommand::Move {
            id: 1,
            target_counts: to_counts,
            limits,
        },
    )];
    let observer = MoveObserver::new(
        (from_counts, to_counts),
        1,
        period_s,
        profile.duration_s(),
        keep_samples,
    );
    let (observer, sink) = run_observed(
        (motor, controller, period_ns),
        script,
        ticks,
        observer,
        sink,
    )?;
    let run = MoveRun {
        metrics: observer.finish(),
        samples: observer.samples.unwrap_or_default(),
    };
    Ok((run, sink))
}

//! The supervisor: the checks that take the axis out of closed-loop control
//! when something is wrong (position outside the soft limits, a following
//! error that does not shrink at full drive, no encoder counts while driven
//! hard, an impossible encoder jump, a long run of missed deadlines). Pure
//! code, one call per tick, no allocation; the loop body latches the fault.

use serde::{Deserialize, Serialize};
use thiserror::Error;
use usm_shm_schema::FaultCode;
use usm_shm_schema::position::POSITION_LIMIT_COUNTS;

/// What the loop does when the estimator fails (θ or P not finite, so the
/// controller had to re-initialise it; trace(P) past its bound; b0's sign lost).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EstimatorFault {
    /// Trip into Fault: drive off until `usmctl reset`.
    Trip,
    /// Go on with a fixed proportional law (`fallback_kp_deg_per_count`)
    /// until the drive is next disabled and enabled.
    FixedGain,
}

/// The supervisor's settings (`[supervisor]` in the configuration).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SupervisorConfig {
    /// Soft position limits, counts: setpoints outside are refused, and
    /// leaving them while enabled trips.
    pub min_position_counts: i64,
    pub max_position_counts: i64,
    /// Trip when the drive is saturated (|phase| at the limit) and the
    /// position error has not shrunk for this long, ms (0 = off).
    pub following_error_ms: u32,
    /// Trip when driven at |phase| ≥ `stall_phase_deg` with no encoder
    /// count for this long, ms (0 = off).
    pub stall_ms: u32,
    pub stall_phase_deg: f64,
    /// Largest believable encoder change per control period, counts.
    pub max_step_counts: i64,
    /// Trip when this many consecutive periods are missed in one stall
    /// of the loop (0 = off).
    pub max_missed_periods: u32,
    pub estimator_fault: EstimatorFault,
    /// Gain of the fixed-gain fallback, degrees of phase per count of error.
    pub fallback_kp_deg_per_count: f64,
}

impl Default for SupervisorConfig {
    fn default() -> Self {
        SupervisorConfig {
            min_position_counts: -POSITION_LIMIT_COUNTS,
            max_position_counts: POSITION_LIMIT_COUNTS,
            following_error_ms: 500,
            stall_ms: 300,
            stall_phase_deg: 60.0,
            // The motor's 170°/s is ~5 counts per period: 200 is far past
            // anything it can do, and short of what a broken count looks like.
            max_step_counts: 200,
            // A shared VM stalls for tens of ms now and then; hardware has
            // its own 10 ms watchdog, which acts long before this.
            max_missed_periods: 100,
            // Keep the axis holding rather than drop it: a P law with the
            // controller's own default gain positions to within the dead-zone.
            estimator_fault: EstimatorFault::FixedGain,
            fallback_kp_deg_per_count: 3.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum SupervisorConfigError {
    #[error(
        "supervisor.min_position_counts = {min} and max_position_counts = {max} are not accepted: use min < max, both within ±{POSITION_LIMIT_COUNTS}"
    )]
    Limits { min: i64, max: i64 },
    #[error("supervisor.{key} = {value} is not accepted: use {accepted}")]
    Value {
        key: &'static str,
        value: f64,
        accepted: &'static str,
    },
}

impl SupervisorConfig {
    pub fn validate(&self) -> Result<(), SupervisorConfigError> {
        let within = |v: i64| (-POSITION_LIMIT_COUNTS..=POSITION_LIMIT_COUNTS).contains(&v);
        if self.min_position_counts >= self.max_position_counts
            || !within(self.min_position_counts)
            || !within(self.max_position_counts)
        {
            return Err(SupervisorConfigError::Limits {
                min: self.min_position_counts,
                max: self.max_position_counts,
            });
        }
        if !(self.stall_phase_deg.is_finite() && (1.0..=90.0).contains(&self.stall_phase_deg)) {
            return Err(SupervisorConfigError::Value {
                key: "stall_phase_deg",
                value: self.stall_phase_deg,
                accepted: "1 to 90 degrees",
            });
        }
        if !(self.fallback_kp_deg_per_count.is_finite()
            && self.fallback_kp_deg_per_count > 0.0
            && self.fallback_kp_deg_per_count <= 90.0)
        {
            return Err(SupervisorConfigError::Value {
                key: "fallback_kp_deg_per_count",
                value: self.fallback_kp_deg_per_count,
                accepted: "a number above 0 and at most 90",
            });
        }
        if !(1..=1_000_000_000).contains(&self.max_step_counts) {
            return Err(SupervisorConfigError::Value {
                key: "max_step_counts",
                value: self.max_step_counts as f64,
                accepted: "1 to 1000000000 counts",
            });
        }
        for (key, value) in [
            ("following_error_ms", self.following_error_ms),
            ("stall_ms", self.stall_ms),
        ] {
            if value > 60_000 {
                return Err(SupervisorConfigError::Value {
                    key,
                    value: value.into(),
                    accepted: "0 (off) to 60000 ms",
                });
            }
        }
        Ok(())
    }

    /// Whether a setpoint lies within the soft limits.
    pub fn allows(&self, setpoint_counts: i64) -> bool {
        (self.min_position_counts..=self.max_position_counts).contains(&setpoint_counts)
    }
}

/// What the supervisor looks at each enabled tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickFacts {
    pub position_counts: i64,
    pub setpoint_counts: i64,
    /// The phase written on the previous tick, degrees.
    pub last_phase_deg: f64,
    /// The controller's phase limit, degrees: |phase| there is saturation.
    pub phase_limit_deg: f64,
    /// Periods since the previous tick (1 normally).
    pub elapsed_periods: u32,
    /// Whether the soft limits are checked (not while homing looks for the mark).
    pub soft_limits: bool,
}

/// A tripped check: its code, and the figure that tripped it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trip {
    pub fault: FaultCode,
    /// Position for limits and jumps, error for following, periods missed.
    pub value: i64,
}

pub struct Supervisor {
    config: SupervisorConfig,
    following_ticks: u32,
    stall_ticks: u32,
    /// Smallest |error| of the present saturated run.
    best_abs_error: i64,
    saturated_ticks: u32,
    still_ticks: u32,
    last_position: Option<i64>,
    /// A new target restarts the following-error window: the error grows
    /// with it, through no fault of the motor.
    last_setpoint: Option<i64>,
}

impl Supervisor {
    pub fn new(config: SupervisorConfig, period_ns: u32) -> Supervisor {
        let ticks = |ms: u32| {
            let period_ns = u64::from(period_ns.max(1));
            u32::try_from(u64::from(ms) * 1_000_000 / period_ns).unwrap_or(u32::MAX)
        };
        Supervisor {
            config,
            following_ticks: ticks(config.following_error_ms),
            stall_ticks: ticks(config.stall_ms),
            best_abs_error: i64::MAX,
            saturated_ticks: 0,
            still_ticks: 0,
            last_position: None,
            last_setpoint: None,
        }
    }

    pub fn config(&self) -> &SupervisorConfig {
        &self.config
    }

    /// Forgets the history: after a reset or when the drive goes on.
    pub fn rearm(&mut self) {
        self.best_abs_error = i64::MAX;
        self.saturated_ticks = 0;
        self.still_ticks = 0;
    }

    /// Every tick, enabled or not, so a jump is seen whenever it happens.
    pub fn observe(&mut self, position_counts: i64, elapsed_periods: u32) -> Option<Trip> {
        let jump = self
            .last_position
            .map_or(0, |last| position_counts.saturating_sub(last));
        self.last_position = Some(position_counts);
        let allowed = self
            .config
            .max_step_counts
            .saturating_mul(i64::from(elapsed_periods.max(1)));
        (jump.abs() > allowed).then_some(Trip {
            fault: FaultCode::EncoderJump,
            value: jump,
        })
    }

    /// The checks of an enabled tick, after [`Supervisor::observe`].
    pub fn check_enabled(&mut self, facts: &TickFacts, moved: bool) -> Option<Trip> {
        let config = &self.config;
        let missed = facts.elapsed_periods.saturating_sub(1);
        if config.max_missed_periods > 0 && missed >= config.max_missed_periods {
            return Some(Trip {
                fault: FaultCode::Overruns,
                value: i64::from(missed),
            });
        }
        if facts.soft_limits && !config.allows(facts.position_counts) {
            return Some(Trip {
                fault: FaultCode::SoftLimit,
                value: facts.position_counts,
            });
        }
        let driven_hard = facts.last_phase_deg.abs() >= config.stall_phase_deg;
        self.still_ticks = if driven_hard && !moved {
            self.still_ticks.saturating_add(1)
        } else {
            0
        };
        if self.stall_ticks > 0 && self.still_ticks >= self.stall_ticks {
            return Some(Trip {
                fault: FaultCode::EncoderStalled,
                value: facts.position_counts,
            });
        }
        let abs_error = facts
            .setpoint_counts
            .saturating_sub(facts.position_counts)
            .abs();
        let saturated = facts.last_phase_deg.abs() >= facts.phase_limit_deg - 1e-6;
        let new_target =
            self.last_setpoint.replace(facts.setpoint_counts) != Some(facts.setpoint_counts);
        if new_target {
            self.best_abs_error = i64::MAX;
            self.saturated_ticks = 0;
        }
        if saturated {
            if abs_error < self.best_abs_error {
                self.best_abs_error = abs_error;
                self.saturated_ticks = 0;
            } else {
                self.saturated_ticks = self.saturated_ticks.saturating_add(1);
            }
        } else {
            self.best_abs_error = i64::MAX;
            self.saturated_ticks = 0;
        }
        if self.following_ticks > 0 && self.saturated_ticks >= self.following_ticks {
            return Some(Trip {
                fault: FaultCode::FollowingError,
                value: abs_error,
            });
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PERIOD_NS: u32 = 1_000_000;

    fn facts(position: i64, setpoint: i64, phase: f64) -> TickFacts {
        TickFacts {
            position_counts: position,
            setpoint_counts: setpoint,
            last_phase_deg: phase,
            phase_limit_deg: 90.0,
            elapsed_periods: 1,
            soft_limits: true,
        }
    }

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        assert!(SupervisorConfig::default().validate().is_ok());
        let error = SupervisorConfig {
            min_position_counts: 10,
            max_position_counts: -10,
            ..SupervisorConfig::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(error.contains("min < max"), "{error}");
        let error = SupervisorConfig {
            stall_phase_deg: f64::NAN,
            ..SupervisorConfig::default()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(error.contains("stall_phase_deg"), "{error}");
    }

    #[test]
    fn leaving_the_soft_limits_trips() {
        let config = SupervisorConfig {
            min_position_counts: -100,
            max_position_counts: 100,
            ..SupervisorConfig::default()
        };
        assert!(config.allows(100) && !config.allows(101));
        let mut supervisor = Supervisor::new(config, PERIOD_NS);
        assert_eq!(supervisor.check_enabled(&facts(100, 100, 0.0), false), None);
        let trip = supervisor
            .check_enabled(&facts(101, 100, 5.0), true)
            .unwrap();
        assert_eq!((trip.fault, trip.value), (FaultCode::SoftLimit, 101));
    }

    #[test]
    fn a_saturated_drive_that_gains_nothing_trips_after_its_time() {
        let mut supervisor = Supervisor::new(SupervisorConfig::default(), PERIOD_NS);
        // Moving at full drive: the error shrinks every tick, no trip.
        for tick in 0..2000 {
            let position = tick;
            let moved = true;
            assert_eq!(
                supervisor.check_enabled(&facts(position, 10_000, 90.0), moved),
                None
            );
        }
        // Blocked: full drive, the error stands still (encoder still counting noise).
        let mut tripped = None;
        for tick in 0..1000 {
            let position = 2000 + tick % 2;
            if let Some(trip) = supervisor.check_enabled(&facts(position, 10_000, 90.0), true) {
                tripped = Some((tick, trip));
                break;
            }
        }
        let (tick, trip) = tripped.expect("following error");
        assert_eq!(trip.fault, FaultCode::FollowingError);
        assert!((499..=501).contains(&tick), "{tick}");
    }

    #[test]
    fn a_target_that_keeps_moving_away_is_not_a_following_error() {
        let mut supervisor = Supervisor::new(SupervisorConfig::default(), PERIOD_NS);
        // A flood of setpoints jumping back and forth: the error never
        // shrinks for long, but each new target restarts the window.
        for tick in 0..5000i64 {
            let setpoint = if (tick / 3) % 2 == 0 { 1000 } else { -1000 };
            let position = tick % 2;
            assert_eq!(
                supervisor.check_enabled(&facts(position, setpoint, 90.0), true),
                None,
                "tick {tick}"
            );
        }
    }

    #[test]
    fn no_counts_while_driven_hard_trips_and_motion_rearms() {
        let mut supervisor = Supervisor::new(SupervisorConfig::default(), PERIOD_NS);
        for _ in 0..299 {
            assert_eq!(supervisor.check_enabled(&facts(0, 50, 70.0), false), None);
        }
        assert_eq!(supervisor.check_enabled(&facts(0, 50, 70.0), true), None);
        for _ in 0..299 {
            assert_eq!(supervisor.check_enabled(&facts(1, 50, 70.0), false), None);
        }
        let trip = supervisor
            .check_enabled(&facts(1, 50, 70.0), false)
            .unwrap();
        assert_eq!(trip.fault, FaultCode::EncoderStalled);
        // Small phases inside the dead-zone never count as driven hard.
        let mut supervisor = Supervisor::new(SupervisorConfig::default(), PERIOD_NS);
        for _ in 0..5000 {
            assert_eq!(supervisor.check_enabled(&facts(0, 1, 2.0), false), None);
        }
    }

    #[test]
    fn impossible_jumps_and_long_stalls_trip() {
        let mut supervisor = Supervisor::new(SupervisorConfig::default(), PERIOD_NS);
        assert_eq!(supervisor.observe(0, 1), None);
        assert_eq!(supervisor.observe(200, 1), None);
        // After a stall of 3 periods, 3 periods' worth is believable.
        assert_eq!(supervisor.observe(750, 3), None);
        let trip = supervisor.observe(1000, 1).unwrap();
        assert_eq!((trip.fault, trip.value), (FaultCode::EncoderJump, 250));

        let mut late = facts(0, 0, 0.0);
        late.elapsed_periods = 100;
        assert_eq!(supervisor.check_enabled(&late, false), None);
        late.elapsed_periods = 101;
        let trip = supervisor.check_enabled(&late, false).unwrap();
        assert_eq!((trip.fault, trip.value), (FaultCode::Overruns, 100));
    }
}

//! The adaptive promise, measured: one controller configuration on a family
//! of simulated motors (another unit, a longer lag, a load, a wider
//! dead-zone, noise, heat, a larger motor), against the PID tuned on the
//! nominal motor and the paper as printed. The members are drawn with a
//! fixed seed, so every run of the family is the same.

use serde::Serialize;
use usm_control::motion::{Kinematic, MotionLimits, Profile};
pub use usm_control::motor::MID_COUNT;
use usm_control::motor::{MotorParams, XorShift64};
use usm_control::{ControllerConfig, PidController, PositionController, SelfTuningController};

use super::PERIOD_NS;
pub use super::family_by_load::{MovesMissed, OvershootByLoad};
use super::pid_tuning::{TunedPid, tune_on_cold_motor};
use super::table2::ReproduceError;
use super::tracking::{self, Tracked, tracked, wave};
use crate::motion_config::MotionConfig;
use crate::offline::{run_move_into, run_step_averaged};
use crate::runner::NullSink;

/// The seed the family is drawn with.
pub const FAMILY_SEED: u64 = 0x7573_6d5f_6661_6d31;
/// Members drawn at random, after the named extremes.
pub const RANDOM_MEMBERS: usize = 24;
/// Step sizes, counts; each is run up and down from 0.
pub const STEPS_COUNTS: [i64; 3] = [20, 980, 10_000];
/// The profiled move: 0 → 36° within the `[motion]` defaults.
pub const MOVE_TO_COUNTS: i64 = 1000;
/// The sine of the motion issue: 10° at 1 Hz.
pub const SINE_AMPLITUDE_DEG: f64 = 10.0;
pub const SINE_FREQUENCY_HZ: f64 = 1.0;
/// After the bound, a step run goes on this long to show the position stays.
pub const HOLD_AFTER_S: f64 = 1.5;
/// On a noisy encoder the settle band and the final error are judged on
/// the mean of this many readings (16 ms), not on one: the noise alone
/// leaves the ±1-count band long after the rotor has stopped.
pub const NOISY_AVERAGED_READINGS: usize = 16;

/// The targets of the default configuration on every member.
pub const SETTLE_RATIO_TARGET: f64 = 1.3;
pub const SINE_RMS_TARGET_COUNTS: f64 = 3.0;

/// One motor of the family.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Member {
    pub index: usize,
    /// "nominal", what the extreme is, "USR60-class", or "drawn".
    pub label: &'static str,
    pub motor: MotorParams,
}

impl Member {
    /// The fastest a step of `travel_counts` can settle on this motor:
    /// the travel at its top speed that way (a load takes its share away
    /// from the motion against it and adds it to the motion with it), plus
    /// its lag.
    pub fn bound_s(&self, travel_counts: i64) -> f64 {
        let travel_deg =
            travel_counts.unsigned_abs() as f64 * 360.0 / f64::from(self.motor.counts_per_rev);
        let top_speed = self.motor.max_speed_deg_per_s * (1.0 - self.load_against(travel_counts));
        travel_deg / top_speed + self.motor.lag_ms * 1e-3
    }

    /// The load's share of the top speed against a move of
    /// `travel_counts` (below 0 where it helps the move).
    fn load_against(&self, travel_counts: i64) -> f64 {
        self.motor.load_fraction * travel_counts.signum() as f64
    }

    /// Whether this motor's load helps a move of `travel_counts`: there a
    /// tick of drive just past the dead-zone already takes the rotor to
    /// the load's share of the top speed.
    pub fn load_aids(&self, travel_counts: i64) -> bool {
        self.load_against(travel_counts) < 0.0
    }

    /// Readings a step is judged on the mean of: 1, or on a noisy encoder
    /// [`NOISY_AVERAGED_READINGS`].
    pub fn averaged_readings(&self) -> usize {
        if self.noisy() {
            NOISY_AVERAGED_READINGS
        } else {
            1
        }
    }

    /// The final error and the overshoot the targets allow this motor,
    /// counts: a count and two where its encoder is noisy, none otherwise.
    pub fn allowed_counts(&self) -> (i64, i64) {
        if self.noisy() { (1, 2) } else { (0, 0) }
    }

    pub fn noisy(&self) -> bool {
        self.motor.encoder_noise_counts > 0.0
    }

    /// Which targets a step of `travel_counts` on this motor missed, as
    /// the family judges every step (and the profiled move, which has no
    /// settle target): the final error and the overshoot within what the
    /// motor allows, and a 980-count step settled within
    /// [`SETTLE_RATIO_TARGET`] of its bound (one that never settled
    /// misses).
    pub fn judge_step(
        &self,
        travel_counts: i64,
        final_error_counts: i64,
        overshoot_counts: i64,
        settle_s: Option<f64>,
    ) -> StepMisses {
        let (error_bound, overshoot_bound) = self.allowed_counts();
        let settled_in_time =
            settle_s.is_some_and(|s| s / self.bound_s(travel_counts) <= SETTLE_RATIO_TARGET);
        StepMisses {
            final_error: final_error_counts.abs() > error_bound,
            overshoot: overshoot_counts > overshoot_bound,
            settle: travel_counts.abs() == SETTLE_JUDGED_COUNTS && !settled_in_time,
        }
    }
}

/// The steps whose settle time is judged, counts either way.
pub const SETTLE_JUDGED_COUNTS: i64 = 980;

/// The targets one step missed ([`Member::judge_step`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepMisses {
    pub final_error: bool,
    pub overshoot: bool,
    pub settle: bool,
}

impl StepMisses {
    fn or(self, other: StepMisses) -> StepMisses {
        StepMisses {
            final_error: self.final_error || other.final_error,
            overshoot: self.overshoot || other.overshoot,
            settle: self.settle || other.settle,
        }
    }
}

/// Uniform in [low, high).
fn within(draw: &mut XorShift64, low: f64, high: f64) -> f64 {
    low + (high - low) * draw.unit()
}

/// The nominal motor, the named extremes of each range, a USR60-class
/// motor, and [`RANDOM_MEMBERS`] drawn across all ranges with `seed`.
pub fn members(seed: u64) -> Vec<Member> {
    let nominal = MotorParams::default();
    let mut named = vec![
        ("nominal", nominal),
        (
            "fastest, narrowest dead-zone, shortest lag",
            MotorParams {
                max_speed_deg_per_s: 300.0,
                dead_zone_deg: 1.0,
                lag_ms: 1.0,
                ..nominal
            },
        ),
        (
            "slowest, widest dead-zone",
            MotorParams {
                max_speed_deg_per_s: 100.0,
                dead_zone_deg: 10.0,
                ..nominal
            },
        ),
        (
            "longest lag",
            MotorParams {
                lag_ms: 8.0,
                ..nominal
            },
        ),
        (
            "opposing load +30 %",
            MotorParams {
                load_fraction: 0.3,
                ..nominal
            },
        ),
        (
            "aiding load -30 %",
            MotorParams {
                load_fraction: -0.3,
                ..nominal
            },
        ),
        (
            "encoder noise 0.5 counts",
            MotorParams {
                encoder_noise_counts: 0.5,
                ..nominal
            },
        ),
        (
            "thermal drift",
            MotorParams {
                thermal_drift: true,
                ..nominal
            },
        ),
        // Slower, a heavier rotor (a longer lag) and a wider dead-zone.
        (
            "USR60-class",
            MotorParams {
                max_speed_deg_per_s: 110.0,
                dead_zone_deg: 6.0,
                lag_ms: 8.0,
                ..nominal
            },
        ),
    ];
    let mut draw = XorShift64::new(seed);
    for _ in 0..RANDOM_MEMBERS {
        let noisy = draw.unit() < 0.5;
        let noise = within(&mut draw, 0.0, 0.5);
        let thermal = draw.unit() < 0.5;
        named.push((
            "drawn",
            MotorParams {
                max_speed_deg_per_s: within(&mut draw, 100.0, 300.0),
                dead_zone_deg: within(&mut draw, 1.0, 10.0),
                lag_ms: within(&mut draw, 1.0, 8.0),
                load_fraction: within(&mut draw, -0.3, 0.3),
                encoder_noise_counts: if noisy { noise } else { 0.0 },
                thermal_drift: thermal,
                ..nominal
            },
        ));
    }
    named
        .into_iter()
        .enumerate()
        .map(|(index, (label, motor))| Member {
            index,
            label,
            motor: MotorParams {
                seed: index as u64 + 1,
                ..motor
            },
        })
        .collect()
}

/// One step on one motor under one controller.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct StepResult {
    /// Signed: from 0 to this.
    pub to_counts: i64,
    pub final_error_counts: i64,
    pub overshoot_counts: i64,
    /// Command to settled within ±1 count for good; None if never.
    pub settle_s: Option<f64>,
    /// `settle_s` over the motor's bound for this travel.
    pub settle_ratio: Option<f64>,
}

/// The profiled move 0 → 36°.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct MoveResult {
    pub final_error_counts: i64,
    pub overshoot_counts: i64,
    /// The on-target report after the profile's end, seconds; None if never.
    pub on_target_after_profile_s: Option<f64>,
}

/// Which targets one controller met on one motor.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Met {
    pub final_error: bool,
    pub overshoot: bool,
    pub settle: bool,
    pub sine: bool,
}

impl Met {
    pub fn all(&self) -> bool {
        self.final_error && self.overshoot && self.settle && self.sine
    }
}

/// Everything one controller did on one motor.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    pub steps: Vec<StepResult>,
    pub profiled: MoveResult,
    pub sine: Tracked,
    /// Worst settle ratio of the 980-count steps; None if one never settled.
    pub settle_ratio_980: Option<f64>,
    pub met: Met,
}

impl Outcome {
    /// The largest |final error| of the steps and the move, counts.
    pub fn worst_error_counts(&self) -> i64 {
        self.steps
            .iter()
            .map(|s| s.final_error_counts)
            .chain([self.profiled.final_error_counts])
            .map(i64::abs)
            .max()
            .unwrap_or(0)
    }

    /// The largest overshoot of the steps and the move, counts.
    pub fn worst_overshoot_counts(&self) -> i64 {
        self.steps
            .iter()
            .map(|s| s.overshoot_counts)
            .chain([self.profiled.overshoot_counts])
            .max()
            .unwrap_or(0)
    }

    /// Every step and the profiled move, each with its travel, counts,
    /// and the targets it missed on `member`.
    fn judged_moves<'a>(
        &'a self,
        member: &'a Member,
    ) -> impl Iterator<Item = (i64, StepMisses)> + 'a {
        let profiled = &self.profiled;
        self.steps
            .iter()
            .map(|s| {
                let missed = member.judge_step(
                    s.to_counts,
                    s.final_error_counts,
                    s.overshoot_counts,
                    s.settle_s,
                );
                (s.to_counts, missed)
            })
            .chain([(
                MOVE_TO_COUNTS,
                member.judge_step(
                    MOVE_TO_COUNTS,
                    profiled.final_error_counts,
                    profiled.overshoot_counts,
                    None,
                ),
            )])
    }

    fn judge(&mut self, member: &Member) {
        self.settle_ratio_980 = self
            .steps
            .iter()
            .filter(|s| s.to_counts.abs() == SETTLE_JUDGED_COUNTS)
            .try_fold(0.0_f64, |worst, s| s.settle_ratio.map(|r| worst.max(r)));
        let missed = self
            .judged_moves(member)
            .map(|(_, missed)| missed)
            .fold(StepMisses::default(), StepMisses::or);
        self.met = Met {
            final_error: !missed.final_error,
            overshoot: !missed.overshoot,
            settle: !missed.settle,
            sine: self
                .sine
                .rms_counts
                .is_some_and(|rms| rms <= SINE_RMS_TARGET_COUNTS),
        };
    }
}

/// One motor under the three controllers.
#[derive(Debug, Clone, Serialize)]
pub struct MemberResult {
    pub member: Member,
    /// The default configuration, the same on every motor.
    pub default: Outcome,
    /// The PID tuned on the nominal motor.
    pub pid: Outcome,
    /// The paper's controller as printed.
    pub paper: Outcome,
}

/// How many motors met each target, for one controller, and where its
/// moves passed their target.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Tally {
    pub final_error: usize,
    pub overshoot: usize,
    pub settle: usize,
    pub sine: usize,
    pub all: usize,
    pub overshoot_by_load: OvershootByLoad,
}

impl Tally {
    fn of<'a>(outcomes: impl Iterator<Item = (&'a Member, &'a Outcome)>) -> Tally {
        outcomes.fold(Tally::default(), |tally, (member, outcome)| {
            let met = outcome.met;
            let mut overshoot_by_load = tally.overshoot_by_load;
            for (travel_counts, missed) in outcome.judged_moves(member) {
                overshoot_by_load.count(member.load_aids(travel_counts), missed.overshoot);
            }
            Tally {
                final_error: tally.final_error + usize::from(met.final_error),
                overshoot: tally.overshoot + usize::from(met.overshoot),
                settle: tally.settle + usize::from(met.settle),
                sine: tally.sine + usize::from(met.sine),
                all: tally.all + usize::from(met.all()),
                overshoot_by_load,
            }
        })
    }
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct Summary {
    pub motors: usize,
    pub default: Tally,
    pub pid: Tally,
    pub paper: Tally,
}

#[derive(Debug, Clone, Serialize)]
pub struct FamilyReport {
    pub seed: u64,
    /// Where inside its first count every rotor started.
    pub start_fraction_of_count: f64,
    pub pid: TunedPid,
    pub members: Vec<MemberResult>,
    pub summary: Summary,
}

/// Every move of the family on `member` under the controller `make` builds.
pub fn outcome<C: PositionController>(
    member: &Member,
    make: impl Fn() -> Result<C, ReproduceError>,
) -> Result<Outcome, ReproduceError> {
    let period_s = f64::from(PERIOD_NS) * 1e-9;
    let mut steps = Vec::new();
    for size in STEPS_COUNTS {
        for to_counts in [size, -size] {
            let ticks = ((member.bound_s(to_counts) + HOLD_AFTER_S) / period_s).ceil() as u64;
            let run = run_step_averaged(
                member.motor,
                make()?,
                PERIOD_NS,
                (0, to_counts),
                ticks,
                member.averaged_readings(),
            )?;
            let settle_s = run.metrics.response_time_s;
            steps.push(StepResult {
                to_counts,
                final_error_counts: run.metrics.final_error_counts,
                overshoot_counts: run.metrics.overshoot_counts,
                settle_s,
                settle_ratio: settle_s.map(|s| s / member.bound_s(to_counts)),
            });
        }
    }
    let limits: MotionLimits = MotionConfig::default()
        .rules(member.motor.counts_per_rev)
        .default;
    let profile_s =
        Profile::to_target(Kinematic::at_rest(0.0), MOVE_TO_COUNTS as f64, &limits).duration_s();
    let ticks = ((profile_s + HOLD_AFTER_S) / period_s).ceil() as u64;
    let motor = MotorParams {
        initial_position_counts: 0,
        ..member.motor
    };
    let (run, _) = run_move_into(
        motor,
        make()?,
        PERIOD_NS,
        (0, MOVE_TO_COUNTS, limits),
        (ticks, false),
        NullSink,
    )?;
    let profiled = MoveResult {
        final_error_counts: run.metrics.final_error_counts,
        overshoot_counts: run.metrics.overshoot_counts,
        on_target_after_profile_s: run.metrics.on_target_after_profile_s,
    };
    let sine = tracking::track(
        member.motor,
        make()?,
        wave(&member.motor, SINE_AMPLITUDE_DEG, SINE_FREQUENCY_HZ),
        false,
    )?;
    let mut outcome = Outcome {
        steps,
        profiled,
        sine: tracked(&sine),
        settle_ratio_980: None,
        met: Met::default(),
    };
    outcome.judge(member);
    Ok(outcome)
}

/// The family drawn with `seed`, each rotor starting
/// `start_fraction_of_count` into its first count ([`MID_COUNT`] unless a
/// run asks otherwise), under `base` (the default configuration, one for
/// all), the PID tuned on the nominal motor, and the paper.
pub fn reproduce(
    base: &ControllerConfig,
    seed: u64,
    start_fraction_of_count: f64,
) -> Result<FamilyReport, ReproduceError> {
    let pid = tune_on_cold_motor(MotorParams::default())?;
    reproduce_with(base, seed, start_fraction_of_count, pid)
}

/// [`reproduce`] with the PID already tuned on the nominal motor.
pub fn reproduce_with(
    base: &ControllerConfig,
    seed: u64,
    start_fraction_of_count: f64,
    pid: TunedPid,
) -> Result<FamilyReport, ReproduceError> {
    let paper = super::paper_controller(base, 2, 1, 1, super::PAPER_KP)?;
    let mut results = Vec::new();
    for mut member in members(seed) {
        member.motor.initial_fraction_of_count = start_fraction_of_count;
        results.push(MemberResult {
            member,
            default: outcome(&member, || Ok(SelfTuningController::new(*base)?))?,
            pid: outcome(&member, || Ok(PidController::new(pid.config())?))?,
            paper: outcome(&member, || Ok(SelfTuningController::new(paper)?))?,
        });
    }
    let summary = Summary {
        motors: results.len(),
        default: Tally::of(results.iter().map(|r| (&r.member, &r.default))),
        pid: Tally::of(results.iter().map(|r| (&r.member, &r.pid))),
        paper: Tally::of(results.iter().map(|r| (&r.member, &r.paper))),
    };
    Ok(FamilyReport {
        seed,
        start_fraction_of_count,
        pid,
        members: results,
        summary,
    })
}

//! Short moves from rest, planned in bursts, for a held target. A burst of
//! drive from rest to rest carries the rotor the sum of the steady speeds
//! its phases drive towards, less a fraction of a count (where the stator
//! catches it), whatever its lag: so a move of up to [`REACH_COUNTS`] is
//! driven as bursts, each the strongest that keeps inside the target's
//! count on nearly all the motors still consistent with what the move has
//! seen, with the drive off between bursts until the rotor rests. So is
//! the last count of any move, once the rotor rests on it.
//!
//! The motors are a grid over the top speed that way, the dead-zone and a
//! load, each speed law v(φ) = A·(sin φ − sin φ_dz)/(1 − sin φ_dz) − load·A
//! (docs/motor-model.md); a burst's travel, read as the counts it moved,
//! strikes out the motors that would have moved otherwise. A reading that
//! goes back (a noisy encoder), an overshoot, or no motor left, hands the
//! move to the law.

/// A held target at most this far from a resting rotor is a short move,
/// counts.
pub const REACH_COUNTS: f64 = 40.0;
/// Before its first burst the reading has stood this many ticks: a
/// reading that changes meanwhile is a noisy one, left to the law.
const START_REST_TICKS: u32 = 10;
/// A rotor the law has left at rest this many ticks a count from its held
/// target (a coast that ended short, a re-drive that went a count past)
/// is planned from there: the law, driven on, creeps through the count
/// and past it. All targets met after 2, 3 or 4 ticks: 134, 134, 135
/// motors on the family and seeds 1-4, 128, 129, 125 on seeds 5-9; from
/// up to 2 counts out after 3 ticks, 127 and 121.
const LAST_COUNT_REST_TICKS: u32 = 3;
/// A burst is chosen so that at least this share of the motors still in
/// the grid stays inside the target's count. Every motor would be too
/// timid: where a load helps the motion, the speed jumps at the dead-zone
/// to the load's share, which a motor with a wide dead-zone never reaches
/// (0.9 and 0.99 did worse on the family).
const SAFE_SHARE: f64 = 0.97;
/// The holding speed, counts per tick, at the low end (a lower one waits
/// longer for rest).
const HOLD_SPEED_COUNTS_PER_TICK: f64 = 0.05;
/// The lag is waited for with this margin on the estimator's.
const LAG_MARGIN: f64 = 1.15;
/// The rest point is aimed this far inside the target's count, counts.
const EDGE_COUNTS: f64 = 0.02;
/// Bursts at the phase limit last up to this many ticks.
const MAX_BURST_TICKS: u32 = 6;
/// The grid's top speeds span the lag estimator's measure this share
/// either way.
const MEASURED_SPAN: f64 = 0.04;
/// sin φ of a phase that drives the top speed.
const FULL_SIN: f64 = 0.999_999;

mod grid;
mod ladder;
mod work;

pub use grid::GRID_WORDS;
use grid::{Axes, FULL_GRID};
use ladder::{Ladder, PHASE_STEP_DEG, RUNGS as MAX_PARTIAL_BURSTS};
use work::{Outcome, RestPass, RestWait, WORDS_PER_TICK, Work};

/// The planner's state between ticks, as plain data (a snapshot holds it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShortMoveState {
    /// The held target the planner has judged, when `target_known`.
    pub target_known: bool,
    pub target_counts: f64,
    /// ±1 while a short move is planned that way; 0 when the law drives.
    pub direction: f64,
    /// The top speed (at 90°) the grid is centred on, counts per tick, and
    /// its span each way, a share of it; 0 for the prior span.
    pub measured_speed: f64,
    pub speed_span: f64,
    /// Which of the grid's motors are still consistent.
    pub feasible: [u64; GRID_WORDS],
    /// The strongest sin φ that has not moved the rotor off its count.
    pub floor_sin: f64,
    /// Where the rotor lies, counts: inside the count read.
    pub position_low: f64,
    pub position_high: f64,
    /// The burst in hand: sin φ, its ticks, the ticks left, where it began.
    pub burst_sin: f64,
    pub burst_ticks: u32,
    pub burst_left: u32,
    pub burst_start_counts: f64,
    /// A burst has ended and its travel is yet to be read.
    pub pending: bool,
    /// Ticks the drive has been off, and the ticks to wait for rest (0
    /// after a burst until the ticks after it have worked them out).
    pub off_ticks: u32,
    pub wait_ticks: u32,
}

impl Default for ShortMoveState {
    fn default() -> Self {
        ShortMoveState {
            target_known: false,
            target_counts: 0.0,
            direction: 0.0,
            measured_speed: 0.0,
            speed_span: 0.0,
            feasible: [0; GRID_WORDS],
            floor_sin: 0.0,
            position_low: 0.0,
            position_high: 0.0,
            burst_sin: 0.0,
            burst_ticks: 0,
            burst_left: 0,
            burst_start_counts: 0.0,
            pending: false,
            off_ticks: 0,
            wait_ticks: 0,
        }
    }
}

/// The planner's passes over its grid, and what it places sin φ with.
#[derive(Debug, Clone, PartialEq)]
struct Passes {
    ladder: Ladder,
    /// The passes under way while the drive is off: the wait for rest
    /// after a burst, and the work towards the next (not in the snapshot:
    /// a restored planner does it again, alike).
    rest: RestPass,
    work: Option<Work>,
}

/// What the rest of the controller knows of the motor this tick.
#[derive(Debug, Clone, Copy)]
pub struct MotorFacts {
    /// The lag estimator's τ, ticks.
    pub lag_ticks: f64,
    /// Top speed at 90° towards positive and negative, counts per tick (0
    /// until measured).
    pub full_speed: [f64; 2],
    pub phase_limit_deg: f64,
    /// Ticks since the reading last changed.
    pub ticks_at_rest: u32,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ShortMove {
    state: ShortMoveState,
    axes: Axes,
    /// 5 KB, on the heap from construction on, so that the controller's
    /// own fields stay close together.
    passes: Box<Passes>,
    /// Grid words a tick works through ahead of need.
    words_per_tick: usize,
    /// Grid words the last tick went through, all passes.
    worked_words: usize,
}

impl Default for ShortMove {
    fn default() -> Self {
        ShortMove {
            state: ShortMoveState::default(),
            axes: Axes::new(0.0, 0.0),
            passes: Box::new(Passes {
                ladder: Ladder::default(),
                rest: RestPass::default(),
                work: None,
            }),
            words_per_tick: WORDS_PER_TICK,
            worked_words: 0,
        }
    }
}

impl ShortMove {
    /// A planner that works through `words_per_tick` of its grid a tick
    /// ahead of need (0: all on the tick that needs it).
    #[cfg(test)]
    fn working_ahead(words_per_tick: usize) -> ShortMove {
        ShortMove {
            words_per_tick,
            ..ShortMove::default()
        }
    }

    /// Grid words (64 motors each) the last tick went through: the
    /// tests' bound on a tick's work.
    #[cfg_attr(not(test), expect(dead_code))]
    pub fn worked_words(&self) -> usize {
        self.worked_words
    }

    pub fn save(&self) -> ShortMoveState {
        self.state
    }

    /// Continues from `state`. A state from a file is not trusted: one
    /// whose numbers are not finite, whose way is not ±1 or 0, whose
    /// burst is not a sin φ in [0, 1] or whose speed is not a positive
    /// one with a span under 1 (or 0 with none) is dropped, and its target
    /// judged afresh. A state it saved comes back unchanged.
    pub fn load(&mut self, state: &ShortMoveState) {
        let numbers = [
            state.target_counts,
            state.measured_speed,
            state.speed_span,
            state.floor_sin,
            state.position_low,
            state.position_high,
            state.burst_sin,
            state.burst_start_counts,
        ];
        let prior = state.measured_speed == 0.0 && state.speed_span == 0.0;
        let measured = state.measured_speed > 0.0 && (0.0..1.0).contains(&state.speed_span);
        let trusted = numbers.iter().all(|number| number.is_finite())
            && [-1.0, 0.0, 1.0].contains(&state.direction)
            && (0.0..=1.0).contains(&state.burst_sin)
            && (prior || measured);
        self.state = if trusted {
            *state
        } else {
            ShortMoveState::default()
        };
        self.axes = Axes::new(self.state.measured_speed, self.state.speed_span);
        self.passes.rest = RestPass::default();
        self.passes.work = None;
    }

    /// The drive went off: a short move under way is dropped, and its
    /// target judged afresh on the next tick.
    pub fn interrupt(&mut self) {
        self.state = ShortMoveState::default();
        self.passes.work = None;
    }

    /// This tick's phase, degrees, while a short move drives the rotor
    /// at `position_counts` to a `held` target at `setpoint_counts`; None
    /// when the law drives.
    pub fn next_phase_deg(
        &mut self,
        position_counts: f64,
        setpoint_counts: f64,
        held: bool,
        facts: &MotorFacts,
    ) -> Option<f64> {
        self.worked_words = 0;
        if !held {
            self.state.target_known = false;
            self.state.direction = 0.0;
            return None;
        }
        let last_count = self.state.direction == 0.0
            && facts.ticks_at_rest >= LAST_COUNT_REST_TICKS
            && (setpoint_counts - position_counts).abs() == 1.0;
        if !self.state.target_known || self.state.target_counts != setpoint_counts || last_count {
            self.start(position_counts, setpoint_counts, facts);
        }
        if self.state.direction == 0.0 {
            return None;
        }
        let phase = self.drive(position_counts, facts);
        if phase.is_none() {
            self.state.direction = 0.0;
        }
        phase
    }

    fn start(&mut self, position_counts: f64, setpoint_counts: f64, facts: &MotorFacts) {
        self.passes.work = None;
        let error = setpoint_counts - position_counts;
        let judged = ShortMoveState {
            target_known: true,
            target_counts: setpoint_counts,
            ..ShortMoveState::default()
        };
        if error == 0.0 || error.abs() > REACH_COUNTS || !error.is_finite() {
            self.state = judged;
            return;
        }
        let direction = error.signum();
        // The lag estimator's: 0 until measured, never negative.
        let measured_speed = facts.full_speed[usize::from(direction < 0.0)];
        self.state = ShortMoveState {
            direction,
            measured_speed,
            speed_span: if measured_speed > 0.0 {
                MEASURED_SPAN
            } else {
                0.0
            },
            feasible: FULL_GRID,
            position_low: position_counts,
            position_high: position_counts + 1.0,
            off_ticks: facts.ticks_at_rest,
            wait_ticks: START_REST_TICKS,
            ..judged
        };
        self.axes = Axes::new(self.state.measured_speed, self.state.speed_span);
    }

    /// None hands the move to the law.
    fn drive(&mut self, position_counts: f64, facts: &MotorFacts) -> Option<f64> {
        let limit_deg = facts.phase_limit_deg.clamp(0.0, 90.0);
        if self.state.burst_left > 0 {
            self.state.burst_left -= 1;
            if self.state.burst_left == 0 {
                // The wait is worked out over the next ticks, with the
                // drive off: a burst's first tick already plans it.
                self.state.pending = true;
                self.state.off_ticks = 0;
                self.state.wait_ticks = 0;
                self.passes.rest = RestPass::default();
            }
            let phase_deg = self.state.burst_sin.asin().to_degrees().min(limit_deg);
            return Some(self.state.direction * phase_deg);
        }
        let moved = facts.ticks_at_rest == 0;
        // Between bursts the rotor goes only the burst's way, and before
        // the first not at all: else the reading is noisy.
        if moved {
            let back = !self.state.pending
                || (position_counts - self.state.burst_start_counts) * self.state.direction < 0.0;
            if back {
                return None;
            }
        }
        self.state.off_ticks = self.state.off_ticks.saturating_add(1);
        let mut budget = self.words_per_tick;
        if self.state.pending && self.state.wait_ticks == 0 {
            let wait = self.rest_wait(facts.lag_ticks, &mut budget);
            // The motors seen so far keep the drive off this tick, or the
            // rest of them is needed to tell.
            let wait = match wait {
                RestWait::AtLeast(ticks) if ticks <= self.state.off_ticks => {
                    self.rest_wait(facts.lag_ticks, &mut { usize::MAX })
                }
                wait => wait,
            };
            if let RestWait::Known(ticks) = wait {
                self.state.wait_ticks = ticks;
            }
        }
        let state = &self.state;
        let waiting = (state.pending && state.wait_ticks == 0)
            || state.off_ticks < state.wait_ticks
            || facts.ticks_at_rest < 2;
        if waiting {
            // Ahead for the reading that stands, a slice of the grid.
            if !moved && budget > 0 {
                self.work_towards_burst(position_counts, limit_deg, &mut budget);
            }
            return Some(0.0);
        }
        let outcome = self.work_towards_burst(position_counts, limit_deg, &mut { usize::MAX });
        let work = self.passes.work.take()?;
        self.state = ShortMoveState {
            off_ticks: self.state.off_ticks,
            wait_ticks: self.state.wait_ticks,
            ..work.state
        };
        self.axes = work.axes;
        let Some(Outcome::Burst(burst)) = outcome else {
            return None;
        };
        let state = &mut self.state;
        state.burst_sin = burst.sin;
        state.burst_ticks = burst.ticks;
        state.burst_left = burst.ticks;
        state.burst_start_counts = position_counts;
        self.drive(position_counts, facts)
    }

    /// The wait for rest after the burst, from up to `budget` more words.
    fn rest_wait(&mut self, lag_ticks: f64, budget: &mut usize) -> RestWait {
        let before = *budget;
        let wait = self
            .passes
            .rest
            .advance(&self.state, &self.axes, lag_ticks, budget);
        self.worked_words += before - *budget;
        wait
    }

    /// Works up to `budget` words towards the next burst from a rest on
    /// `reading` (afresh if the work under way was for another); the
    /// outcome once done.
    fn work_towards_burst(
        &mut self,
        reading: f64,
        limit_deg: f64,
        budget: &mut usize,
    ) -> Option<Outcome> {
        let passes = &mut *self.passes;
        let work = match &mut passes.work {
            Some(work) if work.is_for(reading, limit_deg) => work,
            work => work.insert(Work::new(reading, limit_deg, &self.state, &self.axes)),
        };
        let before = *budget;
        let outcome = work.advance(&passes.ladder, budget);
        self.worked_words += before - *budget;
        outcome
    }
}

/// The partial phases tried below a phase limit of `limit_deg`.
fn partial_bursts(limit_deg: f64) -> usize {
    ((limit_deg / PHASE_STEP_DEG).floor() as usize).min(MAX_PARTIAL_BURSTS)
}

#[cfg(test)]
mod tests;

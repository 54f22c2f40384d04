//! The planner's three passes over its grid of motors (the wait for rest
//! after a burst; what the burst's travel rules out; the next burst), each
//! resumable a slice of the grid at a time. The drive is off between
//! bursts while the rotor comes to rest, so the passes are worked through
//! then, a few words a tick for the reading that stands, and the tick the
//! wait ends finishes what is left: over 4032 motors twice in that one
//! tick it cost 50–90 µs, against the law's tick of 0.2 µs.

use super::grid::{Axes, Burst, FULL_GRID, GRID_WORDS, HOLD_LOSS_COUNTS, for_each_cell_in};
use super::ladder::{Ladder, RUNGS, rung_sin};
use super::{
    EDGE_COUNTS, FULL_SIN, HOLD_SPEED_COUNTS_PER_TICK, LAG_MARGIN, MAX_BURST_TICKS, SAFE_SHARE,
    ShortMoveState, partial_bursts,
};

/// Words of the grid (64 motors each) a tick works through ahead of need.
pub const WORDS_PER_TICK: usize = 16;

/// The histogram of the plan: each motor's strongest safe burst, one
/// more slot for none.
const BURSTS: usize = RUNGS + MAX_BURST_TICKS as usize + 1;

/// Words from `next` up to `budget` of them: the range to work through
/// now, and where the next slice starts.
fn slice(next: usize, budget: &mut usize) -> std::ops::Range<usize> {
    let end = next.saturating_add(*budget).min(GRID_WORDS);
    *budget -= end - next;
    next..end
}

/// The wait for rest after the burst in hand, worked out over the grid.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RestPass {
    next_word: usize,
    /// The fastest steady speed of the motors so far at the burst's sin φ.
    fastest: f64,
}

impl RestPass {
    /// Works through up to `budget` words (all of them when `all`): the
    /// ticks the drive stays off after the burst, until the fastest
    /// motor's speed has decayed to the holding speed, once every motor is
    /// seen; before, the wait the motors seen so far need, which the rest
    /// can only lengthen.
    pub fn advance(
        &mut self,
        state: &ShortMoveState,
        axes: &Axes,
        lag_ticks: f64,
        budget: &mut usize,
    ) -> RestWait {
        let words = slice(self.next_word, budget);
        self.next_word = words.end;
        for_each_cell_in(&state.feasible, words, |cell| {
            self.fastest = self.fastest.max(axes.speed(cell, state.burst_sin));
        });
        let lag = lag_ticks.max(1.0) * LAG_MARGIN;
        let gained = 1.0 - (-f64::from(state.burst_ticks) / lag).exp();
        let fastest = self.fastest * (1.0 + axes.speed_tolerance) * gained;
        let ticks = if fastest <= HOLD_SPEED_COUNTS_PER_TICK {
            2
        } else {
            (lag * (fastest / HOLD_SPEED_COUNTS_PER_TICK).ln()).ceil() as u32 + 2
        };
        if self.next_word < GRID_WORDS {
            RestWait::AtLeast(ticks)
        } else {
            RestWait::Known(ticks)
        }
    }
}

/// The wait for rest after a burst, ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RestWait {
    Known(u32),
    /// Some motors not yet seen.
    AtLeast(u32),
}

/// What the work ends in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// The next burst.
    Burst(Burst),
    /// The law's: no motor is left, or the rotor is on or past the target.
    Law,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    /// What the burst's travel rules out, and where the rotor lies.
    Learn,
    Plan,
    Done(Outcome),
}

/// From a reading at rest to the next burst: what the last burst's
/// travel says (after a burst), then the plan, on a copy of the planner's
/// state that becomes the planner's once done.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Work {
    /// The reading and the phase limit the work is for.
    reading: f64,
    limit_deg: f64,
    /// The planner's state and axes as the work leaves them.
    pub state: ShortMoveState,
    pub axes: Axes,
    stage: Stage,
    next_word: usize,
    feasible: [u64; GRID_WORDS],
    shortest: f64,
    longest: f64,
    strongest: [u32; BURSTS],
    all: u32,
}

impl Work {
    /// Work for `reading` on `state`: from what the burst's travel says if
    /// one is `pending`, else from the plan.
    pub fn new(reading: f64, limit_deg: f64, state: &ShortMoveState, axes: &Axes) -> Work {
        Work {
            reading,
            limit_deg,
            state: *state,
            axes: *axes,
            stage: if state.pending {
                Stage::Learn
            } else {
                Stage::Plan
            },
            next_word: 0,
            feasible: [0; GRID_WORDS],
            shortest: f64::INFINITY,
            longest: f64::NEG_INFINITY,
            strongest: [0; BURSTS],
            all: 0,
        }
    }

    /// Whether this is the work for `reading` under `limit_deg`.
    pub fn is_for(&self, reading: f64, limit_deg: f64) -> bool {
        self.reading == reading && self.limit_deg == limit_deg
    }

    /// Works through up to `budget` words; the outcome once all are done.
    pub fn advance(&mut self, ladder: &Ladder, budget: &mut usize) -> Option<Outcome> {
        loop {
            match self.stage {
                Stage::Done(outcome) => return Some(outcome),
                _ if *budget == 0 => return None,
                Stage::Learn => self.learn(budget),
                Stage::Plan => self.plan(ladder, budget),
            }
        }
    }

    /// Where the reading says the rotor went, from `[low, high)` the
    /// burst's way into the count read: its least and most travel.
    fn travel_bounds(&self) -> (f64, f64) {
        let (state, reading) = (&self.state, self.reading);
        let (low, high) = (state.position_low, state.position_high);
        if state.direction > 0.0 {
            (reading - high, reading + 1.0 - low)
        } else {
            (low - (reading + 1.0), high - reading)
        }
    }

    /// Strikes out the motors the burst's travel rules out and places the
    /// rotor; on to the plan, or the law's when none is left.
    fn learn(&mut self, budget: &mut usize) {
        let burst = Burst {
            sin: self.state.burst_sin,
            ticks: self.state.burst_ticks,
        };
        let (least, most) = self.travel_bounds();
        let words = slice(self.next_word, budget);
        self.next_word = words.end;
        let axes = self.axes;
        for_each_cell_in(&self.state.feasible, words, |cell| {
            let (rested, travel) = axes.travel(cell, burst);
            if travel > least && rested < most {
                self.feasible[cell / 64] |= 1 << (cell % 64);
                self.shortest = self.shortest.min(rested);
                self.longest = self.longest.max(travel);
            }
        });
        if self.next_word < GRID_WORDS {
            return;
        }
        self.state.pending = false;
        if self.shortest > self.longest {
            self.stage = Stage::Done(Outcome::Law);
            return;
        }
        let (state, reading) = (self.state, self.reading);
        let (low, high) = (state.position_low, state.position_high);
        let (from, to) = if state.direction > 0.0 {
            (low + self.shortest, high + self.longest)
        } else {
            (low - self.longest, high - self.shortest)
        };
        let (low, high) = (from.max(reading), to.min(reading + 1.0));
        self.state.feasible = self.feasible;
        (self.state.position_low, self.state.position_high) = if low < high {
            (low, high)
        } else {
            (reading, reading + 1.0)
        };
        self.state.floor_sin = if reading == state.burst_start_counts && burst.ticks == 1 {
            state.floor_sin.max(burst.sin)
        } else {
            0.0
        };
        // A burst at 90° measures the top speed whatever the dead-zone and
        // load: the prior's coarse speeds give way to a fine grid over what
        // it allows, every dead-zone and load again.
        if state.measured_speed == 0.0 && burst.sin >= FULL_SIN {
            let ticks = f64::from(burst.ticks);
            let (slowest, fastest) = (least.max(0.0) / ticks, (most + HOLD_LOSS_COUNTS) / ticks);
            if slowest > 0.0 && fastest > slowest {
                self.state.measured_speed = (slowest + fastest) / 2.0;
                self.state.speed_span = (fastest - slowest) / (fastest + slowest);
                self.state.feasible = FULL_GRID;
                self.axes = Axes::new(self.state.measured_speed, self.state.speed_span);
            }
        }
        self.next_word = 0;
        self.stage = Stage::Plan;
    }

    /// The strongest burst above the floor that keeps inside the
    /// target's count on [`SAFE_SHARE`] of the grid's motors, or the
    /// weakest above it if none does (those at the limit for 2 ticks and
    /// more always are): each motor's strongest safe burst, from its speed
    /// law inverted, into a histogram over the bursts. At rest on the
    /// target the move is done: holding it is the law's (the drive off
    /// there too), whose estimator then sees the rest; past it, an
    /// overshoot, the law's too.
    fn plan(&mut self, ladder: &Ladder, budget: &mut usize) {
        let state = &self.state;
        let towards = (state.target_counts - self.reading) * state.direction > 0.0;
        if !towards {
            self.stage = Stage::Done(Outcome::Law);
            return;
        }
        let allowed = if state.direction > 0.0 {
            state.target_counts + 1.0 - state.position_high
        } else {
            state.position_low - state.target_counts
        } - EDGE_COUNTS;
        let limit_deg = self.limit_deg;
        let partial = partial_bursts(limit_deg);
        let limit_sin = limit_deg.to_radians().sin();
        let axes = self.axes;
        let fastest_safe = allowed / (1.0 + axes.speed_tolerance);
        let words = slice(self.next_word, budget);
        self.next_word = words.end;
        for_each_cell_in(&self.state.feasible, words, |cell| {
            self.all += 1;
            let at_limit = axes.speed(cell, limit_sin);
            let index = if at_limit * 2.0 <= fastest_safe {
                // Positive: the cast floors it (a call to floor cost more
                // than the rest of the motor's plan).
                let ticks = if at_limit > 0.0 {
                    (fastest_safe / at_limit).min(f64::from(MAX_BURST_TICKS)) as usize
                } else {
                    MAX_BURST_TICKS as usize
                };
                Some(partial + ticks - 2)
            } else if at_limit <= fastest_safe {
                partial.checked_sub(1)
            } else {
                let sin = axes.fastest_sin(cell, fastest_safe);
                ladder.count_at_most(sin, partial).checked_sub(1)
            };
            self.strongest[index.map_or(0, |index| index + 1)] += 1;
        });
        if self.next_word < GRID_WORDS {
            return;
        }
        // From the strongest down, the first that enough motors allow.
        let first = ladder
            .sins(partial)
            .iter()
            .position(|&sin| sin > self.state.floor_sin)
            .unwrap_or(partial);
        let count = partial + MAX_BURST_TICKS as usize - 1;
        let needed = SAFE_SHARE * f64::from(self.all);
        let mut allowing = 0u32;
        let mut chosen = None;
        for index in (first..count).rev() {
            allowing += self.strongest[index + 1];
            if f64::from(allowing) >= needed {
                chosen = Some(index);
                break;
            }
        }
        let burst = burst(chosen.unwrap_or(first), partial, limit_deg);
        self.stage = Stage::Done(Outcome::Burst(burst));
    }
}

/// The bursts to choose from, weakest first: one tick at each partial
/// phase in [`super::ladder::PHASE_STEP_DEG`] steps up to the limit
/// (`partial` of them), then the limit for 2 ticks up to
/// [`MAX_BURST_TICKS`]; an index past the last is the last.
pub fn burst(index: usize, partial: usize, limit_deg: f64) -> Burst {
    if index < partial {
        return Burst {
            sin: rung_sin(index),
            ticks: 1,
        };
    }
    Burst {
        sin: limit_deg.to_radians().sin(),
        ticks: ((index - partial + 2) as u32).min(MAX_BURST_TICKS),
    }
}

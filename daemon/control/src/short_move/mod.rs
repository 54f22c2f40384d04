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
/// Partial phases are tried this far apart, degrees, up to the limit.
const PHASE_STEP_DEG: f64 = 0.5;
const MAX_PARTIAL_BURSTS: usize = 180;
/// The grid's top speeds span the lag estimator's measure this share
/// either way.
const MEASURED_SPAN: f64 = 0.04;
/// sin φ of a phase that drives the top speed.
const FULL_SIN: f64 = 0.999_999;

mod grid;

pub use grid::GRID_WORDS;
use grid::{Axes, Burst, FULL_GRID, HOLD_LOSS_COUNTS, for_each_cell};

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
    /// Ticks the drive has been off, and the ticks to wait for rest.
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

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShortMove {
    state: ShortMoveState,
    axes: Axes,
}

impl Default for ShortMove {
    fn default() -> Self {
        ShortMove {
            state: ShortMoveState::default(),
            axes: Axes::new(0.0, 0.0),
        }
    }
}

impl ShortMove {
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
    }

    /// The drive went off: a short move under way is dropped, and its
    /// target judged afresh on the next tick.
    pub fn interrupt(&mut self) {
        self.state = ShortMoveState::default();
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
                self.state.pending = true;
                self.state.off_ticks = 0;
                self.state.wait_ticks = self.rest_wait(facts.lag_ticks);
            }
            let phase_deg = self.state.burst_sin.asin().to_degrees().min(limit_deg);
            return Some(self.state.direction * phase_deg);
        }
        let state = &mut self.state;
        let moved = facts.ticks_at_rest == 0;
        // Between bursts the rotor goes only the burst's way, and before
        // the first not at all: else the reading is noisy.
        if moved {
            let back = !state.pending
                || (position_counts - state.burst_start_counts) * state.direction < 0.0;
            if back {
                return None;
            }
        }
        state.off_ticks = state.off_ticks.saturating_add(1);
        if state.off_ticks < state.wait_ticks || facts.ticks_at_rest < 2 {
            return Some(0.0);
        }
        if state.pending {
            state.pending = false;
            if !self.learn(position_counts) {
                return None;
            }
        }
        let remaining = self.state.target_counts - position_counts;
        // At rest on the target the move is done: holding it is the law's
        // (the drive off there too), whose estimator then sees the rest;
        // past it, an overshoot, the law's too.
        let towards = remaining * self.state.direction > 0.0;
        if !towards {
            return None;
        }
        let burst = self.plan(limit_deg);
        let state = &mut self.state;
        state.burst_sin = burst.sin;
        state.burst_ticks = burst.ticks;
        state.burst_left = burst.ticks;
        state.burst_start_counts = position_counts;
        self.drive(position_counts, facts)
    }

    /// The bursts to choose from, weakest first: one tick at each partial
    /// phase in [`PHASE_STEP_DEG`] steps up to the limit (`partial` of
    /// them), then the limit for 2 ticks up to [`MAX_BURST_TICKS`]; an
    /// index past the last is the last.
    fn burst(index: usize, partial: usize, limit_deg: f64) -> Burst {
        if index < partial {
            return Burst {
                sin: partial_sin(index),
                ticks: 1,
            };
        }
        Burst {
            sin: limit_deg.to_radians().sin(),
            ticks: ((index - partial + 2) as u32).min(MAX_BURST_TICKS),
        }
    }

    /// The strongest burst above the floor that keeps inside the
    /// target's count on [`SAFE_SHARE`] of the grid's motors, or the
    /// weakest above it if none does (those at the limit for 2 ticks and
    /// more always are). One pass: each motor's strongest safe burst, from
    /// its speed law inverted, into a histogram over the bursts.
    fn plan(&self, limit_deg: f64) -> Burst {
        let state = &self.state;
        let allowed = if state.direction > 0.0 {
            state.target_counts + 1.0 - state.position_high
        } else {
            state.position_low - state.target_counts
        } - EDGE_COUNTS;
        let partial = partial_bursts(limit_deg);
        let mut sins = [0.0; MAX_PARTIAL_BURSTS];
        for (index, sin) in sins.iter_mut().enumerate().take(partial) {
            *sin = partial_sin(index);
        }
        let sins = &sins[..partial];
        let count = partial + MAX_BURST_TICKS as usize - 1;
        let first = sins
            .iter()
            .position(|&sin| sin > state.floor_sin)
            .unwrap_or(partial);
        // strongest[i + 1]: the motors whose strongest safe burst is i.
        let mut strongest = [0u32; MAX_PARTIAL_BURSTS + MAX_BURST_TICKS as usize + 1];
        let limit_sin = limit_deg.to_radians().sin();
        let fastest_safe = allowed / (1.0 + self.axes.speed_tolerance);
        let mut all = 0u32;
        for_each_cell(&self.state.feasible, |cell| {
            all += 1;
            let at_limit = self.axes.speed(cell, limit_sin);
            let index = if at_limit * 2.0 <= fastest_safe {
                let ticks = if at_limit > 0.0 {
                    (fastest_safe / at_limit)
                        .floor()
                        .min(f64::from(MAX_BURST_TICKS)) as usize
                } else {
                    MAX_BURST_TICKS as usize
                };
                Some(partial + ticks - 2)
            } else if at_limit <= fastest_safe {
                partial.checked_sub(1)
            } else {
                let sin = self.axes.fastest_sin(cell, fastest_safe);
                sins.partition_point(|&candidate| candidate <= sin)
                    .checked_sub(1)
            };
            strongest[index.map_or(0, |index| index + 1)] += 1;
        });
        // From the strongest down, the first that enough motors allow.
        let needed = SAFE_SHARE * f64::from(all);
        let mut allowing = 0u32;
        let mut chosen = None;
        for index in (first..count).rev() {
            allowing += strongest[index + 1];
            if f64::from(allowing) >= needed {
                chosen = Some(index);
                break;
            }
        }
        Self::burst(chosen.unwrap_or(first), partial, limit_deg)
    }

    /// Ticks the drive stays off after the burst in hand, for the rotor to
    /// come to rest: until the fastest motor's speed has decayed to the
    /// holding speed.
    fn rest_wait(&self, lag_ticks: f64) -> u32 {
        let lag = lag_ticks.max(1.0) * LAG_MARGIN;
        let burst = Burst {
            sin: self.state.burst_sin,
            ticks: self.state.burst_ticks,
        };
        let gained = 1.0 - (-f64::from(burst.ticks) / lag).exp();
        let mut fastest: f64 = 0.0;
        for_each_cell(&self.state.feasible, |cell| {
            fastest = fastest.max(self.axes.speed(cell, burst.sin));
        });
        let fastest = fastest * (1.0 + self.axes.speed_tolerance) * gained;
        if fastest <= HOLD_SPEED_COUNTS_PER_TICK {
            return 2;
        }
        (lag * (fastest / HOLD_SPEED_COUNTS_PER_TICK).ln()).ceil() as u32 + 2
    }

    /// Strikes out the motors the burst's travel rules out and places the
    /// rotor; false when none is left.
    fn learn(&mut self, reading: f64) -> bool {
        let state = self.state;
        let burst = Burst {
            sin: state.burst_sin,
            ticks: state.burst_ticks,
        };
        let (low, high) = (state.position_low, state.position_high);
        // From [low, high) into the count read, the burst's way.
        let (least, most) = if state.direction > 0.0 {
            (reading - high, reading + 1.0 - low)
        } else {
            (low - (reading + 1.0), high - reading)
        };
        let mut feasible = [0u64; GRID_WORDS];
        let (mut shortest, mut longest) = (f64::INFINITY, f64::NEG_INFINITY);
        for_each_cell(&self.state.feasible, |cell| {
            let (rested, travel) = self.axes.travel(cell, burst);
            if travel > least && rested < most {
                feasible[cell / 64] |= 1 << (cell % 64);
                shortest = shortest.min(rested);
                longest = longest.max(travel);
            }
        });
        if shortest > longest {
            return false;
        }
        let (from, to) = if state.direction > 0.0 {
            (low + shortest, high + longest)
        } else {
            (low - longest, high - shortest)
        };
        let (low, high) = (from.max(reading), to.min(reading + 1.0));
        self.state.feasible = feasible;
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
        true
    }
}

/// sin φ of the partial burst `index`: (index + 1)·[`PHASE_STEP_DEG`].
fn partial_sin(index: usize) -> f64 {
    ((index + 1) as f64 * PHASE_STEP_DEG).to_radians().sin()
}

/// The partial phases tried below a phase limit of `limit_deg`.
fn partial_bursts(limit_deg: f64) -> usize {
    ((limit_deg / PHASE_STEP_DEG).floor() as usize).min(MAX_PARTIAL_BURSTS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drive::DriveCommand;
    use crate::motor::{MotorParams, SimulatedMotor};

    const PERIOD_S: f64 = 1.024e-3;

    /// A planner that knows nothing of the motor yet, on a 90° limit.
    fn facts(ticks_at_rest: u32) -> MotorFacts {
        MotorFacts {
            lag_ticks: 8.0,
            full_speed: [0.0; 2],
            phase_limit_deg: 90.0,
            ticks_at_rest,
        }
    }

    /// Drives `motor` from rest `travel_counts` away for a second with the
    /// planner alone (the law's ticks counted, not driven): the readings,
    /// and the ticks the law would have had off the target (on it, at
    /// rest, holding is the law's).
    fn short_move(params: MotorParams, travel_counts: f64) -> (Vec<f64>, usize) {
        let mut motor = SimulatedMotor::new(params).unwrap();
        let mut planner = ShortMove::default();
        let start = motor.encoder_counts() as f64;
        let (mut readings, mut law_ticks, mut ticks_at_rest) = (vec![start], 0, 1);
        for _ in 0..1000 {
            let reading = motor.encoder_counts() as f64;
            if reading != *readings.last().unwrap() {
                ticks_at_rest = 0;
            } else {
                ticks_at_rest += 1;
            }
            readings.push(reading);
            let phase_deg = planner
                .next_phase_deg(reading, start + travel_counts, true, &facts(ticks_at_rest))
                .unwrap_or_else(|| {
                    law_ticks += usize::from(reading != start + travel_counts);
                    0.0
                });
            let drive = DriveCommand {
                enabled: true,
                phase_deg,
            };
            motor.advance(PERIOD_S, drive);
        }
        (readings, law_ticks)
    }

    #[test]
    fn a_short_move_ends_in_the_target_count_without_passing_it() {
        let nominal = MotorParams::default();
        let motors = [
            nominal,
            MotorParams {
                max_speed_deg_per_s: 300.0,
                dead_zone_deg: 1.0,
                lag_ms: 1.0,
                ..nominal
            },
            MotorParams {
                max_speed_deg_per_s: 100.0,
                dead_zone_deg: 10.0,
                ..nominal
            },
            MotorParams {
                lag_ms: 8.0,
                ..nominal
            },
            MotorParams {
                load_fraction: 0.3,
                ..nominal
            },
            MotorParams {
                load_fraction: -0.3,
                ..nominal
            },
        ];
        for params in motors {
            // Where a load helps by 30 %, the speed jumps at the dead-zone
            // to 1.4 counts a tick: the last count cannot be planned.
            let travels: &[f64] = if params.load_fraction == 0.0 {
                &[20.0, -20.0, 3.0, -1.0, 40.0]
            } else {
                &[20.0, -20.0, 40.0, -40.0]
            };
            for &travel in travels {
                let (readings, law_ticks) = short_move(params, travel);
                let target = readings[0] + travel;
                let passed = readings
                    .iter()
                    .any(|&reading| (reading - target) * travel.signum() > 0.0);
                assert_eq!(law_ticks, 0, "{params:?} {travel}");
                assert!(!passed, "{params:?} {travel}: {readings:?}");
                assert_eq!(readings.last(), Some(&target), "{params:?} {travel}");
            }
        }
    }

    #[test]
    fn a_reading_that_goes_back_a_long_move_or_the_drive_off_is_the_laws() {
        let mut planner = ShortMove::default();
        // At rest long enough, 20 counts to go: the first burst.
        assert_eq!(
            planner.next_phase_deg(0.0, 20.0, true, &facts(50)),
            Some(90.0)
        );
        // Off for the rest after it; a reading back behind the start is noise.
        assert_eq!(
            planner.next_phase_deg(3.0, 20.0, true, &facts(0)),
            Some(0.0)
        );
        assert_eq!(planner.next_phase_deg(-1.0, 20.0, true, &facts(0)), None);
        assert_eq!(planner.next_phase_deg(-1.0, 20.0, true, &facts(1)), None);
        // A new target further than the reach, or a moving reference.
        assert_eq!(planner.next_phase_deg(0.0, 41.0, true, &facts(50)), None);
        assert_eq!(planner.next_phase_deg(0.0, 20.0, false, &facts(50)), None);
        // The drive off in the middle: the target is judged afresh, a
        // rotor still moving then is the law's, one at rest planned anew.
        let mut planner = ShortMove::default();
        assert_eq!(
            planner.next_phase_deg(0.0, 20.0, true, &facts(50)),
            Some(90.0)
        );
        planner.interrupt();
        assert_eq!(planner.next_phase_deg(2.0, 20.0, true, &facts(0)), None);
        planner.interrupt();
        assert_eq!(
            planner.next_phase_deg(3.0, 20.0, true, &facts(50)),
            Some(90.0)
        );
        // A reading that changes before the first burst.
        let mut planner = ShortMove::default();
        assert_eq!(
            planner.next_phase_deg(0.0, 20.0, true, &facts(1)),
            Some(0.0)
        );
        assert_eq!(planner.next_phase_deg(1.0, 20.0, true, &facts(0)), None);
    }

    #[test]
    fn a_state_from_a_file_that_cannot_be_is_dropped() {
        let mut planner = ShortMove::default();
        planner.next_phase_deg(0.0, 20.0, true, &facts(50));
        let planned = planner.save();
        for bad in [
            ShortMoveState {
                burst_sin: 2.0,
                ..planned
            },
            ShortMoveState {
                position_high: f64::NAN,
                ..planned
            },
            ShortMoveState {
                direction: 0.5,
                ..planned
            },
            ShortMoveState {
                measured_speed: 4.0,
                speed_span: 1.5,
                ..planned
            },
        ] {
            let mut loaded = ShortMove::default();
            loaded.load(&bad);
            assert_eq!(loaded.save(), ShortMoveState::default(), "{bad:?}");
        }
        let mut loaded = ShortMove::default();
        loaded.load(&planned);
        assert_eq!(loaded.save(), planned);
    }

    #[test]
    fn a_loaded_planner_continues_exactly() {
        let params = MotorParams {
            load_fraction: -0.2,
            ..MotorParams::default()
        };
        let mut motor = SimulatedMotor::new(params).unwrap();
        let mut planner = ShortMove::default();
        let mut copy = None::<ShortMove>;
        let mut ticks_at_rest = 1;
        let mut last = motor.encoder_counts() as f64;
        for tick in 0..400 {
            let reading = motor.encoder_counts() as f64;
            ticks_at_rest = if reading == last {
                ticks_at_rest + 1
            } else {
                0
            };
            last = reading;
            let phase = planner.next_phase_deg(reading, 25.0, true, &facts(ticks_at_rest));
            if let Some(copied) = &mut copy {
                let again = copied.next_phase_deg(reading, 25.0, true, &facts(ticks_at_rest));
                assert_eq!(again, phase, "tick {tick}");
            }
            if tick == 120 {
                // Mid-move, with motors struck out.
                assert!(planner.save().feasible != FULL_GRID);
                let mut loaded = ShortMove::default();
                loaded.load(&planner.save());
                copy = Some(loaded);
            }
            let drive = DriveCommand {
                enabled: true,
                phase_deg: phase.unwrap_or(0.0),
            };
            motor.advance(PERIOD_S, drive);
        }
        assert_eq!(copy.map(|copied| copied.save()), Some(planner.save()));
    }
}

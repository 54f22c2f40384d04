//! The motor's speed lag τ, measured from the motor itself: when the drive
//! goes from rest straight to its phase limit, the rotor's position ends up
//! on a straight line at the top speed, τ behind where a motor without lag
//! would be. The identified model cannot give τ: at the phase limit its
//! input stops changing and the estimator's pole drifts (0.3 where the
//! motor's is 0.88). The same line gives the rotor's top speed each way,
//! which says how far a tick of drive at a given phase will carry it.

/// Until a run has been measured: the long end of the motors usm is
/// tuned for (8 ms), so that braking starts early rather than late.
pub const PRIOR_LAG_TICKS: f64 = 8.0;
/// The line's speed is taken between these ticks of a run (by then a lag
/// of up to 8 ticks has died out to 1 %).
const LINE_FROM_TICK: u32 = 40;
const LINE_TO_TICK: u32 = 96;
/// From this tick of a run on, the line so far gives the lag and the top
/// speed, refined each tick to the run's end: a fast motor's 980-count
/// step reaches its brake before tick 96 (a 380°/s motor braked at tick
/// 89 on the 8 ms prior, its lag 5.4 ms, and came to rest 35 counts
/// short). 56–72 did alike on the family.
const PROVISIONAL_FROM_TICK: u32 = 72;
/// A run starts from rest: no more than this many counts moved over the
/// controller's history (encoder noise moves a resting rotor's reading).
const REST_COUNTS: f64 = 2.0;
/// Below this line speed, counts per tick, a run says nothing about τ.
const MIN_LINE_SPEED: f64 = 0.5;
/// An estimate past this is not believed (a stalled or loaded run).
const MAX_LAG_TICKS: f64 = 40.0;
/// The longest lag whose run has died out to 1 % by `LINE_FROM_TICK`
/// (40 / ln 100): past it the line runs below the top speed and the lag
/// comes out short, so neither is good enough to aim a coast with.
const SETTLED_LINE_LAG_TICKS: f64 = 8.7;

/// A lag estimator's state, to continue from later.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LagState {
    pub lag_ticks: f64,
    /// Ticks since the run began at the phase limit; none when no run is on.
    pub run_ticks: Option<u32>,
    /// Where the run began, and where it was at `LINE_FROM_TICK`.
    pub run_start_counts: f64,
    pub run_line_counts: f64,
    /// The sign of the run's phase.
    pub run_direction: f64,
    /// The line's speed scaled to a phase of 90°, counts per tick, towards
    /// positive and towards negative (a load makes them differ); 0 until
    /// a run that way has been measured.
    pub full_speed_counts_per_tick: [f64; 2],
}

impl Default for LagState {
    fn default() -> Self {
        LagState {
            lag_ticks: PRIOR_LAG_TICKS,
            run_ticks: None,
            run_start_counts: 0.0,
            run_line_counts: 0.0,
            run_direction: 0.0,
            full_speed_counts_per_tick: [0.0; 2],
        }
    }
}

/// Its whole state is [`LagState`]: saving copies it, loading copies it
/// within what the estimator gives ([`LagEstimator::load`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LagEstimator {
    state: LagState,
}

impl LagEstimator {
    /// τ in ticks: measured, or [`PRIOR_LAG_TICKS`] before any run.
    pub fn lag_ticks(&self) -> f64 {
        self.state.lag_ticks
    }

    /// One tick: `y_recent` holds y(k), y(k−1), …; `phase_deg` is the phase
    /// applied from this tick on, `phase_limit_deg` its limit.
    pub fn observe(&mut self, y_recent: &[f64], phase_deg: f64, phase_limit_deg: f64) {
        let Some(&now) = y_recent.first() else {
            return;
        };
        if let Some(ticks) = self.state.run_ticks {
            // y(k) is the outcome of phases all at the limit so far.
            let ticks = ticks + 1;
            self.state.run_ticks = Some(ticks);
            if ticks == LINE_FROM_TICK {
                self.state.run_line_counts = now;
            }
            if ticks == LINE_TO_TICK {
                self.finish_run(now, phase_limit_deg);
            } else if ticks >= PROVISIONAL_FROM_TICK {
                self.measure_line(now, f64::from(ticks), phase_limit_deg);
            }
        }
        let at_limit = phase_deg.abs() >= phase_limit_deg;
        let direction = phase_deg.signum();
        if self.state.run_ticks.is_some() && !(at_limit && direction == self.state.run_direction) {
            self.state.run_ticks = None;
        }
        let oldest = y_recent.last().copied().unwrap_or(now);
        if self.state.run_ticks.is_none() && at_limit && (now - oldest).abs() <= REST_COUNTS {
            self.state.run_ticks = Some(0);
            self.state.run_start_counts = now;
            self.state.run_direction = direction;
        }
    }

    fn finish_run(&mut self, now: f64, phase_limit_deg: f64) {
        self.state.run_ticks = None;
        self.measure_line(now, f64::from(LINE_TO_TICK), phase_limit_deg);
    }

    /// The line through the run's ticks from `LINE_FROM_TICK` to
    /// `to_tick` (where it is at `now`) meets the start's position τ ticks
    /// after the run began; its slope is the top speed at the limit,
    /// which is where the run's phase stayed.
    fn measure_line(&mut self, now: f64, to_tick: f64, phase_limit_deg: f64) {
        let speed = (now - self.state.run_line_counts) * self.state.run_direction
            / (to_tick - f64::from(LINE_FROM_TICK));
        if speed < MIN_LINE_SPEED {
            return;
        }
        // The line's speed is the top speed at the limit even where the
        // lag below is not believed.
        let full_speed = speed / phase_limit_deg.to_radians().sin();
        if full_speed.is_finite() {
            self.state.full_speed_counts_per_tick[way(self.state.run_direction)] = full_speed;
        }
        let travelled = (now - self.state.run_start_counts) * self.state.run_direction;
        let lag = to_tick - travelled / speed;
        if lag.is_finite() && lag > 0.0 && lag <= MAX_LAG_TICKS {
            self.state.lag_ticks = lag;
        }
    }

    /// The top speed scaled to 90°, counts per tick, towards positive and
    /// towards negative: 0 until a run that way (never negative, never
    /// not a number: [`Self::load`] sees to a state from a file).
    pub fn full_speed_counts_per_tick(&self) -> [f64; 2] {
        self.state.full_speed_counts_per_tick
    }

    /// How fast a steady drive at `phase_deg` would carry the rotor,
    /// counts per tick: the top speed that way times sin φ. The motor's
    /// speed goes as sin φ past its dead-zone, which this leaves out (too
    /// fast near it), and where a load helps the motion it jumps to the
    /// load's share at the dead-zone, which this leaves out too (too slow
    /// there). 0 before a run that way.
    pub fn driven_speed_counts_per_tick(&self, phase_deg: f64) -> f64 {
        let full_speed = self.state.full_speed_counts_per_tick[way(phase_deg)];
        full_speed * phase_deg.abs().min(90.0).to_radians().sin()
    }

    /// The phase whose steady drive carries the rotor at `speed` counts
    /// per tick towards `direction`, degrees (of `direction`'s sign): the
    /// inverse of [`Self::driven_speed_counts_per_tick`], at most 90°.
    /// 0 before a run that way.
    pub fn phase_for_speed_deg(&self, direction: f64, speed: f64) -> f64 {
        let full_speed = self.state.full_speed_counts_per_tick[way(direction)];
        if full_speed <= 0.0 {
            return 0.0;
        }
        direction.signum() * (speed / full_speed).clamp(0.0, 1.0).asin().to_degrees()
    }

    /// The top speed towards `direction` at the phase limit, counts per
    /// tick, where a run measured it and the lag is short enough for the
    /// run's line to be the top speed (8.7 ticks); None otherwise.
    pub fn settled_top_speed(&self, direction: f64, phase_limit_deg: f64) -> Option<f64> {
        let top = self.driven_speed_counts_per_tick(direction.signum() * phase_limit_deg);
        (top > 0.0 && self.state.lag_ticks <= SETTLED_LINE_LAG_TICKS).then_some(top)
    }

    /// The drive is off: a run in progress ends unmeasured.
    pub fn interrupt(&mut self) {
        self.state.run_ticks = None;
    }

    pub fn save(&self) -> LagState {
        self.state
    }

    /// Continues from `state`. A state restored from a file is not
    /// trusted: a lag past what the estimator gives (or not a number) is
    /// taken as its longest, one of 0 or less as the prior, a speed that
    /// is not a finite positive number as not measured, a run past its
    /// last tick as none. So the lag is
    /// always in (0, [`MAX_LAG_TICKS`]], which the short-move planner's wait
    /// and the brake's speed from rest rely on. A state it saved comes back
    /// unchanged.
    pub fn load(&mut self, state: &LagState) {
        self.state = *state;
        // A run finishes at LINE_TO_TICK: one past it is no run.
        if state.run_ticks.is_some_and(|ticks| ticks >= LINE_TO_TICK) {
            self.state.run_ticks = None;
        }
        let lag = state.lag_ticks;
        self.state.lag_ticks = if lag > 0.0 && lag <= MAX_LAG_TICKS {
            lag
        } else if lag > 0.0 || lag.is_nan() {
            MAX_LAG_TICKS
        } else {
            PRIOR_LAG_TICKS
        };
        for speed in &mut self.state.full_speed_counts_per_tick {
            if !(speed.is_finite() && *speed > 0.0) {
                *speed = 0.0;
            }
        }
    }
}

/// Index of a direction's entry: 0 towards positive, 1 towards negative.
fn way(direction: f64) -> usize {
    usize::from(direction < 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DriveCommand;
    use crate::motor::{MotorParams, SimulatedMotor};

    /// Drives `motor` at `phase_deg` from rest for `ticks` ticks of 1.024 ms.
    fn run(motor: MotorParams, phase_deg: f64, ticks: usize) -> LagEstimator {
        let mut sim = SimulatedMotor::new(motor).expect("valid motor");
        let mut estimator = LagEstimator::default();
        let mut history = [sim.encoder_counts() as f64; 8];
        for _ in 0..ticks {
            estimator.observe(&history, phase_deg, 90.0);
            sim.advance(
                1.024e-3,
                DriveCommand {
                    enabled: true,
                    phase_deg,
                },
            );
            history.copy_within(0..7, 1);
            history[0] = sim.encoder_counts() as f64;
        }
        estimator
    }

    #[test]
    fn measures_the_lag_of_motors_from_1_to_8_ms() {
        for lag_ms in [1.0, 2.0, 4.0, 8.0] {
            let motor = MotorParams {
                lag_ms,
                ..MotorParams::default()
            };
            let lag_ticks = run(motor, 90.0, 120).lag_ticks();
            let truth = lag_ms / 1.024;
            assert!(
                (lag_ticks - truth).abs() < 0.3,
                "{lag_ms} ms: {lag_ticks} ticks"
            );
            let backwards = run(motor, -90.0, 120).lag_ticks();
            assert!(
                (backwards - truth).abs() < 0.3,
                "{lag_ms} ms back: {backwards}"
            );
        }
    }

    #[test]
    fn a_run_gives_its_lag_before_its_end() {
        let motor = MotorParams {
            lag_ms: 4.0,
            ..MotorParams::default()
        };
        let truth = 4.0 / 1.024;
        let provisional = run(motor, 90.0, PROVISIONAL_FROM_TICK as usize + 1);
        assert!(
            (provisional.lag_ticks() - truth).abs() < 0.5,
            "{}",
            provisional.lag_ticks()
        );
        let top = provisional.settled_top_speed(1.0, 90.0).expect("measured");
        assert!((top - 4.84).abs() < 0.1, "{top}");
        // The run goes on to its end and is still one run.
        assert!(provisional.save().run_ticks.is_some());
    }

    #[test]
    fn the_top_speed_is_aimed_with_only_where_the_run_settled() {
        // Before any run, none.
        assert_eq!(LagEstimator::default().settled_top_speed(1.0, 90.0), None);
        // 4 ms: the run has died out by its line; 4.84 counts a tick, up
        // only (no run down yet).
        let motor = |lag_ms| MotorParams {
            lag_ms,
            ..MotorParams::default()
        };
        let short = run(motor(4.0), 90.0, 120);
        let top = short.settled_top_speed(1.0, 90.0).expect("measured");
        assert!((top - 4.84).abs() < 0.05, "{top}");
        assert_eq!(short.settled_top_speed(-1.0, 90.0), None);
        // 12 ms (11.7 ticks): past 8.7 ticks, the line is not the top speed.
        let long = run(motor(12.0), 90.0, 120);
        assert!(long.lag_ticks() > SETTLED_LINE_LAG_TICKS);
        assert_eq!(long.settled_top_speed(1.0, 90.0), None);
    }

    #[test]
    fn measures_the_top_speed_each_way_and_the_speed_a_phase_drives() {
        // 170°/s is 4.84 counts a tick; a +30 % load takes 30 % of it
        // away going up, and gives it going down.
        let motor = MotorParams {
            load_fraction: 0.3,
            ..MotorParams::default()
        };
        let up = run(motor, 90.0, 120);
        let down = run(motor, -90.0, 120);
        let full_speed = 170.0 * 10_000.0 / 360.0 * 1.024e-3;
        let at_90 =
            |estimator: &LagEstimator, phase_deg| estimator.driven_speed_counts_per_tick(phase_deg);
        assert!((at_90(&up, 90.0) - 0.7 * full_speed).abs() < 0.05);
        assert!((at_90(&down, -90.0) - 1.3 * full_speed).abs() < 0.05);
        // sin φ below the limit; nothing known the other way.
        assert!((at_90(&up, 30.0) - 0.35 * full_speed).abs() < 0.05);
        assert_eq!(at_90(&up, -90.0), 0.0);
        // And back from a speed to its phase.
        let half = at_90(&up, 30.0);
        assert!((up.phase_for_speed_deg(1.0, half) - 30.0).abs() < 1e-9);
        assert!((down.phase_for_speed_deg(-1.0, at_90(&down, -30.0)) + 30.0).abs() < 1e-9);
        assert_eq!(up.phase_for_speed_deg(-1.0, half), 0.0);
        // Measured at a lower limit, scaled up to 90°.
        let mut estimator = LagEstimator::default();
        let line = |tick: u32| f64::from(tick) * 2.0;
        for tick in 0..=LINE_TO_TICK {
            let now = if tick == 0 { 0.0 } else { line(tick) - 8.0 };
            estimator.observe(&[now.max(0.0)], 30.0, 30.0);
        }
        assert!((estimator.driven_speed_counts_per_tick(90.0) - 4.0).abs() < 1e-9);
    }

    #[test]
    fn a_state_from_a_file_is_brought_within_what_the_estimator_gives() {
        let loaded = |lag_ticks: f64, speed: f64| {
            let mut estimator = LagEstimator::default();
            estimator.load(&LagState {
                lag_ticks,
                full_speed_counts_per_tick: [speed, 3.0],
                ..LagState::default()
            });
            (
                estimator.lag_ticks(),
                estimator.save().full_speed_counts_per_tick,
            )
        };
        assert_eq!(loaded(5.5, 4.0), (5.5, [4.0, 3.0]));
        for lag_ticks in [f64::INFINITY, f64::NAN, 3.0e9] {
            assert_eq!(loaded(lag_ticks, 4.0).0, MAX_LAG_TICKS);
        }
        for lag_ticks in [0.0, -1.0, f64::NEG_INFINITY] {
            assert_eq!(loaded(lag_ticks, 4.0).0, PRIOR_LAG_TICKS);
        }
        for speed in [f64::NAN, f64::INFINITY, -2.0] {
            assert_eq!(loaded(5.5, speed).1, [0.0, 3.0]);
        }
        // A run past its last tick would overflow its count: none.
        let mut estimator = LagEstimator::default();
        let run = |ticks| LagState {
            run_ticks: Some(ticks),
            run_direction: 1.0,
            ..LagState::default()
        };
        estimator.load(&run(u32::MAX));
        assert_eq!(estimator.save().run_ticks, None);
        estimator.load(&run(LINE_TO_TICK - 1));
        assert_eq!(estimator.save().run_ticks, Some(LINE_TO_TICK - 1));
    }

    #[test]
    fn a_run_below_the_limit_or_cut_short_keeps_the_prior() {
        let motor = MotorParams::default();
        assert_eq!(run(motor, 60.0, 120).lag_ticks(), PRIOR_LAG_TICKS);
        // Cut short before its line gives a provisional lag.
        let cut_short = run(motor, 90.0, PROVISIONAL_FROM_TICK as usize);
        assert_eq!(cut_short.lag_ticks(), PRIOR_LAG_TICKS);
    }
}

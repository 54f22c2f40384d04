//! The motor's speed lag τ, measured from the motor itself: when the drive
//! goes from rest straight to its phase limit, the rotor's position ends up
//! on a straight line at the top speed, τ behind where a motor without lag
//! would be. The identified model cannot give τ: at the phase limit its
//! input stops changing and the estimator's pole drifts (0.3 where the
//! motor's is 0.88).

/// Until a run has been measured: the long end of the motors usm is
/// tuned for (8 ms), so that braking starts early rather than late.
pub const PRIOR_LAG_TICKS: f64 = 8.0;
/// The line's speed is taken between these ticks of a run (by then a lag
/// of up to 8 ticks has died out to 1 %).
const LINE_FROM_TICK: u32 = 40;
const LINE_TO_TICK: u32 = 96;
/// A run starts from rest: no more than this many counts moved over the
/// controller's history (encoder noise moves a resting rotor's reading).
const REST_COUNTS: f64 = 2.0;
/// Below this line speed, counts per tick, a run says nothing about τ.
const MIN_LINE_SPEED: f64 = 0.5;
/// An estimate past this is not believed (a stalled or loaded run).
pub(crate) const MAX_LAG_TICKS: f64 = 40.0;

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
}

impl Default for LagState {
    fn default() -> Self {
        LagState {
            lag_ticks: PRIOR_LAG_TICKS,
            run_ticks: None,
            run_start_counts: 0.0,
            run_line_counts: 0.0,
            run_direction: 0.0,
        }
    }
}

/// Its whole state is [`LagState`]; saving and loading copy it.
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
                self.finish_run(now);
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

    /// The line through the run's last ticks meets the start's position
    /// τ ticks after the run began.
    fn finish_run(&mut self, now: f64) {
        self.state.run_ticks = None;
        let speed = (now - self.state.run_line_counts) * self.state.run_direction
            / f64::from(LINE_TO_TICK - LINE_FROM_TICK);
        if speed < MIN_LINE_SPEED {
            return;
        }
        let travelled = (now - self.state.run_start_counts) * self.state.run_direction;
        let lag = f64::from(LINE_TO_TICK) - travelled / speed;
        if lag.is_finite() && lag > 0.0 && lag <= MAX_LAG_TICKS {
            self.state.lag_ticks = lag;
        }
    }

    /// The drive is off: a run in progress ends unmeasured.
    pub fn interrupt(&mut self) {
        self.state.run_ticks = None;
    }

    pub fn save(&self) -> LagState {
        self.state
    }

    pub fn load(&mut self, state: &LagState) {
        self.state = *state;
    }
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
    fn a_run_below_the_limit_or_cut_short_keeps_the_prior() {
        let motor = MotorParams::default();
        assert_eq!(run(motor, 60.0, 120).lag_ticks(), PRIOR_LAG_TICKS);
        assert_eq!(run(motor, 90.0, 90).lag_ticks(), PRIOR_LAG_TICKS);
    }
}

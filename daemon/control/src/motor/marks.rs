//! The simulated motor's reference marks: an index once per revolution, two
//! limit switches and a home switch at fixed encoder counts, with optional
//! contact bounce. Pure and deterministic (no I/O, no allocation); its
//! pseudo-random bounce has a generator of its own, never the motor's noise.

use super::noise::XorShift64;
use super::params::MotorParams;
use crate::axis_inputs::{AxisInputs, Switches};

/// Below this a bounce time is over (a nanosecond: float steps that add up
/// to the bounce time exactly must not leave a step more).
const BOUNCE_EPSILON_S: f64 = 1e-9;

/// Turns the encoder count of each step into what the axis's index and
/// switches say.
///
/// The index mark `index_at + k·counts_per_rev` sits on the edge between
/// counts `mark − 1` and `mark`: moving up onto `mark` crosses it, and so does
/// moving down from `mark` to `mark − 1`. The latch is the mark's own count.
#[derive(Debug, Clone)]
pub struct MarkSensor {
    counts_per_rev: i64,
    index_at: Option<i64>,
    limits: Option<[i64; 2]>,
    home_switch: Option<i64>,
    bounce_s: f64,
    last_counts: i64,
    /// The switches' true levels at `last_counts`: negative limit,
    /// positive limit, home.
    true_levels: [bool; 3],
    /// Bounce time left per switch, in `true_levels`' order, seconds.
    bounce_left_s: [f64; 3],
    rng: XorShift64,
    inputs: AxisInputs,
}

impl MarkSensor {
    /// A sensor for `params`'s marks, the encoder at `initial_counts` (no
    /// crossing, no bounce, the switches at their levels there).
    pub fn new(params: &MotorParams, initial_counts: i64) -> MarkSensor {
        let mut sensor = MarkSensor {
            counts_per_rev: i64::from(params.counts_per_rev.max(1)),
            index_at: params.index_at,
            limits: params.limits,
            home_switch: params.home_switch,
            bounce_s: if params.bounce_ms.is_finite() {
                params.bounce_ms.max(0.0) * 1e-3
            } else {
                0.0
            },
            last_counts: initial_counts,
            true_levels: [false; 3],
            bounce_left_s: [0.0; 3],
            rng: XorShift64::new(bounce_seed(params.seed)),
            inputs: AxisInputs::default(),
        };
        sensor.true_levels = sensor.levels_at(initial_counts);
        sensor.inputs.switches = to_switches(sensor.true_levels);
        sensor
    }

    /// The inputs after a step of `dt_s` seconds that ended at `counts`.
    pub fn sense(&mut self, counts: i64, dt_s: f64) -> AxisInputs {
        if let Some(index_at) = self.index_at {
            let (crossed, latch) =
                index_crossings(self.last_counts, counts, index_at, self.counts_per_rev);
            if crossed != 0 {
                self.inputs.index_events = self.inputs.index_events.wrapping_add(crossed);
                self.inputs.index_position_counts = latch;
            }
        }
        self.last_counts = counts;
        let levels = self.levels_at(counts);
        let dt_s = if dt_s.is_finite() { dt_s.max(0.0) } else { 0.0 };
        let mut reported = levels;
        for switch in 0..3 {
            if levels[switch] != self.true_levels[switch] {
                self.bounce_left_s[switch] = self.bounce_s;
            }
            if self.bounce_left_s[switch] > BOUNCE_EPSILON_S {
                reported[switch] = self.next_bit();
                self.bounce_left_s[switch] -= dt_s;
            }
        }
        self.true_levels = levels;
        self.inputs.switches = to_switches(reported);
        self.inputs
    }

    /// The inputs as of the last step.
    pub fn inputs(&self) -> AxisInputs {
        self.inputs
    }

    /// The switches' true levels at `counts`: negative limit, positive
    /// limit, home.
    fn levels_at(&self, counts: i64) -> [bool; 3] {
        [
            self.limits.is_some_and(|[negative, _]| counts <= negative),
            self.limits.is_some_and(|[_, positive]| counts >= positive),
            self.home_switch.is_some_and(|home| counts >= home),
        ]
    }

    /// One pseudo-random level.
    fn next_bit(&mut self) -> bool {
        self.rng.next_u64() >> 63 != 0
    }
}

/// The bounce generator's state for a motor seed: never 0 (xorshift's fixed
/// point), and apart from the noise generator's sequence.
fn bounce_seed(seed: u64) -> u64 {
    let state = seed ^ 0xD1B5_4A32_D192_ED03;
    if state == 0 {
        0x2545_F491_4F6C_DD1D
    } else {
        state
    }
}

fn to_switches([limit_negative, limit_positive, home]: [bool; 3]) -> Switches {
    Switches {
        limit_negative,
        limit_positive,
        home,
    }
}

/// How many marks `index_at + k·rev` a move from `old` to `new` crosses
/// (wrapping) and the last one crossed. With k(x) = ⌊(x − index_at)/rev⌋, up
/// crosses k(old)+1 ..= k(new), down crosses k(new)+1 ..= k(old).
pub fn index_crossings(old: i64, new: i64, index_at: i64, rev: i64) -> (u32, i64) {
    let rev = i128::from(rev.max(1));
    let k = |x: i64| (i128::from(x) - i128::from(index_at)).div_euclid(rev);
    let (k_old, k_new) = (k(old), k(new));
    let crossed = (k_new - k_old).unsigned_abs() as u32;
    let last = if new >= old {
        i128::from(index_at) + rev * k_new
    } else {
        i128::from(index_at) + rev * (k_new + 1)
    };
    // The mark lies between old and new, so it is an i64.
    (crossed, last as i64)
}

#[cfg(test)]
mod tests {
    use super::*;

    const REV: i64 = 10_000;

    fn params() -> MotorParams {
        MotorParams {
            index_at: Some(1_234),
            ..MotorParams::default()
        }
    }

    #[test]
    fn crossing_up_latches_the_mark_exactly() {
        let mut sensor = MarkSensor::new(&params(), 1_000);
        assert_eq!(sensor.sense(1_233, 1e-3).index_events, 0);
        // Landing on the mark from below crosses it.
        let inputs = sensor.sense(1_234, 1e-3);
        assert_eq!(inputs.index_events, 1);
        assert_eq!(inputs.index_position_counts, 1_234);
        // Staying, or moving on within the revolution, does not.
        assert_eq!(sensor.sense(1_234, 1e-3).index_events, 1);
        assert_eq!(sensor.sense(5_000, 1e-3).index_events, 1);
        // The next revolution's mark, passed over between two steps.
        let inputs = sensor.sense(11_300, 1e-3);
        assert_eq!(
            (inputs.index_events, inputs.index_position_counts),
            (2, 11_234)
        );
    }

    #[test]
    fn crossing_down_latches_the_mark_exactly() {
        let mut sensor = MarkSensor::new(&params(), 1_300);
        // Down onto the mark: still above its edge.
        assert_eq!(sensor.sense(1_234, 1e-3).index_events, 0);
        // From the mark to the count below crosses it.
        let inputs = sensor.sense(1_233, 1e-3);
        assert_eq!(
            (inputs.index_events, inputs.index_position_counts),
            (1, 1_234)
        );
        // And back up crosses it again.
        let inputs = sensor.sense(1_234, 1e-3);
        assert_eq!(
            (inputs.index_events, inputs.index_position_counts),
            (2, 1_234)
        );
    }

    #[test]
    fn a_jump_over_several_marks_counts_them_all_and_latches_the_last() {
        assert_eq!(index_crossings(0, 35_000, 1_234, REV), (4, 31_234));
        assert_eq!(index_crossings(35_000, 0, 1_234, REV), (4, 1_234));
        // Negative counts and marks below zero.
        assert_eq!(index_crossings(-100, -25_000, 1_234, REV), (2, -18_766));
        assert_eq!(index_crossings(-25_000, -100, 1_234, REV), (2, -8_766));
        // Exactly from one mark to the next: one crossing up, one down.
        assert_eq!(index_crossings(1_234, 11_234, 1_234, REV), (1, 11_234));
        assert_eq!(index_crossings(11_234, 1_234, 1_234, REV), (1, 11_234));
        assert_eq!(index_crossings(500, 500, 1_234, REV).0, 0);
        // An index given outside the first revolution is the same marks.
        assert_eq!(
            index_crossings(0, 35_000, 1_234 - 7 * REV, REV),
            (4, 31_234)
        );
    }

    #[test]
    fn no_index_no_switches_by_default() {
        let mut sensor = MarkSensor::new(&MotorParams::default(), 0);
        for counts in [0, 10_000, -50_000, 1_000_000_000, i64::MIN, i64::MAX] {
            assert_eq!(sensor.sense(counts, 1e-3), AxisInputs::default());
        }
    }

    #[test]
    fn the_switches_are_pressed_beyond_their_counts() {
        let params = MotorParams {
            limits: Some([-5_000, 8_000]),
            home_switch: Some(300),
            ..MotorParams::default()
        };
        let mut sensor = MarkSensor::new(&params, 0);
        assert_eq!(sensor.inputs().switches, Switches::default());
        let at = |sensor: &mut MarkSensor, counts| sensor.sense(counts, 1e-3).switches;
        assert_eq!(at(&mut sensor, 299), Switches::default());
        assert!(at(&mut sensor, 300).home);
        let high = at(&mut sensor, 8_000);
        assert!(high.limit_positive && high.home && !high.limit_negative);
        assert!(!at(&mut sensor, 7_999).limit_positive);
        let low = at(&mut sensor, -5_000);
        assert!(low.limit_negative && !low.limit_positive && !low.home);
        assert!(!at(&mut sensor, -4_999).limit_negative);
        // Started pressed: pressed from the first reading, no bounce.
        assert!(
            MarkSensor::new(&params, -6_000)
                .inputs()
                .switches
                .limit_negative
        );
    }

    #[test]
    fn bounce_lasts_its_time_and_repeats_for_a_seed() {
        let params = MotorParams {
            home_switch: Some(100),
            bounce_ms: 5.0,
            seed: 7,
            ..MotorParams::default()
        };
        let run = |params: &MotorParams| {
            let mut sensor = MarkSensor::new(params, 0);
            (0..20)
                .map(|step| {
                    sensor
                        .sense(if step < 3 { 0 } else { 200 }, 1e-4)
                        .switches
                        .home
                })
                .collect::<Vec<_>>()
        };
        // 5 ms at 0.1 ms a step: 50 steps of bounce after the change.
        let mut sensor = MarkSensor::new(&params, 0);
        let levels: Vec<bool> = (0..100)
            .map(|_| sensor.sense(200, 1e-4).switches.home)
            .collect();
        assert!(levels[..50].contains(&false) && levels[..50].contains(&true));
        assert!(levels[50..].iter().all(|&pressed| pressed), "{levels:?}");
        // Deterministic for a seed, different for another.
        assert_eq!(run(&params), run(&params));
        assert!(run(&params)[..3].iter().all(|&pressed| !pressed));
        let differs = (8..20).any(|seed| run(&MotorParams { seed, ..params }) != run(&params));
        assert!(differs);
        // Whole steps: 5 steps of 1 ms, then the true level.
        let mut sensor = MarkSensor::new(&params, 0);
        sensor.sense(200, 1e-3);
        for _ in 0..4 {
            sensor.sense(200, 1e-3);
        }
        for _ in 0..10 {
            assert!(sensor.sense(200, 1e-3).switches.home);
        }
        // Releasing bounces too; no bounce configured means none.
        let mut quiet = MarkSensor::new(
            &MotorParams {
                bounce_ms: 0.0,
                ..params
            },
            0,
        );
        assert!(quiet.sense(200, 1e-4).switches.home);
        assert!(!quiet.sense(0, 1e-4).switches.home);
    }

    #[test]
    fn bounce_can_start_during_a_bounce_and_restarts_its_time() {
        let params = MotorParams {
            home_switch: Some(100),
            bounce_ms: 1.0,
            ..MotorParams::default()
        };
        let mut sensor = MarkSensor::new(&params, 0);
        for _ in 0..5 {
            sensor.sense(200, 1e-4);
        }
        // Released half-way through: ten more steps of bounce from here.
        for _ in 0..10 {
            sensor.sense(0, 1e-4);
        }
        for _ in 0..10 {
            assert!(!sensor.sense(0, 1e-4).switches.home);
        }
    }
}

//! Online dead-zone compensation, an option of the self-tuning controller.
//!
//! The paper's fixed Kp only clears a dead-zone a few degrees wide; on a
//! motor with a wider one (or a warm one) the loop stalls counts short. This
//! learner finds the width from the motor itself and adds the inverse
//! dead-zone, u ← u + sgn(u)·φ̂, whenever the position is off target:
//! * stalled (no encoder count for `STALL_TICKS` while off target): φ̂
//!   ramps up until the rotor breaks away;
//! * breaking away after a stall: φ̂ becomes the whole phase that moved it,
//!   less [`BREAKAWAY_MARGIN_DEG`] (6°), so that the law's own part starts
//!   the next count at once instead of ramping again (against a load the
//!   phase that moves the rotor is three or four times the dead-zone, and
//!   a φ̂ that ramped to just under it less the law's part stalled again
//!   at every count);
//! * passing the target while compensating means φ̂ is too large (the
//!   dead-zone shrank, e.g. as the stator cooled): φ̂ backs off.
//!
//! On target (error 0) nothing is added, so the rotor rests without dither.
//!
//! Each direction has its own φ̂: a load takes more phase to move against
//! it than with it, and one φ̂ for both ran the rotor past the target when
//! moving with a load.
//!
//! On an encoder whose reading flickers (noise), each flicker would look
//! like motion and like a pass of the target: there the learner judges the
//! mean of the controller's last readings instead, and ramps faster.

use crate::course::Course;
use crate::state::DeadZoneState;

/// Ticks without an encoder count, off target, that mean "stalled" (10 ms).
const STALL_TICKS: u32 = 10;
/// Growth of φ̂ per stalled tick, degrees (1° in 5 ticks), in the last
/// count of a clean encoder.
const RAMP_DEG_PER_TICK: f64 = 0.2;
/// The same on a flickering encoder (the mean it judges by lags the rotor,
/// so a stall is seen later, and the noise leaves more room past the
/// target: 0.4°–0.6° a tick did equally well on the family), and
/// [`QUICK_RAMP_COUNTS`] or more from the target, where a rotor stalled
/// against a load waited tens of ticks for φ̂ and there is room to pass
/// (0.5°–0.7° a tick did equally well there).
const QUICK_RAMP_DEG_PER_TICK: f64 = 0.5;
/// Counts from the target from which a stall ramps at the quick rate.
const QUICK_RAMP_COUNTS: f64 = 2.0;
/// Factor φ̂ is cut by when the rotor passes the target.
const BACK_OFF: f64 = 0.8;
/// φ̂ never exceeds this, degrees.
const MAX_ESTIMATE_DEG: f64 = 45.0;
/// On breaking away φ̂ is set this far below the phase that moved the
/// rotor, degrees: the ramp went on through the lag before the motion
/// showed, and the law's part must start the last count slowly (1° ran the
/// first step on a 8.8° dead-zone a count past). 2° to 6° do equally well
/// on the family from a mid-count start (27 of 33); from every one of
/// five starts inside the count 6° does best: 154, 158, 162, 162, 170
/// motors of 330 for 2°–6° (the family's seed and seeds 1–9), 152, 165,
/// 179 for 2°, 4°, 6° on seeds 10–19; 8° and 10° no better (173, 172;
/// 179, 177), and 8° leaves a step a count short mid-count.
const BREAKAWAY_MARGIN_DEG: f64 = 6.0;
/// On a flickering encoder, the rotor moves when the mean of the newer half
/// of the course differs from the older half's by this many counts.
const NOISY_MOTION_COUNTS: f64 = 1.0;
#[derive(Debug, Clone, Default)]
pub struct DeadZoneLearner {
    /// φ̂ towards positive and towards negative.
    positive_deg: f64,
    negative_deg: f64,
    ticks_without_motion: u32,
    last_position: Option<f64>,
    last_error_sign: f64,
}

impl DeadZoneLearner {
    /// φ̂ of the direction the target last lay in (positive before any).
    pub fn estimate_deg(&self) -> f64 {
        self.estimate_towards_deg(self.last_error_sign)
    }

    /// Whether the rotor had stood still off its reference (the course's
    /// mean, on a flickering reading) for `STALL_TICKS` by last tick: from
    /// then on φ̂ ramps.
    pub fn stalled(&self) -> bool {
        self.ticks_without_motion >= STALL_TICKS
    }

    /// φ̂ towards `direction` (positive for 0).
    pub fn estimate_towards_deg(&self, direction: f64) -> f64 {
        if direction < 0.0 {
            self.negative_deg
        } else {
            self.positive_deg
        }
    }

    fn towards(&mut self, direction: f64) -> &mut f64 {
        if direction < 0.0 {
            &mut self.negative_deg
        } else {
            &mut self.positive_deg
        }
    }

    /// [`Self::compensate_with`] as a stall ramps φ̂.
    #[cfg(test)]
    pub fn compensate(
        &mut self,
        course: &[f64],
        error_counts: f64,
        phase_deg: f64,
        previous_phase_deg: f64,
    ) -> f64 {
        self.compensate_with(
            &Course::new(course),
            error_counts,
            (phase_deg, previous_phase_deg),
            90.0,
            true,
        )
    }

    /// The compensated phase for this tick (before the ±90° limit), from
    /// the readings y(k), y(k−1), … (`course`), the law's
    /// phase now and the one it gave the tick before (both before
    /// compensation). On an encoder whose reading flickers the learner
    /// judges the mean of the course, so that the noise neither hides a
    /// stall nor passes the target. A stall ramps φ̂ only when
    /// `ramp_when_stalled`: not on the last count, where the rotor is meant
    /// to rest and the short-move planner's bursts of one tick break away
    /// above the dead-zone a steady drive needs. Nor does a
    /// rotor stalled with the law's phase at `phase_limit_deg` teach φ̂
    /// anything: no dead-zone stops a full drive (a blocked rotor, or an
    /// encoder that stopped counting, does), and φ̂ added to it changes
    /// nothing; learned there, it reached its 45° ceiling and drove every
    /// small move after.
    pub fn compensate_with(
        &mut self,
        course: &Course,
        error_counts: f64,
        (phase_deg, previous_phase_deg): (f64, f64),
        phase_limit_deg: f64,
        ramp_when_stalled: bool,
    ) -> f64 {
        let Course { readings, flickers } = *course;
        let Some(&position_counts) = readings.first() else {
            return phase_deg;
        };
        let (moved, error_counts) = if flickers {
            (
                course.trend_counts().abs() >= NOISY_MOTION_COUNTS,
                error_counts + position_counts - course.mean_counts(),
            )
        } else {
            (self.last_position != Some(position_counts), error_counts)
        };
        let broke_away = moved && self.ticks_without_motion >= STALL_TICKS;
        self.last_position = Some(position_counts);
        self.ticks_without_motion = if moved {
            0
        } else {
            self.ticks_without_motion.saturating_add(1)
        };

        let error_sign = if error_counts.abs() < 0.5 {
            0.0
        } else {
            error_counts.signum()
        };
        // Passed the target: φ̂ of the way it was moving was too large.
        if error_sign != 0.0 && self.last_error_sign == -error_sign {
            *self.towards(self.last_error_sign) *= BACK_OFF;
        }
        if error_sign != 0.0 {
            self.last_error_sign = error_sign;
        }
        if error_sign == 0.0 {
            // Resting on target is not a stall: the next move's start
            // from rest must not count as breaking away.
            self.ticks_without_motion = 0;
            return phase_deg;
        }
        let direction = if phase_deg != 0.0 {
            phase_deg.signum()
        } else {
            error_sign
        };
        let stalled = ramp_when_stalled
            && self.ticks_without_motion >= STALL_TICKS
            && phase_deg.abs() < phase_limit_deg;
        let estimate = self.towards(direction);
        if stalled {
            let ramp = if flickers || error_counts.abs() >= QUICK_RAMP_COUNTS {
                QUICK_RAMP_DEG_PER_TICK
            } else {
                RAMP_DEG_PER_TICK
            };
            *estimate = (*estimate + ramp).min(MAX_ESTIMATE_DEG);
        }
        // The estimate now is the one applied the tick before (no ramp on
        // a tick that moved), so the phase that moved the rotor was the
        // law's then plus it.
        if broke_away
            && previous_phase_deg * direction >= 0.0
            && previous_phase_deg.abs() < phase_limit_deg
        {
            let moving_deg = previous_phase_deg.abs() + *estimate;
            *estimate = estimate
                .max(moving_deg - BREAKAWAY_MARGIN_DEG)
                .min(MAX_ESTIMATE_DEG);
        }
        phase_deg + direction * *estimate
    }

    /// This learner's state, to continue from later.
    pub fn save(&self) -> DeadZoneState {
        DeadZoneState {
            positive_deg: self.positive_deg,
            negative_deg: self.negative_deg,
            last_position: self.last_position,
            last_error_sign: self.last_error_sign,
            ticks_without_motion: self.ticks_without_motion,
        }
    }

    /// Continues from a saved state.
    pub fn load(&mut self, state: &DeadZoneState) {
        self.positive_deg = state.positive_deg;
        self.negative_deg = state.negative_deg;
        self.ticks_without_motion = state.ticks_without_motion;
        self.last_position = state.last_position;
        self.last_error_sign = state.last_error_sign;
    }

    /// The drive is off: motion tracking starts over, the estimate is kept.
    pub fn observe_without_drive(&mut self, position_counts: f64) {
        self.last_position = Some(position_counts);
        self.ticks_without_motion = 0;
        self.last_error_sign = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rotor_stalled_at_the_phase_limit_teaches_nothing() {
        let mut learner = DeadZoneLearner::default();
        // Blocked for 100 ticks at the full drive, then free again.
        for _ in 0..100 {
            assert_eq!(learner.compensate(&[100.0], 500.0, 90.0, 90.0), 90.0);
        }
        learner.compensate(&[101.0], 499.0, 90.0, 90.0);
        assert_eq!(learner.estimate_towards_deg(1.0), 0.0);
        // Short of the limit, the same stall ramps.
        for _ in 0..100 {
            learner.compensate(&[101.0], 499.0, 60.0, 60.0);
        }
        assert!(learner.estimate_towards_deg(1.0) > 10.0);
    }

    #[test]
    fn ramps_while_stalled_and_stops_ramping_once_moving() {
        let mut learner = DeadZoneLearner::default();
        for _ in 0..STALL_TICKS {
            assert_eq!(learner.compensate(&[100.0], 3.0, 2.0, 2.0), 2.0);
        }
        let mut position = 100.0;
        for tick in 0..40 {
            learner.compensate(&[position], 3.0, 2.0, 2.0);
            if tick == 30 {
                position += 1.0;
            }
        }
        let after_breakaway = learner.estimate_deg();
        assert!(after_breakaway > 1.0, "{after_breakaway}");
        // Moving again: no more growth for STALL_TICKS.
        for _ in 0..5 {
            position += 1.0;
            learner.compensate(&[position], 2.0, 2.0, 2.0);
        }
        assert_eq!(learner.estimate_deg(), after_breakaway);
    }

    #[test]
    fn a_stall_two_counts_out_ramps_quicker_than_in_the_last_count() {
        let ramped = |error_counts: f64| {
            let mut learner = DeadZoneLearner::default();
            for _ in 0..STALL_TICKS + 10 {
                learner.compensate(&[100.0], error_counts, 2.0, 2.0);
            }
            learner.estimate_deg()
        };
        // The first reading is motion; stalled from the eleventh: 10 ramps.
        assert!((ramped(1.0) - 10.0 * RAMP_DEG_PER_TICK).abs() < 1e-9);
        assert!((ramped(2.0) - 10.0 * QUICK_RAMP_DEG_PER_TICK).abs() < 1e-9);
        assert!((ramped(30.0) - 10.0 * QUICK_RAMP_DEG_PER_TICK).abs() < 1e-9);
    }

    #[test]
    fn passing_the_target_backs_off_and_on_target_adds_nothing() {
        let mut learner = DeadZoneLearner {
            positive_deg: 5.0,
            negative_deg: 5.0,
            ..DeadZoneLearner::default()
        };
        assert_eq!(learner.compensate(&[0.0], 2.0, 3.0, 3.0), 8.0);
        // Passed moving positive: that way's φ̂ backs off, the other's not.
        assert_eq!(learner.compensate(&[3.0], -1.0, -2.0, -2.0), -2.0 - 5.0);
        assert_eq!(learner.positive_deg, 4.0);
        assert_eq!(learner.compensate(&[2.0], 0.0, 0.3, 0.3), 0.3);
    }

    #[test]
    fn breaking_away_takes_the_whole_phase_that_moved_the_rotor() {
        let mut learner = DeadZoneLearner::default();
        // The law asks 10° and the rotor does not move until φ̂ has ramped.
        for _ in 0..STALL_TICKS + 20 {
            learner.compensate(&[100.0], 3.0, 10.0, 10.0);
        }
        let ramped = learner.estimate_deg();
        assert!(ramped > 0.0);
        // It moved on 10° + φ̂; now one count from the target the law asks
        // only 2° more than the margin, and that with the new φ̂ is more
        // than moved it.
        let phase = learner.compensate(&[101.0], 2.0, BREAKAWAY_MARGIN_DEG + 2.0, 10.0);
        assert_eq!(learner.estimate_deg(), 10.0 + ramped - BREAKAWAY_MARGIN_DEG);
        assert!(phase > 10.0 + ramped, "{phase}");
        // A count that came while the drive was the other way learns nothing.
        let mut learner = DeadZoneLearner::default();
        for _ in 0..STALL_TICKS + 5 {
            learner.compensate(&[100.0], 3.0, 10.0, 10.0);
        }
        let ramped = learner.estimate_deg();
        learner.compensate(&[101.0], 2.0, 4.0, -10.0);
        assert_eq!(learner.estimate_deg(), ramped);
    }

    /// y(k), y(k−1), … of eight readings flickering between `low` and
    /// `low + 1`, the newest `newest_low` or not.
    fn flickering(low: f64, newest_low: bool) -> [f64; 8] {
        let mut course = [0.0; 8];
        for (i, reading) in course.iter_mut().enumerate() {
            *reading = low + f64::from(u8::from((i % 2 == 0) != newest_low));
        }
        course
    }

    #[test]
    fn a_flickering_encoder_still_shows_a_stall_and_a_move() {
        // Stalled three counts short, the reading flickers a count each tick:
        // a stall all the same, so φ̂ ramps (counting each flicker as motion,
        // it never did).
        let mut learner = DeadZoneLearner::default();
        for tick in 0..STALL_TICKS + 10 {
            let course = flickering(100.0, tick % 2 == 0);
            learner.compensate(&course, 103.0 - course[0], 2.0, 2.0);
        }
        let ramped = learner.estimate_deg();
        assert!(ramped >= 5.0 * QUICK_RAMP_DEG_PER_TICK, "{ramped}");
        // Moving, two counts over the course, with the flicker on top: the
        // ramp stops.
        let moving = [104.0, 103.0, 104.0, 103.0, 102.0, 101.0, 102.0, 101.0];
        learner.compensate(&moving, 2.0, 2.0, 2.0);
        learner.compensate(&moving, 2.0, 2.0, 2.0);
        assert!(learner.estimate_deg() >= ramped);
        let after = learner.estimate_deg();
        learner.compensate(&moving, 2.0, 2.0, 2.0);
        assert_eq!(learner.estimate_deg(), after);
        // On target by the course's mean (100.5 against a target of 100.5),
        // the flicker is not a pass of the target: nothing is added and
        // nothing backs off.
        let mut learner = DeadZoneLearner {
            positive_deg: 5.0,
            negative_deg: 5.0,
            ..DeadZoneLearner::default()
        };
        for tick in 0..20 {
            let course = flickering(100.0, tick % 2 == 0);
            let phase = learner.compensate(&course, 100.5 - course[0], 0.5, 0.5);
            assert_eq!(phase, 0.5);
        }
        assert_eq!((learner.positive_deg, learner.negative_deg), (5.0, 5.0));
    }

    #[test]
    fn a_stall_behind_seeded_encoder_noise_ramps() {
        use crate::motor::{MotorParams, SimulatedMotor};
        // A rotor held three counts short, read through 0.5 counts of
        // noise: the course as the controller keeps it, eight readings.
        let mut motor = SimulatedMotor::new(MotorParams {
            encoder_noise_counts: 0.5,
            seed: 7,
            ..MotorParams::default()
        })
        .expect("valid motor");
        let (mut along, mut raw) = (DeadZoneLearner::default(), DeadZoneLearner::default());
        let mut course = [motor.encoder_counts() as f64; 8];
        for _ in 0..200 {
            course.copy_within(0..7, 1);
            course[0] = motor.encoder_counts() as f64;
            along.compensate(&course, 3.0 - course[0], 2.0, 2.0);
            raw.compensate(&course[..1], 3.0 - course[0], 2.0, 2.0);
        }
        // Reading each change as motion, the raw learner hardly ramps.
        let (along, raw) = (along.estimate_deg(), raw.estimate_deg());
        assert!(along >= 10.0 && along >= 3.0 * raw, "{along} against {raw}");
    }

    #[test]
    fn each_direction_learns_its_own_estimate() {
        let mut learner = DeadZoneLearner::default();
        // Stalled short of a target above: only the positive φ̂ grows.
        for _ in 0..STALL_TICKS + 10 {
            learner.compensate(&[100.0], 3.0, 2.0, 2.0);
        }
        assert!(learner.positive_deg > 0.0);
        assert_eq!(learner.negative_deg, 0.0);
        assert_eq!(learner.estimate_deg(), learner.positive_deg);
    }
}

//! Online dead-zone compensation, an option of the self-tuning controller.
//!
//! The paper's fixed Kp only clears a dead-zone a few degrees wide; on a
//! motor with a wider one (or a warm one) the loop stalls counts short. This
//! learner finds the width from the motor itself and adds the inverse
//! dead-zone, u ← u + sgn(u)·φ̂, whenever the position is off target:
//! * stalled (no encoder count for `STALL_TICKS` while off target): φ̂
//!   ramps up until the rotor breaks away, so φ̂ climbs to just under what
//!   the motor needs;
//! * passing the target while compensating means φ̂ is too large (the
//!   dead-zone shrank, e.g. as the stator cooled): φ̂ backs off.
//!
//! On target (error 0) nothing is added, so the rotor rests without dither.

use crate::state::DeadZoneState;

/// Ticks without an encoder count, off target, that mean "stalled" (20 ms).
const STALL_TICKS: u32 = 20;
/// Growth of φ̂ per stalled tick, degrees (1° in 20 ticks).
const RAMP_DEG_PER_TICK: f64 = 0.05;
/// Factor φ̂ is cut by when the rotor passes the target.
const BACK_OFF: f64 = 0.8;
/// φ̂ never exceeds this, degrees.
const MAX_ESTIMATE_DEG: f64 = 45.0;

#[derive(Debug, Clone, Default)]
pub struct DeadZoneLearner {
    estimate_deg: f64,
    ticks_without_motion: u32,
    last_position: Option<f64>,
    last_error_sign: f64,
}

impl DeadZoneLearner {
    pub fn estimate_deg(&self) -> f64 {
        self.estimate_deg
    }

    /// The compensated phase for this tick (before the ±90° limit).
    pub fn compensate(&mut self, position_counts: f64, error_counts: f64, phase_deg: f64) -> f64 {
        let moved = self.last_position != Some(position_counts);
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
        if error_sign != 0.0 && self.last_error_sign == -error_sign {
            self.estimate_deg *= BACK_OFF;
        }
        if error_sign != 0.0 {
            self.last_error_sign = error_sign;
        }
        if error_sign == 0.0 {
            return phase_deg;
        }
        if self.ticks_without_motion >= STALL_TICKS {
            self.estimate_deg = (self.estimate_deg + RAMP_DEG_PER_TICK).min(MAX_ESTIMATE_DEG);
        }
        let direction = if phase_deg != 0.0 {
            phase_deg.signum()
        } else {
            error_sign
        };
        phase_deg + direction * self.estimate_deg
    }

    /// This learner's state, to continue from later.
    pub fn save(&self) -> DeadZoneState {
        DeadZoneState {
            estimate_deg: self.estimate_deg,
            last_position: self.last_position,
            last_error_sign: self.last_error_sign,
            ticks_without_motion: self.ticks_without_motion,
        }
    }

    /// Continues from a saved state.
    pub fn load(&mut self, state: &DeadZoneState) {
        self.estimate_deg = state.estimate_deg;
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
    fn ramps_while_stalled_and_stops_ramping_once_moving() {
        let mut learner = DeadZoneLearner::default();
        for _ in 0..STALL_TICKS {
            assert_eq!(learner.compensate(100.0, 3.0, 2.0), 2.0);
        }
        let mut position = 100.0;
        for tick in 0..40 {
            learner.compensate(position, 3.0, 2.0);
            if tick == 30 {
                position += 1.0;
            }
        }
        let after_breakaway = learner.estimate_deg();
        assert!(after_breakaway > 1.0, "{after_breakaway}");
        // Moving again: no more growth for STALL_TICKS.
        for _ in 0..5 {
            position += 1.0;
            learner.compensate(position, 2.0, 2.0);
        }
        assert_eq!(learner.estimate_deg(), after_breakaway);
    }

    #[test]
    fn passing_the_target_backs_off_and_on_target_adds_nothing() {
        let mut learner = DeadZoneLearner {
            estimate_deg: 5.0,
            ..DeadZoneLearner::default()
        };
        assert_eq!(learner.compensate(0.0, 2.0, 3.0), 8.0);
        assert_eq!(learner.compensate(3.0, -1.0, -2.0), -2.0 - 4.0);
        assert_eq!(learner.compensate(2.0, 0.0, 0.3), 0.3);
    }
}

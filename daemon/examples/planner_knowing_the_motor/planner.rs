//! The planner: on a held target, each tick the strongest phase towards
//! the target's count that none of its copies of the motor would carry
//! past it, coasting once they all rest inside it; a moving reference is
//! left to the default controller.

use usm_control::motor::{MotorParams, SimulatedMotor};
use usm_control::{
    Along, ControlOutput, ControllerConfig, ControllerConfigError, DriveCommand, Health,
    PositionController, SelfTuningController, Telemetry,
};

use crate::models::{Knowledge, copies};

const PERIOD_S: f64 = 1.024e-3;
/// Phases tried each tick, degrees apart.
const PHASE_STEP_DEG: f64 = 0.25;
/// The rest point is aimed this far inside the target's count, counts.
const EDGE_COUNTS: f64 = 0.03;
/// A corrected copy is put this far inside the count read, counts.
const CORRECTION_INSET_COUNTS: f64 = 0.02;
/// A copy is set aside while the corrections it took, summed, are this
/// many counts more than the best copy's.
const SET_ASIDE_COUNTS: f64 = 0.1;

struct MotorCopy {
    motor: SimulatedMotor,
    /// Counts the copy's angle had to be moved by to stay in the count read.
    corrected_counts: f64,
}

pub struct Planner {
    truth: MotorParams,
    knowledge: Knowledge,
    /// Empty until the first tick with a target away from the rotor.
    copies: Vec<MotorCopy>,
    fallback: SelfTuningController,
    /// The phase applied since the last tick.
    applied_deg: f64,
}

impl Planner {
    pub fn new(truth: MotorParams, knowledge: Knowledge) -> Result<Planner, ControllerConfigError> {
        Ok(Planner {
            truth,
            knowledge,
            copies: Vec::new(),
            fallback: SelfTuningController::new(ControllerConfig::default())?,
            applied_deg: 0.0,
        })
    }

    /// Each copy driven on by the phase applied, and (but the exact one)
    /// kept inside the count the encoder reads, widened by three times its
    /// noise.
    fn follow(&mut self, position_counts: f64) {
        let slack = 3.0 * self.truth.encoder_noise_counts;
        let (low, high) = (
            position_counts + CORRECTION_INSET_COUNTS - slack,
            position_counts + 1.0 - CORRECTION_INSET_COUNTS + slack,
        );
        for copy in &mut self.copies {
            copy.motor.advance(PERIOD_S, drive(self.applied_deg));
            let angle = copy.motor.angle_counts();
            let inside = angle.clamp(low, high);
            if self.knowledge.corrected() && inside != angle {
                copy.corrected_counts += (inside - angle).abs();
                let speed = copy.motor.speed_deg_per_s() * counts_per_deg(copy.motor.params());
                copy.motor.place(inside, speed);
            }
        }
    }

    /// This tick's phase on a held target at `setpoint_counts`.
    fn plan(&self, setpoint_counts: f64) -> f64 {
        let (low, high) = (
            setpoint_counts + EDGE_COUNTS,
            setpoint_counts + 1.0 - EDGE_COUNTS,
        );
        let best = self
            .copies
            .iter()
            .map(|copy| copy.corrected_counts)
            .fold(f64::INFINITY, f64::min);
        let kept: Vec<&SimulatedMotor> = self
            .copies
            .iter()
            .filter(|copy| copy.corrected_counts <= best + SET_ASIDE_COUNTS)
            .map(|copy| &copy.motor)
            .collect();
        let coasting = kept.iter().map(|motor| rest_after(motor, 0.0));
        let short = coasting.clone().any(|rest| rest < low);
        let past = coasting.into_iter().any(|rest| rest > high);
        let direction = match (short, past) {
            (true, false) => 1.0,
            (false, true) => -1.0,
            // All inside, or the copies disagree either way: coast.
            _ => return 0.0,
        };
        let steps = (90.0 / PHASE_STEP_DEG) as u32;
        (1..=steps)
            .rev()
            .map(|step| direction * f64::from(step) * PHASE_STEP_DEG)
            .find(|&phase_deg| {
                kept.iter().all(|motor| {
                    let rest = rest_after(motor, phase_deg);
                    if direction > 0.0 {
                        rest <= high
                    } else {
                        rest >= low
                    }
                })
            })
            .unwrap_or(0.0)
    }
}

fn drive(phase_deg: f64) -> DriveCommand {
    DriveCommand {
        enabled: true,
        phase_deg,
    }
}

fn counts_per_deg(params: &MotorParams) -> f64 {
    f64::from(params.counts_per_rev) / 360.0
}

/// Where the rotor comes to rest, counts, driven at `phase_deg` for one
/// tick and then let coast (first-order: ω·τ on, less the holding speed's
/// share, at which the stator holds it).
fn rest_after(motor: &SimulatedMotor, phase_deg: f64) -> f64 {
    let mut motor = motor.clone();
    motor.advance(PERIOD_S, drive(phase_deg));
    let params = motor.params();
    let speed = motor.speed_deg_per_s() * counts_per_deg(params);
    let hold = params.hold_speed_deg_per_s * counts_per_deg(params);
    let coast = (speed.abs() - hold).max(0.0) * params.lag_ms * 1e-3;
    motor.angle_counts() + speed.signum() * coast
}

impl PositionController for Planner {
    fn step(&mut self, position_counts: f64, setpoint_counts: f64) -> ControlOutput {
        self.step_along(position_counts, setpoint_counts, Along::Held)
    }

    fn step_along(
        &mut self,
        position_counts: f64,
        setpoint_counts: f64,
        along: Along,
    ) -> ControlOutput {
        self.follow(position_counts);
        // Not signum: that of 0 is 1.
        let direction = match setpoint_counts.partial_cmp(&position_counts) {
            Some(std::cmp::Ordering::Greater) => 1.0,
            Some(std::cmp::Ordering::Less) => -1.0,
            _ => 0.0,
        };
        // The exact copy runs from the first tick; a copy put off needs the
        // move's way for its top speed.
        let exact = self.knowledge == Knowledge::Exact;
        if self.copies.is_empty() && (exact || direction != 0.0) {
            self.copies = copies(&self.truth, self.knowledge, position_counts, direction)
                .into_iter()
                .map(|motor| MotorCopy {
                    motor,
                    corrected_counts: 0.0,
                })
                .collect();
        }
        let output = if along.moving() {
            self.fallback
                .step_along(position_counts, setpoint_counts, along)
        } else {
            let phase_deg = if self.copies.is_empty() {
                0.0
            } else {
                self.plan(setpoint_counts)
            };
            ControlOutput {
                u0: phase_deg,
                phase_deg,
                innovation: 0.0,
            }
        };
        self.applied_deg = output.phase_deg;
        output
    }

    fn observe(&mut self, position_counts: f64) {
        self.follow(position_counts);
        self.applied_deg = 0.0;
        self.fallback.observe(position_counts);
    }

    fn health(&self) -> Health {
        Health::Healthy
    }

    fn telemetry(&self) -> Telemetry {
        self.fallback.telemetry()
    }
}

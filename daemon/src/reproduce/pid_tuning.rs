//! The fixed-gain baseline, tuned the way an engineer would on the bench:
//! on the cold motor, by trying a grid of gains on the paper's step both
//! ways and keeping the fastest that ends exactly on target without passing it.

use serde::Serialize;

use super::table2::ReproduceError;
use super::{PAPER_FROM_COUNTS, PAPER_TO_COUNTS, PERIOD_NS, STEP_TICKS};
use crate::offline::run_step;
use usm_control::motor::MotorParams;
use usm_control::{PidConfig, PidController};

const KP: [f64; 8] = [1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0];
const KI: [f64; 7] = [0.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0];
const KD: [f64; 6] = [0.0, 0.001, 0.002, 0.005, 0.01, 0.02];

#[derive(Debug, Clone, Copy, Serialize)]
pub struct TunedPid {
    pub kp_deg_per_count: f64,
    pub ki_deg_per_count_s: f64,
    pub kd_deg_s_per_count: f64,
    /// Slower of the two cold steps, seconds.
    pub cold_response_s: f64,
    pub candidates_tried: usize,
}

impl TunedPid {
    pub fn config(&self) -> PidConfig {
        PidConfig {
            kp: self.kp_deg_per_count,
            ki: self.ki_deg_per_count_s,
            kd: self.kd_deg_s_per_count,
            phase_limit_deg: 90.0,
            period_s: f64::from(PERIOD_NS) * 1e-9,
        }
    }
}

/// Grid search on the cold motor (thermal drift off).
pub fn tune_on_cold_motor(motor: MotorParams) -> Result<TunedPid, ReproduceError> {
    let cold = MotorParams {
        thermal_drift: false,
        ..motor
    };
    // (score: errors, overshoot, time) — lower is better.
    let mut best: Option<((i64, i64, f64), TunedPid)> = None;
    let mut tried = 0;
    for kp in KP {
        for ki in KI {
            for kd in KD {
                tried += 1;
                let config = PidConfig {
                    kp,
                    ki,
                    kd,
                    phase_limit_deg: 90.0,
                    period_s: f64::from(PERIOD_NS) * 1e-9,
                };
                let mut errors = 0;
                let mut overshoot = 0;
                let mut slowest = 0.0f64;
                for (from, to) in [
                    (PAPER_FROM_COUNTS, PAPER_TO_COUNTS),
                    (PAPER_TO_COUNTS, PAPER_FROM_COUNTS),
                ] {
                    let metrics = run_step(
                        cold,
                        PidController::new(config)?,
                        PERIOD_NS,
                        from,
                        to,
                        STEP_TICKS,
                        false,
                    )?
                    .metrics;
                    errors += metrics.final_error_counts.abs();
                    overshoot += metrics.overshoot_counts;
                    slowest = slowest.max(metrics.response_time_s.unwrap_or(f64::INFINITY));
                }
                let score = (errors, overshoot, slowest);
                let better = best.as_ref().is_none_or(|(b, _)| {
                    (score.0, score.1) < (b.0, b.1)
                        || ((score.0, score.1) == (b.0, b.1) && score.2 < b.2)
                });
                if better {
                    best = Some((
                        score,
                        TunedPid {
                            kp_deg_per_count: kp,
                            ki_deg_per_count_s: ki,
                            kd_deg_s_per_count: kd,
                            cold_response_s: slowest,
                            candidates_tried: 0,
                        },
                    ));
                }
            }
        }
    }
    let (_, mut tuned) = best.expect("the grid is not empty");
    tuned.candidates_tried = tried;
    Ok(tuned)
}

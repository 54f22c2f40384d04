//! The copies of the motor the planner plans on: the motor itself, the
//! motor with its model put off (lag, dead-zone, load), or a grid of loads
//! and dead-zones for the readings to choose from.

use usm_control::motor::{MotorParams, SimulatedMotor};

/// Loads the grid spans each way, share of the top speed.
const GRID_LOAD_SPAN: f64 = 0.3;
const GRID_LOAD_STEP: f64 = 0.025;
/// Dead-zones the grid spans, degrees.
const GRID_DEAD_ZONE_DEG: (f64, f64) = (1.0, 10.0);
const GRID_DEAD_ZONE_STEP_DEG: f64 = 0.25;

/// What the planner is told of the motor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Knowledge {
    /// Its parameters exactly: the copy runs as the motor does.
    Exact,
    /// Its parameters with the lag scaled, the dead-zone widened (degrees,
    /// negative narrows) and the load left out (the top speed the move's
    /// way kept, as one run at the phase limit measures it).
    Off {
        lag_factor: f64,
        dead_zone_offset_deg: f64,
        load_known: bool,
    },
    /// The lag and the move's top speed; the load and dead-zone found by
    /// the readings among a grid of them.
    Grid,
}

impl Knowledge {
    /// Whether the copies are kept inside the count a clean encoder reads.
    pub fn corrected(&self) -> bool {
        *self != Knowledge::Exact
    }
}

/// The copies for a move towards `direction` (±1) of a motor `truth`,
/// from rest at the encoder's count `position_counts` (before the motor
/// has been driven).
pub fn copies(
    truth: &MotorParams,
    knowledge: Knowledge,
    position_counts: f64,
    direction: f64,
) -> Vec<SimulatedMotor> {
    // The top speed towards `direction` stays what the motor has, whatever
    // the load the copy is given: A·(1 − direction·load).
    let top_speed_that_way = truth.max_speed_deg_per_s * (1.0 - direction * truth.load_fraction);
    let with = |lag_ms: f64, dead_zone_deg: f64, load_fraction: f64| MotorParams {
        max_speed_deg_per_s: top_speed_that_way / (1.0 - direction * load_fraction),
        load_fraction,
        dead_zone_deg,
        lag_ms,
        encoder_noise_counts: 0.0,
        initial_position_counts: 0,
        ..*truth
    };
    let params: Vec<MotorParams> = match knowledge {
        Knowledge::Exact => vec![MotorParams {
            initial_position_counts: 0,
            ..*truth
        }],
        Knowledge::Off {
            lag_factor,
            dead_zone_offset_deg,
            load_known,
        } => vec![with(
            truth.lag_ms * lag_factor,
            (truth.dead_zone_deg + dead_zone_offset_deg).max(0.0),
            if load_known { truth.load_fraction } else { 0.0 },
        )],
        Knowledge::Grid => {
            let loads = (GRID_LOAD_SPAN / GRID_LOAD_STEP).round() as i32;
            let (lowest_deg, highest_deg) = GRID_DEAD_ZONE_DEG;
            let dead_zones = ((highest_deg - lowest_deg) / GRID_DEAD_ZONE_STEP_DEG).round() as i32;
            (-loads..=loads)
                .flat_map(|load| {
                    (0..=dead_zones).map(move |dead_zone| {
                        with(
                            truth.lag_ms,
                            lowest_deg + f64::from(dead_zone) * GRID_DEAD_ZONE_STEP_DEG,
                            f64::from(load) * GRID_LOAD_STEP,
                        )
                    })
                })
                .collect()
        }
    };
    params
        .into_iter()
        .filter_map(|params| SimulatedMotor::new(params).ok())
        .map(|mut motor| {
            // The exact copy starts where the motor does, inside its count.
            if knowledge != Knowledge::Exact {
                motor.place(position_counts + 0.5, 0.0);
            }
            motor
        })
        .collect()
}

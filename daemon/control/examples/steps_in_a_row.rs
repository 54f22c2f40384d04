//! One controller through 21 moves in a row on one simulated motor, as a
//! daemon that runs for hours sees them (`usmd reproduce family` starts a
//! fresh controller for every move). Prints, for the whole sequence, the
//! ticks spent outside ±1 count of each target, the counts passed, and
//! the dead-zone estimates the learner ends with.
//!
//! `cargo run --release -p usm-control --example steps_in_a_row -- LAG_MS LOAD DEAD_ZONE_DEG MAX_SPEED_DEG_PER_S`

use std::io::Write;

use usm_control::motor::{MotorParams, SimulatedMotor};
use usm_control::{ControllerConfig, DriveCommand, SelfTuningController};

const TARGETS_COUNTS: [i64; 21] = [
    20, 0, 980, 0, -20, 0, -980, 0, 40, 60, 80, 60, 40, 0, 500, 0, -500, -480, -460, -980, 0,
];
const TICKS_PER_MOVE: u64 = 800;
const PERIOD_S: f64 = 1.024e-3;
const USAGE: &str =
    "usage: steps_in_a_row LAG_MS LOAD DEAD_ZONE_DEG MAX_SPEED_DEG_PER_S (for example 2 0 2.2 170)";

fn main() {
    if let Err(words) = run() {
        eprintln!("steps_in_a_row: {words}");
        std::process::exit(2);
    }
}

fn run() -> Result<(), String> {
    let numbers = std::env::args()
        .skip(1)
        .map(|arg| {
            arg.parse::<f64>()
                .map_err(|_| format!("'{arg}' is not a number; {USAGE}"))
        })
        .collect::<Result<Vec<f64>, String>>()?;
    let [lag_ms, load_fraction, dead_zone_deg, max_speed_deg_per_s] = numbers[..] else {
        return Err(USAGE.to_string());
    };
    let motor = MotorParams {
        lag_ms,
        load_fraction,
        dead_zone_deg,
        max_speed_deg_per_s,
        ..MotorParams::default()
    };
    let mut motor = SimulatedMotor::new(motor).map_err(|e| e.to_string())?;
    let mut controller =
        SelfTuningController::new(ControllerConfig::default()).map_err(|e| e.to_string())?;
    let (mut outside_ticks, mut passed_counts) = (0, 0);
    let mut moves = Vec::new();
    for &target in &TARGETS_COUNTS {
        let start = motor.encoder_counts();
        let direction = (target - start).signum();
        let (mut last_outside, mut passed) = (0, 0);
        for tick in 0..TICKS_PER_MOVE {
            let position = motor.encoder_counts();
            if (position - target).abs() > 1 {
                last_outside = tick + 1;
            }
            passed = passed.max((position - target) * direction);
            let output = controller.next_control_output(position as f64, target as f64);
            let drive = DriveCommand {
                enabled: true,
                phase_deg: output.phase_deg,
            };
            motor.advance(PERIOD_S, drive);
        }
        outside_ticks += last_outside;
        passed_counts += passed;
        moves.push(format!("{start}→{target}: {last_outside}/{passed}"));
    }
    let learned = controller.state().dead_zone;
    // A closed pipe (`| head -1`) ends the output, not the run in a panic.
    let mut out = std::io::stdout().lock();
    let _ = writeln!(
        out,
        "outside ±1 count {outside_ticks} ticks, passed {passed_counts} counts, dead-zone estimate +{:.1}° −{:.1}°",
        learned.positive_deg, learned.negative_deg
    );
    let _ = writeln!(
        out,
        "each move (ticks outside ±1 / counts passed): {}",
        moves.join("  ")
    );
    Ok(())
}

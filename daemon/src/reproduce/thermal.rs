//! Past the paper, 1: ten minutes of repeated steps while the stator heats,
//! the self-tuning controller against a PID tuned on the cold motor.

use serde::Serialize;

use super::pid_tuning::{TunedPid, tune_on_cold_motor};
use super::series::SeriesSummary;
use super::table2::ReproduceError;
use super::{PAPER_FROM_COUNTS, PAPER_TO_COUNTS, PERIOD_NS};
use crate::loop_body::LoopCommand;
use crate::offline::{StepMetrics, StepSeries, virtual_runner};
use crate::runner::LoopStatus;
use usm_control::motor::MotorParams;
use usm_control::{
    ControllerConfig, PidController, PositionController, SelfTuningController, U0History,
};

/// Ticks between step commands (0.512 s): a busy axis, moving 40 % of the time.
pub const STEP_EVERY_TICKS: u64 = 500;
/// Ten minutes of ticks.
pub const RUN_TICKS: u64 = 585_938;
/// The trace keeps one point per this many ticks (0.1 s).
const TRACE_EVERY_TICKS: u64 = 98;

#[derive(Debug, Clone, Copy, Serialize)]
pub struct TracePoint {
    pub time_s: f64,
    pub rise_k: f64,
    pub max_speed_deg_per_s: f64,
    pub dead_zone_deg: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct ControllerRun {
    pub name: String,
    pub summary: SeriesSummary,
    /// Response time of each step, seconds (None: did not settle).
    pub response_times_s: Vec<Option<f64>>,
    pub final_errors_counts: Vec<i64>,
    pub overshoots_counts: Vec<i64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct ThermalReport {
    pub motor: MotorParams,
    pub pid: TunedPid,
    pub step_every_s: f64,
    pub duration_s: f64,
    pub runs: Vec<ControllerRun>,
    pub trace: Vec<TracePoint>,
}

/// Commands at their ticks, and the (command id, target) of each step.
pub type StepScript = (Vec<(u64, LoopCommand)>, Vec<(u64, i64)>);

/// Commands alternating 20 ↔ 1000 counts.
pub fn step_script(ticks: u64, every: u64) -> StepScript {
    let mut script = Vec::new();
    let mut steps = Vec::new();
    let mut id = 1;
    let mut tick = 1;
    // Only steps whose whole window fits in the run.
    while tick + every <= ticks {
        let counts = if id % 2 == 1 {
            PAPER_TO_COUNTS
        } else {
            PAPER_FROM_COUNTS
        };
        script.push((tick, LoopCommand::SetpointAbsolute { id, counts }));
        steps.push((id, counts));
        id += 1;
        tick += every;
    }
    (script, steps)
}

/// Runs one controller through the profile; the trace of the motor's state
/// is filled when `trace` is given.
pub fn run_profile<C: PositionController>(
    motor: MotorParams,
    controller: C,
    ticks: u64,
    every: u64,
    mut trace: Option<&mut Vec<TracePoint>>,
) -> Result<Vec<StepMetrics>, ReproduceError> {
    let (script, steps) = step_script(ticks, every);
    let period_s = f64::from(PERIOD_NS) * 1e-9;
    let motor = MotorParams {
        initial_position_counts: PAPER_FROM_COUNTS,
        ..motor
    };
    let series = StepSeries::new(PAPER_FROM_COUNTS, &steps, period_s);
    let mut runner = virtual_runner(motor, controller, PERIOD_NS, script, series)?;
    let status = LoopStatus::default();
    for tick in 0..ticks {
        runner.step(&status);
        if let Some(points) = trace.as_deref_mut()
            && tick % TRACE_EVERY_TICKS == 0
        {
            let motor = runner.body.backend().motor();
            let (max_speed, dead_zone) = motor.present_characteristic();
            points.push(TracePoint {
                time_s: tick as f64 * period_s,
                rise_k: motor.thermal().rise_k,
                max_speed_deg_per_s: max_speed,
                dead_zone_deg: dead_zone,
            });
        }
    }
    Ok(runner.sink.finish())
}

fn controller_run(name: &str, steps: &[StepMetrics]) -> ControllerRun {
    ControllerRun {
        name: name.to_string(),
        summary: SeriesSummary::of(steps),
        response_times_s: steps.iter().map(|s| s.response_time_s).collect(),
        final_errors_counts: steps.iter().map(|s| s.final_error_counts).collect(),
        overshoots_counts: steps.iter().map(|s| s.overshoot_counts).collect(),
    }
}

pub fn reproduce(
    motor: MotorParams,
    base: &ControllerConfig,
    ticks: u64,
) -> Result<ThermalReport, ReproduceError> {
    let warm = MotorParams {
        thermal_drift: true,
        ..motor
    };
    let pid = tune_on_cold_motor(motor)?;
    let mut trace = Vec::new();
    let mut runs = Vec::new();

    let stc = SelfTuningController::new(*base)?;
    runs.push(controller_run(
        "self-tuning (as configured)",
        &run_profile(warm, stc, ticks, STEP_EVERY_TICKS, Some(&mut trace))?,
    ));
    let learning = SelfTuningController::new(ControllerConfig {
        dead_zone_learning: true,
        ..*base
    })?;
    runs.push(controller_run(
        "self-tuning + dead-zone learning",
        &run_profile(warm, learning, ticks, STEP_EVERY_TICKS, None)?,
    ));
    let paper = SelfTuningController::new(ControllerConfig {
        u0_history: U0History::Commanded,
        ..super::fixed_kp(base)
    })?;
    runs.push(controller_run(
        "self-tuning as printed (u0-history=commanded)",
        &run_profile(warm, paper, ticks, STEP_EVERY_TICKS, None)?,
    ));
    runs.push(controller_run(
        "PID tuned on the cold motor",
        &run_profile(
            warm,
            PidController::new(pid.config())?,
            ticks,
            STEP_EVERY_TICKS,
            None,
        )?,
    ));
    Ok(ThermalReport {
        motor: warm,
        pid,
        step_every_s: STEP_EVERY_TICKS as f64 * f64::from(PERIOD_NS) * 1e-9,
        duration_s: ticks as f64 * f64::from(PERIOD_NS) * 1e-9,
        runs,
        trace,
    })
}

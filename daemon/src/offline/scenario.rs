//! Runs on the virtual clock: a motor, a controller, commands at given
//! ticks, and a sink that sees every sample. The same `Runner` and
//! `LoopBody` as the daemon; only the clock differs.

use thiserror::Error;
use usm_shm_schema::StateSample;

use super::metrics::{StepMetrics, StepObserver};
use super::simulated::simulated_loop_with;
use crate::backend::SimBackend;
use crate::loop_body::LoopCommand;
use crate::runner::{LoopStatus, NullSink, Runner, ScriptedCommands, StateSink, Tee, VirtualClock};
use usm_control::PositionController;
use usm_control::motor::{MotorParams, MotorParamsError};

#[derive(Debug, Error)]
pub enum ScenarioError {
    #[error(transparent)]
    Motor(#[from] MotorParamsError),
}

/// The loop on the simulated motor and the virtual clock, commands released
/// at their ticks, samples into `sink`: step it and look inside as needed.
pub type VirtualRunner<C, S> = Runner<SimBackend, C, VirtualClock, ScriptedCommands, S>;

pub fn virtual_runner<C: PositionController, S: StateSink>(
    motor: MotorParams,
    controller: C,
    period_ns: u32,
    script: Vec<(u64, LoopCommand)>,
    sink: S,
) -> Result<VirtualRunner<C, S>, ScenarioError> {
    let body = simulated_loop_with(motor, controller, period_ns, true)?;
    Ok(Runner::new(
        body,
        VirtualClock::new(period_ns.into()),
        ScriptedCommands::new(script),
        sink,
    ))
}

/// Runs `ticks` ticks with `script` (commands released at their tick) into `sink`.
pub fn run_script<C: PositionController, S: StateSink>(
    motor: MotorParams,
    controller: C,
    period_ns: u32,
    script: Vec<(u64, LoopCommand)>,
    ticks: u64,
    sink: S,
) -> Result<S, ScenarioError> {
    let mut runner = virtual_runner(motor, controller, period_ns, script, sink)?;
    let status = LoopStatus::default();
    for _ in 0..ticks {
        runner.step(&status);
    }
    Ok(runner.sink)
}

/// [`run_script`] with an `observer` (the run's figures) beside `sink`.
pub fn run_observed<C: PositionController, O: StateSink, S: StateSink>(
    (motor, controller, period_ns): (MotorParams, C, u32),
    script: Vec<(u64, LoopCommand)>,
    ticks: u64,
    observer: O,
    sink: S,
) -> Result<(O, S), ScenarioError> {
    let Tee(observer, sink) = run_script(
        motor,
        controller,
        period_ns,
        script,
        ticks,
        Tee(observer, sink),
    )?;
    Ok((observer, sink))
}

/// One step, its figures, and (if asked) every sample.
#[derive(Debug, Clone)]
pub struct StepRun {
    pub metrics: StepMetrics,
    pub samples: Vec<StateSample>,
}

/// The motor starts at `from_counts` (the loop holds it there), the step to
/// `to_counts` is commanded at tick 1, and the run lasts `ticks` ticks.
pub fn run_step<C: PositionController>(
    motor: MotorParams,
    controller: C,
    period_ns: u32,
    from_counts: i64,
    to_counts: i64,
    ticks: u64,
    keep_samples: bool,
) -> Result<StepRun, ScenarioError> {
    let (run, _) = run_step_into(
        motor,
        controller,
        period_ns,
        (from_counts, to_counts),
        ticks,
        keep_samples,
        NullSink,
    )?;
    Ok(run)
}

/// [`run_step`] judged on the mean of the last `averaged_readings`
/// readings (see [`StepObserver::averaging`]), without keeping samples.
pub fn run_step_averaged<C: PositionController>(
    motor: MotorParams,
    controller: C,
    period_ns: u32,
    (from_counts, to_counts): (i64, i64),
    ticks: u64,
    averaged_readings: usize,
) -> Result<StepRun, ScenarioError> {
    let (run, _) = run_step_observed(
        motor,
        controller,
        period_ns,
        (from_counts, to_counts),
        ticks,
        (false, averaged_readings),
        NullSink,
    )?;
    Ok(run)
}

/// [`run_step`] that also feeds every sample and snapshot to `sink` (a recording).
pub fn run_step_into<C: PositionController, S: StateSink>(
    motor: MotorParams,
    controller: C,
    period_ns: u32,
    (from_counts, to_counts): (i64, i64),
    ticks: u64,
    keep_samples: bool,
    sink: S,
) -> Result<(StepRun, S), ScenarioError> {
    run_step_observed(
        motor,
        controller,
        period_ns,
        (from_counts, to_counts),
        ticks,
        (keep_samples, 1),
        sink,
    )
}

fn run_step_observed<C: PositionController, S: StateSink>(
    motor: MotorParams,
    controller: C,
    period_ns: u32,
    (from_counts, to_counts): (i64, i64),
    ticks: u64,
    (keep_samples, averaged_readings): (bool, usize),
    sink: S,
) -> Result<(StepRun, S), ScenarioError> {
    let motor = MotorParams {
        initial_position_counts: from_counts,
        ..motor
    };
    motor.validate()?;
    let script = vec![(
        1,
        LoopCommand::SetpointAbsolute {
            id: 1,
            counts: to_counts,
        },
    )];
    let observer = StepObserver::new(
        from_counts,
        to_counts,
        1,
        f64::from(period_ns) * 1e-9,
        keep_samples,
    )
    .averaging(averaged_readings);
    let (observer, sink) = run_observed(
        (motor, controller, period_ns),
        script,
        ticks,
        observer,
        sink,
    )?;
    let run = StepRun {
        metrics: observer.finish(),
        samples: observer.samples.unwrap_or_default(),
    };
    Ok((run, sink))
}

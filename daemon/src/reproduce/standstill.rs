//! Past the paper, 3: ten minutes at rest between two identical steps. The
//! paper's RLS with ρ = 0.99 would wind up (P grows ×1/ρ per tick in every
//! direction the resting regressor does not excite, overflowing f64 within
//! about a minute); covariance resetting keeps it bounded, and the step
//! after the rest must behave as well as the one before it.

use serde::Serialize;

use super::table2::ReproduceError;
use super::{PAPER_FROM_COUNTS, PAPER_TO_COUNTS, PERIOD_NS};
use crate::loop_body::LoopCommand;
use crate::offline::{StepMetrics, StepSeries, virtual_runner};
use crate::runner::LoopStatus;
use usm_control::motor::MotorParams;
use usm_control::{ControllerConfig, SelfTuningController};

/// Ticks given to each step before the rest starts (1.5 s).
pub const STEP_TICKS: u64 = 1465;
/// Ten minutes of rest.
pub const REST_TICKS: u64 = 585_938;

#[derive(Debug, Clone, Serialize)]
pub struct StandstillReport {
    pub rest_s: f64,
    pub first: StepMetrics,
    pub after_rest: StepMetrics,
    pub p_trace_max_during_rest: f64,
    pub p_trace_at_end_of_rest: f64,
    pub p_trace_bound: f64,
    pub theta_before_rest: Vec<f64>,
    pub theta_after_rest: Vec<f64>,
    pub estimator_resets: u64,
    /// Times P went back to P0 (covariance resetting, the wind-up protection).
    pub covariance_resets: u64,
    /// trace(P) once per second of the run, for the figure.
    pub p_trace_per_second: Vec<f64>,
    /// (seconds since the step, position − target in counts) of each step, for the figure.
    #[serde(skip)]
    pub first_error: Vec<(f64, f64)>,
    #[serde(skip)]
    pub after_rest_error: Vec<(f64, f64)>,
}

pub fn reproduce(
    motor: MotorParams,
    config: ControllerConfig,
    rest_ticks: u64,
) -> Result<StandstillReport, ReproduceError> {
    let steps = TwoSteps::around_rest(rest_ticks);
    let motor = MotorParams {
        initial_position_counts: PAPER_FROM_COUNTS,
        ..motor
    };
    let controller = SelfTuningController::new(config)?;
    let mut runner = virtual_runner(motor, controller, PERIOD_NS, steps.script(), steps.series())?;
    let status = LoopStatus::default();
    let mut watch = RestWatch::new(steps);
    for tick in 0..steps.end() {
        runner.step(&status);
        watch.observe(
            tick,
            runner.body.position_counts(),
            runner.body.controller(),
        );
    }
    let estimator_resets = runner.body.controller().estimator_resets();
    let covariance_resets = runner.body.controller().covariance_resets();
    let metrics = runner.sink.finish();
    Ok(StandstillReport {
        rest_s: rest_ticks as f64 * f64::from(PERIOD_NS) * 1e-9,
        first: metrics[0],
        after_rest: metrics[1],
        p_trace_max_during_rest: watch.p_trace_max_during_rest,
        p_trace_at_end_of_rest: watch.p_trace_at_end_of_rest,
        p_trace_bound: config.p_trace_max,
        theta_before_rest: watch.theta_before_rest,
        theta_after_rest: watch.theta_after_rest,
        estimator_resets,
        covariance_resets,
        p_trace_per_second: watch.p_trace_per_second,
        first_error: watch.first_error,
        after_rest_error: watch.after_rest_error,
    })
}

/// The paper's step at tick 1, the rest, then a second step as far again.
#[derive(Debug, Clone, Copy)]
struct TwoSteps {
    second_at: u64,
    second_target: i64,
}

impl TwoSteps {
    fn around_rest(rest_ticks: u64) -> TwoSteps {
        TwoSteps {
            second_at: 1 + STEP_TICKS + rest_ticks,
            second_target: PAPER_TO_COUNTS + (PAPER_TO_COUNTS - PAPER_FROM_COUNTS),
        }
    }

    /// Ticks of the whole run: the second step gets as long as the first.
    fn end(self) -> u64 {
        self.second_at + STEP_TICKS
    }

    fn script(self) -> Vec<(u64, LoopCommand)> {
        vec![
            (
                1,
                LoopCommand::SetpointAbsolute {
                    id: 1,
                    counts: PAPER_TO_COUNTS,
                },
            ),
            (
                self.second_at,
                LoopCommand::SetpointAbsolute {
                    id: 2,
                    counts: self.second_target,
                },
            ),
        ]
    }

    fn series(self) -> StepSeries {
        StepSeries::new(
            PAPER_FROM_COUNTS,
            &[(1, PAPER_TO_COUNTS), (2, self.second_target)],
            f64::from(PERIOD_NS) * 1e-9,
        )
    }
}

/// What the run shows tick by tick: each step's error, trace(P) through the
/// rest, and θ either side of it.
struct RestWatch {
    steps: TwoSteps,
    ticks_per_second: u64,
    period_s: f64,
    p_trace_max_during_rest: f64,
    p_trace_at_end_of_rest: f64,
    theta_before_rest: Vec<f64>,
    theta_after_rest: Vec<f64>,
    p_trace_per_second: Vec<f64>,
    first_error: Vec<(f64, f64)>,
    after_rest_error: Vec<(f64, f64)>,
}

impl RestWatch {
    fn new(steps: TwoSteps) -> RestWatch {
        RestWatch {
            steps,
            ticks_per_second: (1e9 / f64::from(PERIOD_NS)).round() as u64,
            period_s: f64::from(PERIOD_NS) * 1e-9,
            p_trace_max_during_rest: 0.0,
            p_trace_at_end_of_rest: 0.0,
            theta_before_rest: Vec::new(),
            theta_after_rest: Vec::new(),
            p_trace_per_second: Vec::new(),
            first_error: Vec::new(),
            after_rest_error: Vec::new(),
        }
    }

    fn observe(&mut self, tick: u64, position: i64, controller: &SelfTuningController) {
        let TwoSteps {
            second_at,
            second_target,
        } = self.steps;
        if (1..=STEP_TICKS).contains(&tick) {
            self.first_error.push((
                (tick - 1) as f64 * self.period_s,
                (position - PAPER_TO_COUNTS) as f64,
            ));
        }
        if tick >= second_at {
            self.after_rest_error.push((
                (tick - second_at) as f64 * self.period_s,
                (position - second_target) as f64,
            ));
        }
        if tick == STEP_TICKS {
            self.theta_before_rest = controller.theta().to_vec();
        }
        if tick > STEP_TICKS && tick < second_at {
            self.p_trace_max_during_rest = self.p_trace_max_during_rest.max(controller.p_trace());
        }
        if tick + 1 == second_at {
            self.p_trace_at_end_of_rest = controller.p_trace();
            self.theta_after_rest = controller.theta().to_vec();
        }
        if tick.is_multiple_of(self.ticks_per_second) {
            self.p_trace_per_second.push(controller.p_trace());
        }
    }
}

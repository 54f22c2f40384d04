//! When the estimator fails (the controller had to re-initialise it, θ or P
//! are not finite, trace(P) is past its bound, or b0 lost its sign), the
//! loop either drives on with the fixed-gain fallback or trips, as
//! configured; the fallback still positions the motor. The controller
//! judges its own health (its unit tests check the judgement); here a
//! controller reports each failure and the loop must react.

use usm_control::motor::{MotorParams, SimulatedMotor};
use usm_control::{
    ControlOutput, ControllerConfig, ControllerState, Health, PositionController,
    SelfTuningController, Telemetry,
};
use usm_shm_schema::{FaultCode, LawCode, Mode, StateSample};
use usmd::backend::SimBackend;
use usmd::loop_body::{LoopBody, LoopCommand, LoopSettings, TickTiming};
use usmd::supervisor::{EstimatorFault, SupervisorConfig};

const LAW_CODE_FALLBACK: u32 = LawCode::Fallback as u32;

const PERIOD_NS: u32 = 1_024_000;

/// How the estimator goes wrong from tick `fails_at` on.
#[derive(Clone, Copy)]
enum Failure {
    /// θ reads NaN, as after a numerical blow-up.
    NotFinite,
    /// trace(P) reads twice its bound, as if the wind-up guard had failed.
    TraceOverBound,
    /// b0 reads negative: the motor would seem to run backwards.
    B0SignLost,
}

/// The real controller, whose estimate goes bad from tick `fails_at` on.
struct FailingEstimator {
    inner: SelfTuningController,
    ticks: u64,
    fails_at: u64,
    failure: Failure,
}

impl FailingEstimator {
    fn failed(&self) -> bool {
        self.ticks >= self.fails_at
    }
}

impl PositionController for FailingEstimator {
    fn step(&mut self, position: f64, setpoint: f64) -> ControlOutput {
        self.ticks += 1;
        self.inner.step(position, setpoint)
    }
    fn observe(&mut self, position: f64) {
        self.inner.observe(position)
    }
    fn health(&self) -> Health {
        match self.failure {
            _ if !self.failed() => self.inner.health(),
            Failure::NotFinite => Health::NotFinite,
            Failure::TraceOverBound | Failure::B0SignLost => Health::PastBounds,
        }
    }
    fn telemetry(&self) -> Telemetry {
        self.inner.telemetry()
    }
    fn state(&self) -> Option<ControllerState> {
        Some(self.inner.state())
    }
}

fn axis(action: EstimatorFault) -> LoopBody<SimBackend, FailingEstimator> {
    axis_failing(action, Failure::NotFinite)
}

fn axis_failing(
    action: EstimatorFault,
    failure: Failure,
) -> LoopBody<SimBackend, FailingEstimator> {
    let config = ControllerConfig::default();
    let controller = FailingEstimator {
        inner: SelfTuningController::new(config).unwrap(),
        ticks: 0,
        fails_at: 300,
        failure,
    };
    let motor = SimulatedMotor::new(MotorParams::default()).unwrap();
    let backend = SimBackend::new(motor, f64::from(PERIOD_NS) * 1e-9);
    let supervisor = SupervisorConfig {
        estimator_fault: action,
        ..SupervisorConfig::default()
    };
    let settings = LoopSettings {
        supervisor,
        ..LoopSettings::new(PERIOD_NS, true)
    };
    LoopBody::new(backend, controller, settings)
}

/// The first tick, then a setpoint of 1000 counts; the next tick is 1.
fn move_to_1000(body: &mut LoopBody<SimBackend, FailingEstimator>) {
    run(body, 0, 1);
    body.apply(LoopCommand::SetpointAbsolute {
        id: 1,
        counts: 1000,
    });
}

fn run(body: &mut LoopBody<SimBackend, FailingEstimator>, from: u64, ticks: u64) -> StateSample {
    let mut sample = StateSample::default();
    for tick in from..from + ticks {
        let timing = TickTiming {
            tick,
            timestamp_ns: tick * u64::from(PERIOD_NS),
            elapsed_periods: u32::from(tick > 0),
            wakeup_latency_ns: 0,
            overruns: 0,
        };
        body.tick(&timing, &mut sample);
    }
    sample
}

#[test]
fn the_fallback_drives_on_and_still_positions() {
    let mut body = axis(EstimatorFault::FixedGain);
    move_to_1000(&mut body);
    let before = run(&mut body, 1, 298);
    assert_ne!(before.law, LAW_CODE_FALLBACK);
    let after = run(&mut body, 299, 3000);
    assert!(body.in_fallback());
    assert_eq!(after.law, LAW_CODE_FALLBACK);
    assert_eq!(body.mode(), Mode::Enabled);
    assert!(
        (after.position_counts - 1000).abs() <= 30,
        "the fallback left the axis at {}",
        after.position_counts
    );
    // A new move under the fallback.
    body.apply(LoopCommand::SetpointAbsolute { id: 2, counts: 0 });
    let back = run(&mut body, 3299, 3000);
    assert!(back.position_counts.abs() <= 30, "{}", back.position_counts);
    // Disable and enable leave the fallback.
    body.apply(LoopCommand::Disable { id: 3 });
    body.apply(LoopCommand::Enable { id: 4 });
    assert!(!body.in_fallback());
}

#[test]
fn configured_to_trip_it_trips() {
    let mut body = axis(EstimatorFault::Trip);
    move_to_1000(&mut body);
    let sample = run(&mut body, 1, 400);
    assert_eq!(body.mode(), Mode::Fault);
    assert_eq!(body.fault(), FaultCode::Estimator);
    assert_eq!(sample.phase_deg, 0.0);
    assert!(FaultCode::Estimator.describe().contains("estimator"));
}

#[test]
fn trace_past_its_bound_and_b0_without_its_sign_are_failures_too() {
    for failure in [Failure::TraceOverBound, Failure::B0SignLost] {
        let mut body = axis_failing(EstimatorFault::Trip, failure);
        move_to_1000(&mut body);
        let healthy = run(&mut body, 1, 298);
        assert_eq!(body.mode(), Mode::Enabled, "tripped before the failure");
        assert!(healthy.position_counts > 0);
        let sample = run(&mut body, 299, 100);
        assert_eq!(body.mode(), Mode::Fault);
        assert_eq!(body.fault(), FaultCode::Estimator);
        assert_eq!(sample.phase_deg, 0.0);

        let mut body = axis_failing(EstimatorFault::FixedGain, failure);
        move_to_1000(&mut body);
        let after = run(&mut body, 1, 3300);
        assert!(body.in_fallback());
        assert_eq!(body.mode(), Mode::Enabled);
        assert!(
            (after.position_counts - 1000).abs() <= 30,
            "{}",
            after.position_counts
        );
    }
}

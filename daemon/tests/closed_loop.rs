//! The controller closing the loop on the simulated motor, on the virtual
//! clock: the paper's step must end exactly on target without overshoot.

use usm_shm_schema::StateSample;
use usmd::backend::SimBackend;
use usmd::control::{ControllerConfig, SelfTuningController};
use usmd::loop_body::{LoopBody, LoopCommand};
use usmd::motor::{MotorParams, SimulatedMotor};
use usmd::runner::{LoopStatus, RecordingSink, Runner, ScriptedCommands, VirtualClock};

const PERIOD_NS: u32 = 1_024_000;

fn run_step(config: ControllerConfig, from: i64, to: i64, ticks: usize) -> Vec<StateSample> {
    let motor = SimulatedMotor::new(MotorParams {
        initial_position_counts: from,
        ..MotorParams::default()
    })
    .unwrap();
    let backend = SimBackend::new(motor, f64::from(PERIOD_NS) * 1e-9);
    let controller = SelfTuningController::new(config).unwrap();
    let body = LoopBody::new(backend, controller, PERIOD_NS, true);
    let script = ScriptedCommands::new(vec![(
        1,
        LoopCommand::SetpointAbsolute { id: 1, counts: to },
    )]);
    let mut runner = Runner::new(
        body,
        VirtualClock::new(PERIOD_NS.into()),
        script,
        RecordingSink::default(),
    );
    let status = LoopStatus::default();
    for _ in 0..ticks {
        runner.step(&status);
    }
    runner.sink.samples
}

/// First tick from which the position stays within ±1 count of the target.
fn settling_tick(samples: &[StateSample], target: i64) -> Option<usize> {
    let last_outside = samples
        .iter()
        .rposition(|s| (s.position_counts - target).abs() > 1)?;
    (last_outside + 1 < samples.len()).then_some(last_outside + 1)
}

#[test]
fn paper_step_ends_on_target_without_overshoot() {
    let samples = run_step(ControllerConfig::default(), 20, 1000, 1500);
    let peak = samples.iter().map(|s| s.position_counts).max().unwrap();
    let last = samples.last().unwrap();
    let settled = settling_tick(&samples, 1000).expect("settles");
    eprintln!(
        "settled after {settled} ticks, peak {peak}, θ {:?}",
        last.theta()
    );
    assert_eq!(last.position_counts, 1000);
    assert!(peak <= 1000, "overshoot to {peak}");
}

#[test]
fn kp_2_stalls_short_of_the_target() {
    let config = ControllerConfig {
        kp: 2.0,
        ..ControllerConfig::default()
    };
    let samples = run_step(config, 20, 1000, 3000);
    let last = samples.last().unwrap();
    // The paper's Fig. 9: the phase falls into the dead-zone one count short.
    assert!(
        last.position_counts < 1000,
        "reached {}",
        last.position_counts
    );
    assert!(last.phase_deg.abs() < MotorParams::default().dead_zone_deg);
}

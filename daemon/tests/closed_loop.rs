//! The controller closing the loop on the simulated motor, on the virtual
//! clock: the paper's step must end exactly on target without overshoot.

use usm_control::motor::MotorParams;
use usm_control::{ControllerConfig, SelfTuningController};
use usm_shm_schema::StateSample;
use usmd::loop_body::LoopCommand;
use usmd::offline::run_script;
use usmd::runner::RecordingSink;

const PERIOD_NS: u32 = 1_024_000;

/// Every sample of `ticks` ticks of the loop on the simulated `motor`
/// under `config`, with `script`'s commands released at their ticks.
fn run(
    motor: MotorParams,
    config: ControllerConfig,
    script: Vec<(u64, LoopCommand)>,
    ticks: u64,
) -> Vec<StateSample> {
    let controller = SelfTuningController::new(config).unwrap();
    let sink = run_script(
        motor,
        controller,
        PERIOD_NS,
        script,
        ticks,
        RecordingSink::default(),
    );
    sink.unwrap().samples
}

fn run_step(config: ControllerConfig, from: i64, to: i64, ticks: usize) -> Vec<StateSample> {
    let motor = MotorParams {
        initial_position_counts: from,
        ..MotorParams::default()
    };
    let script = vec![(1, LoopCommand::SetpointAbsolute { id: 1, counts: to })];
    run(motor, config, script, ticks as u64)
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
    // The paper's controller: no dead-zone learning, no braking.
    let config = ControllerConfig {
        kp: 2.0,
        dead_zone_learning: false,
        braking: false,
        ..ControllerConfig::default()
    };
    let samples = run_step(config, 20, 1000, 3000);
    let last = samples.last().unwrap();
    eprintln!("kp=2 stopped at {}", last.position_counts);
    // The paper's Fig. 9: the phase falls into the dead-zone one count short.
    assert!(
        last.position_counts < 1000,
        "reached {}",
        last.position_counts
    );
    assert!(last.phase_deg.abs() < MotorParams::default().dead_zone_deg);
}

/// Every sample of a run on the simulated `motor` under the default
/// configuration, moving to each of `targets` in turn, `ticks_per_move`
/// apart.
fn run_sequence(motor: MotorParams, targets: &[i64], ticks_per_move: u64) -> Vec<StateSample> {
    let script = targets
        .iter()
        .enumerate()
        .map(|(i, &counts)| {
            let at = 1 + i as u64 * ticks_per_move;
            (
                at,
                LoopCommand::SetpointAbsolute {
                    id: i as u64 + 1,
                    counts,
                },
            )
        })
        .collect();
    let ticks = ticks_per_move * targets.len() as u64;
    run(motor, ControllerConfig::default(), script, ticks)
}

/// The samples of move `i` of a [`run_sequence`].
fn move_window(samples: &[StateSample], i: usize, ticks_per_move: u64) -> &[StateSample] {
    let ticks = ticks_per_move as usize;
    &samples[1 + i * ticks..1 + (i + 1) * ticks - 1]
}

/// How far the rotor went past `target` coming from `start`, counts.
fn beyond(window: &[StateSample], start: i64, target: i64) -> i64 {
    let way = if target >= start { 1 } else { -1 };
    window
        .iter()
        .map(|s| (s.position_counts - target) * way)
        .max()
        .unwrap()
}

/// A day's work of an axis: large and small moves both ways, each must end
/// exactly on its target. Moves longer than the paper's 980 counts may pass
/// the target by one count (0.036°) before settling on it: they brake on a
/// model identified mostly while the phase sat at its ±90° limit. Moves up
/// to the paper's length never pass it.
#[test]
fn every_move_of_a_sequence_ends_exactly_on_target() {
    let targets = [1000, 750, -1750, 0, 500, 501, 499, 489, 10_000, 9_990, 20];
    let ticks_per_move: u64 = 3000;
    let samples = run_sequence(MotorParams::default(), &targets, ticks_per_move);
    let mut start = 0i64;
    for (i, &target) in targets.iter().enumerate() {
        let window = move_window(&samples, i, ticks_per_move);
        let last = window.last().unwrap();
        let beyond = beyond(window, start, target);
        assert_eq!(last.position_counts, target, "move {start} → {target}");
        let allowed = if (target - start).abs() > 980 { 1 } else { 0 };
        assert!(
            beyond <= allowed,
            "move {start} → {target} overshot by {beyond}"
        );
        start = target;
    }
}

/// The family's moves one after another on one controller, as a user
/// makes them, on the calibrated motor with an 8 ms lag. A cruise at the
/// phase limit teaches the estimator nothing in two of its directions:
/// without the restart, θ had drifted along them to [−1812, 1811, 195, 58]
/// by the move 10 000 → 0, and the law drove it back the way it came at
/// 4262 counts.
#[test]
fn a_long_lag_motor_keeps_to_its_course_over_a_sequence_of_long_moves() {
    let motor = MotorParams {
        lag_ms: 8.0,
        ..MotorParams::default()
    };
    let targets = [20, 0, -20, 0, 980, 0, -980, 0, 10_000, 0, -10_000, 0];
    let ticks_per_move: u64 = 3000;
    let samples = run_sequence(motor, &targets, ticks_per_move);
    let mut start = 0i64;
    for (i, &target) in targets.iter().enumerate() {
        let window = move_window(&samples, i, ticks_per_move);
        let way = if target >= start { 1 } else { -1 };
        // Never back the way it came by more than a count before it
        // reaches the target's count.
        let mut furthest = start * way;
        for sample in window {
            let along = sample.position_counts * way;
            if along >= target * way {
                break;
            }
            furthest = furthest.max(along);
            assert!(
                furthest - along <= 1,
                "move {start} → {target} turned back at {} (tick {})",
                sample.position_counts,
                sample.tick
            );
        }
        let beyond = beyond(window, start, target);
        assert!(beyond <= 1, "move {start} → {target} overshot by {beyond}");
        assert_eq!(window.last().unwrap().position_counts, target);
        start = target;
    }
}

/// Commands the loop takes before its first tick (a client quick off the
/// mark while usmd starts) are carried out, not overwritten by the first
/// tick's "hold where it stands"; a relative one counts from that place.
#[test]
fn commands_taken_before_the_first_tick_are_carried_out() {
    let run = |command: LoopCommand| {
        let motor = MotorParams {
            initial_position_counts: 1000,
            ..MotorParams::default()
        };
        let samples = run(motor, ControllerConfig::default(), vec![(0, command)], 1500);
        let last = *samples.last().unwrap();
        (
            last.setpoint_counts,
            last.position_counts,
            last.last_command_id,
        )
    };
    let absolute = LoopCommand::SetpointAbsolute { id: 7, counts: 500 };
    assert_eq!(run(absolute), (500, 500, 7));
    let relative = LoopCommand::SetpointRelative {
        id: 8,
        delta_counts: 100,
    };
    assert_eq!(run(relative), (1100, 1100, 8));
}

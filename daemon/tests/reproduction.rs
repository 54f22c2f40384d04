//! The paper's results and the runs past it, as the reproduction documents
//! them (docs/reproduction.md), on the same loop code the daemon runs.

use usm_control::motor::MotorParams;
use usm_control::{ControllerConfig, SelfTuningController};
use usm_shm_schema::StateSample;
use usmd::loop_body::LoopCommand;
use usmd::offline::{run_step, simulated_loop};
use usmd::reproduce::{PERIOD_NS, dead_zone, kp, standstill, table2, thermal};
use usmd::rt::MonotonicClock;
use usmd::runner::{LoopStatus, RecordingSink, ReplayClock, Runner, ScriptedCommands};

fn base() -> ControllerConfig {
    ControllerConfig::default()
}

#[test]
fn table2_is_reproduced_within_ten_percent_and_n1_is_slower() {
    let table = table2::reproduce(MotorParams::default(), &base()).unwrap();
    assert_eq!(table.rows.len(), 11);
    assert!(
        table.mean_relative_difference <= 0.10,
        "mean difference {:.3}",
        table.mean_relative_difference
    );
    let reference = table
        .rows
        .iter()
        .find(|r| (r.n, r.m, r.d) == (2, 1, 1))
        .unwrap()
        .response_time_s
        .unwrap();
    for row in &table.rows {
        let time = row
            .response_time_s
            .unwrap_or_else(|| panic!("({}, {}, {}) never settled", row.n, row.m, row.d));
        assert_eq!(
            row.overshoot_counts, 0,
            "({}, {}, {}) overshot",
            row.n, row.m, row.d
        );
        assert_eq!(
            row.final_error_counts, 0,
            "({}, {}, {}) stopped short",
            row.n, row.m, row.d
        );
        if row.n == 1 {
            assert!(
                time >= 1.3 * reference,
                "({}, {}, {}) only {:.2}× slower",
                row.n,
                row.m,
                row.d,
                time / reference
            );
        }
    }
}

#[test]
fn kp_3_reaches_the_target_and_kp_2_stalls_in_the_dead_zone() {
    let motor = MotorParams::default();
    let three = kp::case(motor, &base(), 3.0).unwrap();
    assert_eq!((three.final_error_counts, three.overshoot_counts), (0, 0));
    let two = kp::case(motor, &base(), 2.0).unwrap();
    assert_ne!(two.final_error_counts, 0);
    assert!(
        two.final_phase_in_dead_zone,
        "final phase {}",
        two.final_phase_deg
    );
}

#[test]
fn the_same_arguments_give_bit_identical_runs() {
    let motor = MotorParams {
        encoder_noise_counts: 0.4,
        seed: 7,
        ..MotorParams::default()
    };
    let run = || {
        let controller = SelfTuningController::new(base()).unwrap();
        run_step(motor, controller, PERIOD_NS, 20, 1000, 1500, true)
            .unwrap()
            .samples
    };
    let first = run();
    assert_eq!(first.len(), 1500);
    assert!(first == run(), "two runs with the same seed differ");
    let other_seed = {
        let controller = SelfTuningController::new(base()).unwrap();
        run_step(
            MotorParams { seed: 8, ..motor },
            controller,
            PERIOD_NS,
            20,
            1000,
            1500,
            true,
        )
        .unwrap()
        .samples
    };
    assert!(first != other_seed, "the seed changes nothing");
}

/// The real-time path (CLOCK_MONOTONIC sleeps, possibly missed deadlines)
/// and the offline path fed the same timing produce the same ticks.
#[test]
fn offline_and_real_time_paths_produce_the_same_ticks() {
    let script = vec![
        (5, LoopCommand::SetpointAbsolute { id: 1, counts: 300 }),
        (
            200,
            LoopCommand::SetpointRelative {
                id: 2,
                delta_counts: -120,
            },
        ),
    ];
    let body = || simulated_loop(MotorParams::default(), base(), PERIOD_NS, true).unwrap();
    let status = LoopStatus::default();
    let mut live = Runner::new(
        body(),
        MonotonicClock::new(PERIOD_NS.into()),
        ScriptedCommands::new(script.clone()),
        RecordingSink::default(),
    );
    for _ in 0..400 {
        live.step(&status);
    }
    let live_samples = live.sink.samples;
    let mut offline = Runner::new(
        body(),
        ReplayClock::new(ReplayClock::timings_of(&live_samples)),
        ScriptedCommands::new(script),
        RecordingSink::default(),
    );
    for _ in 0..400 {
        offline.step(&status);
    }
    // Execution time is a measurement of the machine, not a result of the loop.
    let strip = |samples: &[StateSample]| -> Vec<StateSample> {
        samples
            .iter()
            .map(|s| StateSample {
                exec_time_ns: 0,
                ..*s
            })
            .collect()
    };
    let (live, offline) = (strip(&live_samples), strip(&offline.sink.samples));
    for (a, b) in live.iter().zip(&offline) {
        assert_eq!(a, b, "tick {} differs", a.tick);
    }
    assert_eq!(live.len(), offline.len());
    assert!(
        live.last().unwrap().position_counts != 0,
        "the motor did not move"
    );
}

#[test]
fn dead_zone_learning_ends_every_step_on_target_on_a_wide_dead_zone() {
    let report = dead_zone::reproduce(MotorParams::default(), &base(), 30_000).unwrap();
    let fixed = &report.runs[0].summary;
    let learning = &report.runs[1].summary;
    assert!(
        fixed.steps_with_final_error > 0,
        "the wide dead-zone did not trouble fixed Kp"
    );
    assert_eq!(learning.steps_with_final_error, 0);
    assert_eq!(learning.overshoot_max_counts, 0);
    assert_eq!(learning.unsettled, 0);
}

#[test]
fn trace_p_stays_bounded_over_a_long_standstill_and_the_next_step_is_as_good() {
    let config = base();
    let report =
        standstill::reproduce(MotorParams::default(), config, standstill::REST_TICKS).unwrap();
    assert!(report.p_trace_max_during_rest.is_finite());
    assert!(report.p_trace_max_during_rest <= config.p_trace_max);
    assert!(
        report.covariance_resets > 0,
        "the rest never wound P up to the bound"
    );
    assert_eq!(report.estimator_resets, 0);
    assert_eq!(
        report.after_rest.overshoot_counts,
        report.first.overshoot_counts
    );
    assert_eq!(report.after_rest.final_error_counts, 0);
    let (before, after) = (
        report.first.response_time_s.unwrap(),
        report.after_rest.response_time_s.unwrap(),
    );
    assert!(
        (after - before).abs() <= 2.0 * f64::from(PERIOD_NS) * 1e-9,
        "{before} s before, {after} s after"
    );
}

#[test]
fn on_a_heating_motor_dead_zone_learning_keeps_the_final_error_at_zero() {
    let report = thermal::reproduce(MotorParams::default(), &base(), 120_000).unwrap();
    let learning = report
        .runs
        .iter()
        .find(|r| r.name.contains("learning"))
        .unwrap();
    assert!(learning.summary.steps > 200);
    assert_eq!(learning.summary.steps_with_final_error, 0);
    assert_eq!(learning.summary.unsettled, 0);
    let rise = report.trace.last().unwrap().rise_k;
    assert!(rise > 10.0, "the stator only rose {rise} K");
}

//! Recordings: written by the offline runner, read back, re-executed, and
//! refused in words when they cannot be trusted.

use std::path::{Path, PathBuf};

use usm_control::motor::MotorParams;
use usm_control::{ControllerConfig, SelfTuningController};
use usm_recording::{
    Recording, RecordingSink, RecordingStart, RecordingWriter, recover, verify, what_if,
};
use usmd::config::Config;
use usmd::motion_config::MotionConfig;
use usmd::offline::{run_move_into, run_step_into};
use usmd::reproduce::family::{FAMILY_SEED, members};

const PERIOD_NS: u32 = 1_024_000;

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("usm-recording-{}-{name}", std::process::id()))
}

/// A sink recording a simulation of `motor` under `config` to `path`.
fn sink(path: &Path, motor: MotorParams, config: ControllerConfig) -> RecordingSink {
    let start = RecordingStart::simulation(
        Config {
            motor,
            controller: config,
            ..Config::default()
        }
        .to_json(),
    );
    RecordingSink::new(RecordingWriter::create(path, &start).unwrap())
}

/// A simulated 20 → 1000 step of `ticks` ticks, recorded to `path`.
fn record(path: &Path, config: ControllerConfig, ticks: u64) {
    let motor = MotorParams::default();
    let sink = sink(path, motor, config);
    let controller = SelfTuningController::new(config).unwrap();
    let (_, sink) =
        run_step_into(motor, controller, PERIOD_NS, (20, 1000), ticks, false, sink).unwrap();
    let end = sink.finish().unwrap();
    assert_eq!(end.state_samples, ticks);
    assert_eq!(end.samples_lost, 0);
}

#[test]
fn a_recorded_run_is_re_executed_bit_for_bit() {
    let path = temp("verify.mcap");
    let config = ControllerConfig {
        dead_zone_learning: true,
        ..ControllerConfig::default()
    };
    record(&path, config, 3000);
    let recording = Recording::open(&path).unwrap();
    assert_eq!(recording.states.len(), 3000);
    assert_eq!(recording.snapshots.len(), 4);
    assert!(
        recording
            .states
            .windows(2)
            .all(|w| w[1].2.seq == w[0].2.seq + 1)
    );
    let report = verify(&recording).unwrap();
    assert!(report.reproduced(), "{:?}", report.first_difference);
    assert_eq!(report.ticks_checked, 2999);
    assert_eq!(report.snapshots_checked, 3);

    // A what-if with another gain recomputes different outputs, open-loop.
    let changed = what_if(&recording, &["kp=4".to_string()]).unwrap();
    assert!(changed.max_abs_phase_difference_deg > 1.0, "{changed:?}");
    assert!(!changed.started_fresh);
    let same = what_if(&recording, &["kp=5".to_string()]).unwrap();
    assert_eq!(same.max_abs_phase_difference_deg, 0.0);
    let error = what_if(&recording, &["kq=4".to_string()])
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("unknown key 'kq'") && error.contains("kp"),
        "{error}"
    );
    let error = what_if(&recording, &["kp=-1".to_string()])
        .unwrap_err()
        .to_string();
    assert!(error.contains("kp = -1 is not accepted"), "{error}");
    std::fs::remove_file(&path).unwrap();
}

/// A profiled move whose end the controller holds re-executes bit for bit:
/// the recording says where the move ends, and `verify` tells the
/// controller as the loop did. Motor 15 of the family stalls behind the
/// reference as it creeps into the target; held, it ends on it (the law
/// alone ran it a count past).
#[test]
fn a_move_whose_end_is_held_is_re_executed_bit_for_bit() {
    let path = temp("held-end.mcap");
    let motor = MotorParams {
        initial_position_counts: 0,
        ..members(FAMILY_SEED)[15].motor
    };
    let config = ControllerConfig::default();
    let sink = sink(&path, motor, config);
    let limits = MotionConfig::default().rules(motor.counts_per_rev).default;
    let (run, sink) = run_move_into(
        motor,
        SelfTuningController::new(config).unwrap(),
        PERIOD_NS,
        (0, 1000, limits),
        (1500, false),
        sink,
    )
    .unwrap();
    sink.finish().unwrap();
    let m = run.metrics;
    assert_eq!((m.overshoot_counts, m.final_error_counts), (0, 0), "{m:?}");
    let report = verify(&Recording::open(&path).unwrap()).unwrap();
    assert!(report.reproduced(), "{:?}", report.first_difference);
    assert_eq!(report.ticks_checked, 1499);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_changed_output_is_found_at_its_tick() {
    let path = temp("tampered.mcap");
    record(&path, ControllerConfig::default(), 1500);
    let mut recording = Recording::open(&path).unwrap();
    recording.states[700].2.phase_deg += 1e-9;
    let report = verify(&recording).unwrap();
    let difference = report.first_difference.expect("the change is found");
    assert_eq!(difference.tick, 700);
    assert_eq!(difference.field, "phase_deg");
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_cut_off_recording_is_refused_and_recovered() {
    let path = temp("whole.mcap");
    record(&path, ControllerConfig::default(), 3000);
    let bytes = std::fs::read(&path).unwrap();
    let cut = temp("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let error = Recording::open(&cut).unwrap_err().to_string();
    assert!(
        error.contains("is incomplete") && error.contains("usmctl recover"),
        "{error}"
    );

    let fixed = temp("fixed.mcap");
    let report = recover(&cut, &fixed).unwrap();
    assert!(!report.was_complete);
    assert!(
        report.state_samples > 0 && report.state_samples < 3000,
        "{report:?}"
    );
    let recovered = Recording::open(&fixed).unwrap();
    assert_eq!(recovered.states.len() as u64, report.state_samples);
    assert!(verify(&recovered).unwrap().reproduced());
    for file in [path, cut, fixed] {
        std::fs::remove_file(file).unwrap();
    }
}

#[test]
fn files_that_cannot_be_trusted_are_refused_in_one_line() {
    let not_mcap = temp("text.mcap");
    std::fs::write(&not_mcap, "this is not a recording\n").unwrap();
    let error = Recording::open(&not_mcap).unwrap_err().to_string();
    assert!(error.contains("is not an MCAP file"), "{error}");

    // An MCAP file from a newer usm: schema_version 99 in its start metadata.
    let newer = temp("newer.mcap");
    {
        let file = std::io::BufWriter::new(std::fs::File::create(&newer).unwrap());
        let mut writer = mcap::Writer::new(file).unwrap();
        let metadata =
            std::collections::BTreeMap::from([("schema_version".to_string(), "99".to_string())]);
        writer
            .write_metadata(&mcap::records::Metadata {
                name: "usm.recording".into(),
                metadata,
            })
            .unwrap();
        writer.finish().unwrap();
    }
    let error = Recording::open(&newer).unwrap_err().to_string();
    assert!(
        error.contains("schema v99") && error.contains("reads schema v6"),
        "{error}"
    );

    // Someone else's MCAP file.
    let foreign = temp("foreign.mcap");
    {
        let file = std::io::BufWriter::new(std::fs::File::create(&foreign).unwrap());
        mcap::Writer::new(file).unwrap().finish().unwrap();
    }
    let error = Recording::open(&foreign).unwrap_err().to_string();
    assert!(error.contains("is not a usm recording"), "{error}");

    let missing = Recording::open(&temp("missing.mcap"))
        .unwrap_err()
        .to_string();
    assert!(missing.contains("cannot read"), "{missing}");
    assert!(!missing.contains('\n'));
    for file in [not_mcap, newer, foreign] {
        std::fs::remove_file(file).unwrap();
    }
}

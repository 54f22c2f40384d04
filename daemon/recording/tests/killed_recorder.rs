//! What a recorder killed mid-recording loses: nothing that came before its
//! last flush (`usmctl record` flushes every 0.25 s), which `recover` reads
//! back from the unfinished file.

use usm_recording::{RecordingStart, RecordingWriter, recover};
use usm_shm_schema::StateSample;

#[test]
fn everything_before_the_last_flush_survives_a_kill() {
    let dir = std::env::temp_dir();
    let path = dir.join(format!("usm-killed-recorder-{}.mcap", std::process::id()));
    let fixed = dir.join(format!(
        "usm-killed-recorder-{}-fixed.mcap",
        std::process::id()
    ));
    let mut writer = RecordingWriter::create(&path, &RecordingStart::default()).unwrap();
    let sample = |seq: u64| StateSample {
        seq,
        tick: seq,
        timestamp_ns: seq * 1_024_000,
        ..StateSample::default()
    };
    for seq in 0..500 {
        writer.write_state(&sample(seq), seq, seq).unwrap();
    }
    writer.flush().unwrap();
    for seq in 500..600 {
        writer.write_state(&sample(seq), seq, seq).unwrap();
    }
    // Killed: no finish, no drop (a killed process runs neither).
    std::mem::forget(writer);
    let report = recover(&path, &fixed).unwrap();
    let _ = std::fs::remove_file(&path);
    let _ = std::fs::remove_file(&fixed);
    assert!(!report.was_complete);
    assert!(
        (500..=600).contains(&report.state_samples),
        "recovered {} samples",
        report.state_samples
    );
}

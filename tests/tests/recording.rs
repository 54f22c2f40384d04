//! Recording a live run, reading it back with the `mcap` crate, re-executing
//! it, replaying it, plotting it, recovering a killed recording, and the
//! refusals, all through the real binaries.

use std::collections::BTreeMap;
use std::path::PathBuf;

use nix::sys::signal::Signal;
use usm_tests::{Background, Daemon, stderr, stdout, unique_instance, usmctl, usmd};

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("usm-e2e-{}-{name}", std::process::id()))
}

fn path_str(path: &std::path::Path) -> &str {
    path.to_str().expect("temp paths are UTF-8")
}

#[test]
fn a_live_move_is_recorded_read_back_and_re_executed() {
    let daemon = Daemon::start("rec", &[]);
    let file = temp("live.mcap");
    let mut recorder = Background::start(
        &daemon.instance,
        &["record", path_str(&file), "--duration", "3s"],
    );
    recorder.wait_for("recording instance");
    let moved = usmctl(&daemon.instance, &["setpoint", "36deg", "--wait"]);
    assert!(moved.status.success(), "{}", stderr(&moved));
    let status = recorder.finish(None);
    assert!(status.success(), "{}", recorder.stderr());
    assert!(
        recorder.stderr().contains("samples lost: 0"),
        "{}",
        recorder.stderr()
    );

    // Read it with the mcap crate itself, as any other tool would.
    let bytes = std::fs::read(&file).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let state = summary
        .channels
        .values()
        .find(|c| c.topic == "/usm/state")
        .expect("state channel");
    assert_eq!(state.message_encoding, "json");
    assert_eq!(
        state.schema.as_ref().map(|s| s.encoding.as_str()),
        Some("jsonschema")
    );
    let mut seqs = Vec::new();
    let mut positions = Vec::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        if message.channel.topic == "/usm/state" {
            let value: serde_json::Value = serde_json::from_slice(&message.data).unwrap();
            seqs.push(value["seq"].as_u64().unwrap());
            positions.push(value["position_counts"].as_i64().unwrap());
        }
    }
    assert!(seqs.len() > 1000, "only {} samples", seqs.len());
    assert!(
        seqs.windows(2).all(|w| w[1] == w[0] + 1),
        "sequence gaps in the state channel"
    );
    assert_eq!(*positions.last().unwrap(), 1000);
    let mut metadata = BTreeMap::new();
    for record in mcap::read::LinearReader::new(&bytes).unwrap() {
        if let mcap::records::Record::Metadata(m) = record.unwrap() {
            metadata.insert(m.name.clone(), m.metadata);
        }
    }
    let start = &metadata["usm.recording"];
    assert_eq!(start["instance"], daemon.instance);
    assert!(
        start["config"].contains("\"controller\""),
        "no configuration recorded"
    );
    assert_eq!(metadata["usm.recording.end"]["samples_lost"], "0");

    let verified = usmctl(&daemon.instance, &["replay", "--verify", path_str(&file)]);
    assert!(
        verified.status.success(),
        "{}{}",
        stdout(&verified),
        stderr(&verified)
    );
    assert!(
        stdout(&verified).starts_with("reproduced:"),
        "{}",
        stdout(&verified)
    );

    let what_if = usmctl(
        &daemon.instance,
        &["replay", "--verify", path_str(&file), "--set", "kp=4"],
    );
    assert!(what_if.status.success(), "{}", stderr(&what_if));
    assert!(
        stdout(&what_if).contains("open-loop"),
        "{}",
        stdout(&what_if)
    );

    let figure = temp("live.svg");
    let plotted = usmctl(
        &daemon.instance,
        &["plot", path_str(&file), "-o", path_str(&figure)],
    );
    assert!(plotted.status.success(), "{}", stderr(&plotted));
    let svg = std::fs::read_to_string(&figure).unwrap();
    assert!(
        svg.contains("phase difference") && svg.contains("tick timing"),
        "panels missing"
    );
    for path in [file, figure] {
        std::fs::remove_file(path).unwrap();
    }
}

#[test]
fn a_live_recording_holds_the_changes_of_mode_made_while_it_ran() {
    let daemon = Daemon::start("recev", &[]);
    // A change before the recording: the daemon keeps it for later
    // subscribers, but it is not this recording's.
    let disabled = usmctl(&daemon.instance, &["disable"]);
    assert!(disabled.status.success(), "{}", stderr(&disabled));
    let file = temp("events.mcap");
    let mut recorder = Background::start(
        &daemon.instance,
        &["record", path_str(&file), "--duration", "2s"],
    );
    recorder.wait_for("recording instance");
    std::thread::sleep(std::time::Duration::from_millis(200));
    let enabled = usmctl(&daemon.instance, &["enable"]);
    assert!(enabled.status.success(), "{}", stderr(&enabled));
    assert!(recorder.finish(None).success(), "{}", recorder.stderr());
    assert!(
        recorder.stderr().contains(" 1 events to "),
        "{}",
        recorder.stderr()
    );

    let bytes = std::fs::read(&file).unwrap();
    let mut events = Vec::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        if message.channel.topic == "/usm/events" {
            assert_eq!(
                message.channel.schema.as_ref().map(|s| s.name.as_str()),
                Some("usm.v6.Event")
            );
            events.push(serde_json::from_slice::<serde_json::Value>(&message.data).unwrap());
        }
    }
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!(events[0]["from"], "disabled");
    assert_eq!(events[0]["to"], "enabled");
    assert!(events[0]["fault"].is_null());
    std::fs::remove_file(file).unwrap();
}

/// A recorder whose request for a snapshot at its start is not taken
/// says so: the file then re-executes only from the daemon's next
/// once-a-second snapshot. The daemon is stopped while the request waits
/// (its stall fault off, so it runs on enabled), and the recording goes on.
#[test]
fn a_recorder_says_when_its_snapshot_request_was_not_taken() {
    let daemon = Daemon::start_stoppable("recsnap");
    let file = temp("snapshot-not-taken.mcap");
    daemon.signal(Signal::SIGSTOP);
    let mut recorder = Background::start(
        &daemon.instance,
        &["record", path_str(&file), "--duration", "1s"],
    );
    recorder.wait_for("did not take the request for a controller snapshot");
    daemon.signal(Signal::SIGCONT);
    assert!(recorder.finish(None).success(), "{}", recorder.stderr());
    let words = recorder.stderr();
    assert!(words.contains("is not responding"), "{words}");
    assert!(words.contains("recorded "), "{words}");
    let _ = std::fs::remove_file(file);
}

#[test]
fn a_recorder_killed_with_sigkill_leaves_a_recoverable_file() {
    let daemon = Daemon::start("kill", &[]);
    let file = temp("killed.mcap");
    let mut recorder = Background::start(&daemon.instance, &["record", path_str(&file)]);
    recorder.wait_for("recording instance");
    // Wait for the first once-a-second flush to reach the file.
    let start = std::time::Instant::now();
    while std::fs::metadata(&file).map_or(0, |m| m.len()) < 40_000 {
        assert!(
            start.elapsed() < usm_tests::HANG_LIMIT,
            "the recorder never flushed"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    recorder.finish(Some(Signal::SIGKILL));

    let refused = usmctl(&daemon.instance, &["replay", "--verify", path_str(&file)]);
    assert_eq!(refused.status.code(), Some(1));
    assert!(
        stderr(&refused).contains("is incomplete"),
        "{}",
        stderr(&refused)
    );
    assert_eq!(stderr(&refused).trim().lines().count(), 1);

    let fixed = temp("recovered.mcap");
    let recovered = usmctl(
        &daemon.instance,
        &["recover", path_str(&file), "-o", path_str(&fixed)],
    );
    assert!(recovered.status.success(), "{}", stderr(&recovered));
    assert!(
        stdout(&recovered).contains("the input was cut off"),
        "{}",
        stdout(&recovered)
    );
    let verified = usmctl(&daemon.instance, &["replay", "--verify", path_str(&fixed)]);
    assert!(
        verified.status.success(),
        "{}{}",
        stdout(&verified),
        stderr(&verified)
    );
    for path in [file, fixed] {
        std::fs::remove_file(path).unwrap();
    }
}

#[test]
fn a_simulated_recording_is_handled_like_a_live_one() {
    let file = temp("sim.mcap");
    let simulated = usmd(&["simulate", "--duration", "2s", "--record", path_str(&file)]);
    assert!(simulated.status.success(), "{}", stderr(&simulated));
    let instance = unique_instance("simrec");
    let verified = usmctl(&instance, &["replay", "--verify", path_str(&file)]);
    assert!(
        verified.status.success(),
        "{}{}",
        stdout(&verified),
        stderr(&verified)
    );
    assert!(
        stdout(&verified).contains("(0 ticks before the first snapshot"),
        "{}",
        stdout(&verified)
    );

    // Played back at 4× onto a fresh instance, it is seen as if live.
    let mut player = Background::start(
        &instance,
        &["replay", path_str(&file), "--rate", "4", "--loop"],
    );
    player.wait_for("replaying");
    let status = usm_tests::status_json(&instance);
    assert!(status["seq"].as_u64().is_some(), "{status}");
    let watched = usmctl(&instance, &["watch", "--count", "2", "--interval", "100ms"]);
    assert!(watched.status.success(), "{}", stderr(&watched));
    assert!(
        stdout(&watched).lines().all(|l| l.ends_with("missed 0")),
        "{}",
        stdout(&watched)
    );
    let exit = player.finish(Some(Signal::SIGINT));
    assert!(exit.success(), "{}", player.stderr());
    assert_eq!(usm_tests::leftover_files(&instance), Vec::<String>::new());
    std::fs::remove_file(file).unwrap();
}

#[test]
fn replay_refuses_an_instance_with_a_live_daemon() {
    let daemon = Daemon::start("busy", &[]);
    let file = temp("busy.mcap");
    let simulated = usmd(&[
        "simulate",
        "--duration",
        "0.5s",
        "--record",
        path_str(&file),
    ]);
    assert!(simulated.status.success(), "{}", stderr(&simulated));
    let refused = usmctl(&daemon.instance, &["replay", path_str(&file)]);
    assert_eq!(refused.status.code(), Some(1));
    let error = stderr(&refused);
    assert!(
        error.contains(&format!(
            "cannot replay onto instance '{}'",
            daemon.instance
        )),
        "{error}"
    );
    assert!(
        error.contains("already served by another running usmd"),
        "{error}"
    );
    std::fs::remove_file(file).unwrap();
}

#[test]
fn files_that_cannot_be_trusted_are_one_line_errors() {
    let instance = unique_instance("badfile");
    let text = temp("text.mcap");
    std::fs::write(&text, "not a recording").unwrap();
    let newer = temp("newer.mcap");
    let newer_version = usm_shm_schema::SCHEMA_VERSION + 1;
    {
        let file = std::io::BufWriter::new(std::fs::File::create(&newer).unwrap());
        let mut writer = mcap::Writer::new(file).unwrap();
        let metadata = BTreeMap::from([("schema_version".to_string(), newer_version.to_string())]);
        writer
            .write_metadata(&mcap::records::Metadata {
                name: "usm.recording".into(),
                metadata,
            })
            .unwrap();
        writer.finish().unwrap();
    }
    let missing = temp("missing.mcap");
    let newer_words = format!("recorded with usm schema v{newer_version}");
    for (file, expected) in [
        (&text, "is not an MCAP file"),
        (&newer, newer_words.as_str()),
        (&missing, "cannot read"),
    ] {
        for args in [
            vec!["replay", "--verify", path_str(file)],
            vec!["plot", path_str(file), "-o", "/tmp/x.png"],
        ] {
            let output = usmctl(&instance, &args);
            assert_eq!(output.status.code(), Some(1), "{args:?}");
            let error = stderr(&output);
            assert!(error.contains(expected), "{args:?}: {error}");
            assert_eq!(error.trim().lines().count(), 1, "{args:?}: {error}");
            assert!(!error.contains("panicked"));
        }
    }
    let bad_rate = usmctl(&instance, &["replay", path_str(&text), "--rate", "0"]);
    assert!(
        stderr(&bad_rate).contains("--rate 0 is not accepted"),
        "{}",
        stderr(&bad_rate)
    );
    for path in [text, newer] {
        std::fs::remove_file(path).unwrap();
    }
}

//! Clients that go wrong do not reach the loop: one killed between sending
//! a request and reading its reply, `usmctl` processes killed at any point
//! of their exchange, and a subscriber that never reads. Through all of it
//! the loop keeps ticking, loses no sample, and other clients are answered;
//! in the end the instance leaves no file behind.

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;
use usm_shm_schema::services::COMMAND_MAX_CLIENTS;
use usm_tests::{Daemon, status_json, stderr, usmctl, usmctl_path};

/// Starts the test's misbehaving client and waits until it says `ready`.
fn misbehave(mode: &str, instance: &str, ready: &str) -> (Child, std::path::PathBuf) {
    let log = std::env::temp_dir().join(format!("misbehave-{instance}-{mode}.log"));
    let child = Command::new(env!("CARGO_BIN_EXE_usm-misbehave"))
        .args([mode, instance])
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !std::fs::read_to_string(&log)
        .unwrap_or_default()
        .contains(ready)
    {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "{mode} never got ready: {}",
            std::fs::read_to_string(&log).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    (child, log)
}

fn kill_9(mut child: Child) {
    let _ = kill(Pid::from_raw(child.id() as i32), Signal::SIGKILL);
    let _ = child.wait();
}

/// The daemon is as before: enabled, ticking, no sample lost, and it takes
/// and carries out a new setpoint.
fn still_serving(instance: &str, tick_before: u64, target_deg: u32) {
    let status = status_json(instance);
    assert_eq!(status["mode"], "enabled", "{status}");
    assert_eq!(status["samples_dropped"], 0, "{status}");
    assert!(status["tick"].as_u64().unwrap() > tick_before, "{status}");
    let moved = usmctl(
        instance,
        &["setpoint", &format!("{target_deg}deg"), "--wait"],
    );
    assert!(moved.status.success(), "{}", stderr(&moved));
}

#[test]
fn clients_killed_in_the_middle_of_a_request_leave_the_daemon_unaffected() {
    let daemon = Daemon::start("killed-client", &[]);
    let instance = daemon.instance.clone();
    let tick_before = status_json(&instance)["tick"].as_u64().unwrap();

    // Exactly between request and reply: the request is in the daemon's
    // queue (or answered into a buffer) when its client dies. More of them
    // than the command service has client slots: the dead give theirs back.
    for _ in 0..COMMAND_MAX_CLIENTS + 4 {
        let (child, log) = misbehave("half-request", &instance, "sent");
        kill_9(child);
        let _ = std::fs::remove_file(log);
    }
    // Anywhere in usmctl's exchange: while creating its node and ports,
    // sending, or waiting for the reply or the motion.
    for delay_ms in (0..40).step_by(2) {
        let mut child = Command::new(usmctl_path())
            .args(["--instance", &instance, "setpoint", "20deg", "--wait"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay_ms));
        let _ = child.kill();
        let _ = child.wait();
    }
    still_serving(&instance, tick_before, 10);
    let position = status_json(&instance)["position_counts"].as_i64().unwrap();
    assert!(
        (position - 278).abs() <= 1,
        "10° is 278 counts, at {position}"
    );
    // Dropped: SIGTERM, then the check that no file of the dead clients is
    // left (the daemon's and usmctl's own clean-up of dead nodes).
}

#[test]
fn a_subscriber_that_never_reads_does_not_block_the_publisher() {
    let daemon = Daemon::start("stalled-sub", &[]);
    let instance = daemon.instance.clone();
    let (stalled, log) = misbehave("stalled-subscriber", &instance, "subscribed");
    // Its buffer fills within a few ticks; from then on every sample
    // overflows it. Meanwhile another subscriber sees every tick.
    let tick_before = status_json(&instance)["tick"].as_u64().unwrap();
    for target_deg in [30, 5, 20] {
        still_serving(&instance, tick_before, target_deg);
    }
    let record_path = std::env::temp_dir().join(format!("{instance}.mcap"));
    let recorded = usmctl(
        &instance,
        &["record", record_path.to_str().unwrap(), "--duration", "1s"],
    );
    assert!(recorded.status.success(), "{}", stderr(&recorded));
    let recording = usm_recording::Recording::open(&record_path).unwrap();
    // Sequence numbers count published samples (ticks skip after overruns).
    let seqs: Vec<u64> = recording.states.iter().map(|(_, _, s)| s.seq).collect();
    assert!(seqs.len() > 100, "{} samples in 1 s", seqs.len());
    let gaps = seqs.windows(2).filter(|w| w[1] != w[0] + 1).count();
    assert_eq!(
        gaps, 0,
        "the recorder missed samples while another subscriber was stalled"
    );
    // Still alive and still not reading: it was not the reason for any stall.
    assert!(
        std::fs::read_to_string(&log).unwrap().trim() == "subscribed",
        "{}",
        std::fs::read_to_string(&log).unwrap()
    );
    kill_9(stalled);
    let _ = std::fs::remove_file(log);
    let _ = std::fs::remove_file(record_path);
    still_serving(&instance, tick_before, 0);
}

/// A connection segment of a killed client outlived the daemon in 1 run
/// in 40 of the test above under load (iceoryx2 let go of it on neither
/// side). One planted as such a segment goes with the instance's last
/// process; the drop checks that nothing is left.
#[test]
fn a_connection_a_dead_client_never_let_go_of_goes_with_the_instance() {
    let daemon = Daemon::start("orphan-connection", &[]);
    let orphan = std::path::Path::new("/dev/shm").join(format!(
        "usm_{}_b9fc73e5c1f646968758453273c6c65cb372831b_1584_7922.connection",
        daemon.instance
    ));
    std::fs::write(&orphan, [0u8; 358]).unwrap();
    still_serving(&daemon.instance, 0, 5);
    assert!(orphan.exists(), "removed while the daemon serves");
}

//! A client that floods setpoints as fast as it can: the loop keeps
//! ticking and loses no sample, other clients are still answered, the
//! newest setpoint is the one applied, and the superseded ones are counted.

use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use usm_shm_schema::{CommandKind, CommandRequest, PositionUnit};
use usm_tests::{Daemon, RawCommandClient, status_json, stderr, stdout, usmctl};

const LAST_TARGET: i64 = 777;

/// Sends setpoints without waiting for replies until `stop`; the last one is
/// LAST_TARGET. Returns how many went out.
fn flood(instance: &str, stop: &AtomicBool, sent: &AtomicU64) {
    let raw = RawCommandClient::open(instance);
    let client = &raw.client;
    let mut in_flight = VecDeque::new();
    let mut target = 0i64;
    let send = |target: i64, in_flight: &mut VecDeque<_>| {
        let request = CommandRequest::new(
            CommandKind::SetpointAbsolute,
            target as f64,
            PositionUnit::Counts,
        );
        // The daemon allows a few requests in flight per client; the flooder
        // forgets the oldest rather than wait for it.
        if in_flight.len() >= 3 {
            in_flight.pop_front();
        }
        if let Ok(pending) = client.send_copy(request) {
            in_flight.push_back(pending);
            sent.fetch_add(1, Ordering::Relaxed);
        }
    };
    while !stop.load(Ordering::Relaxed) {
        target = (target + 137) % 2000 - 1000;
        send(target, &mut in_flight);
    }
    // The last word: wait until it is answered.
    in_flight.clear();
    let request = CommandRequest::new(
        CommandKind::SetpointAbsolute,
        LAST_TARGET as f64,
        PositionUnit::Counts,
    );
    let pending = client.send_copy(request).unwrap();
    let deadline = Instant::now() + Duration::from_secs(5);
    while Instant::now() < deadline {
        if let Ok(Some(reply)) = pending.receive() {
            assert!(reply.payload().is_accepted());
            return;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    panic!("the last setpoint got no reply");
}

#[test]
fn a_setpoint_flood_leaves_the_loop_and_other_clients_alone() {
    let daemon = Daemon::start("flood", &[]);
    let before = status_json(&daemon.instance);
    let stop = Arc::new(AtomicBool::new(false));
    let sent = Arc::new(AtomicU64::new(0));
    let flooder = {
        let (instance, stop, sent) = (
            daemon.instance.clone(),
            Arc::clone(&stop),
            Arc::clone(&sent),
        );
        std::thread::spawn(move || flood(&instance, &stop, &sent))
    };

    // Other clients during the flood: answered, and their commands taken.
    let started = Instant::now();
    let mut answered = 0;
    while started.elapsed() < Duration::from_secs(2) {
        let status = usmctl(&daemon.instance, &["status", "--json"]);
        assert!(status.status.success(), "{}", stderr(&status));
        answered += 1;
    }
    let other = usmctl(&daemon.instance, &["stats", "--json"]);
    assert!(other.status.success(), "{}", stderr(&other));
    stop.store(true, Ordering::Relaxed);
    flooder.join().unwrap();
    let sent = sent.load(Ordering::Relaxed);
    assert!(sent > 1000, "the flooder sent only {sent}");
    assert!(answered >= 2, "{answered}");

    // The newest setpoint won, and the axis goes there.
    let deadline = Instant::now() + Duration::from_secs(5);
    let after = loop {
        let status = status_json(&daemon.instance);
        if status["setpoint_counts"] == LAST_TARGET
            && (status["position_counts"].as_i64().unwrap() - LAST_TARGET).abs() <= 1
        {
            break status;
        }
        assert!(
            Instant::now() < deadline,
            "never settled at {LAST_TARGET}: {status}"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(after["mode"], "enabled");
    assert_eq!(after["samples_dropped"], 0, "{after}");
    assert!(after["tick"].as_u64() > before["tick"].as_u64());

    // Counted: most of the flood was merged away before reaching the loop.
    std::thread::sleep(Duration::from_millis(1100));
    let stats: serde_json::Value =
        serde_json::from_str(&stdout(&usmctl(&daemon.instance, &["stats", "--json"]))).unwrap();
    let superseded = stats["commands"]["superseded"].as_u64().unwrap();
    let accepted = stats["commands"]["accepted"].as_u64().unwrap();
    assert!(accepted > 1000, "{stats}");
    assert!(superseded > 0, "{stats}");
    eprintln!(
        "flood: {sent} sent, {accepted} accepted, {superseded} superseded, {answered} status calls answered"
    );
}

/// Relative moves in batches of three, each batch sent back to back, for
/// `duration`: every one is answered, the accepted ones' replies carry the
/// target they lead to, and the loop ends at the sum of the accepted moves.
#[test]
fn a_relative_flood_replies_targets_that_add_up() {
    let daemon = Daemon::start("relflood", &[]);
    let start = status_json(&daemon.instance)["setpoint_counts"]
        .as_i64()
        .unwrap();
    let raw = RawCommandClient::open(&daemon.instance);
    let client = &raw.client;
    let deltas = [5i64, -3, 2, -1, 4, -6, 1];
    let mut expected = start;
    let (mut accepted, mut last_id) = (0u64, 0u64);
    let started = Instant::now();
    let mut next = 0usize;
    while started.elapsed() < Duration::from_secs(2) {
        let batch: Vec<_> = (0..3)
            .map(|_| {
                let delta = deltas[next % deltas.len()];
                next += 1;
                let request = CommandRequest::new(
                    CommandKind::SetpointRelative,
                    delta as f64,
                    PositionUnit::Counts,
                );
                (client.send_copy(request).unwrap(), delta)
            })
            .collect();
        for (pending, delta) in batch {
            let deadline = Instant::now() + Duration::from_secs(5);
            let reply = loop {
                if let Some(reply) = pending.receive().unwrap() {
                    break *reply.payload();
                }
                assert!(Instant::now() < deadline, "a relative move got no reply");
                std::thread::sleep(Duration::from_micros(50));
            };
            if reply.is_accepted() {
                expected += delta;
                accepted += 1;
                assert_eq!(reply.target_counts, expected, "after {accepted} moves");
                assert!(reply.command_id > last_id);
                last_id = reply.command_id;
            }
        }
    }
    assert!(accepted > 100, "only {accepted} relative moves accepted");
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        let status = status_json(&daemon.instance);
        if status["last_command_id"] == last_id {
            assert_eq!(status["setpoint_counts"], expected, "{status}");
            break;
        }
        assert!(Instant::now() < deadline, "never applied: {status}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

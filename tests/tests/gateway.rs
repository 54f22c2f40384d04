//! usm-gateway as a remote client meets it: a zenoh session on loopback
//! that finds the axis by its liveliness token, reads its states, info and
//! the gateway's counters, and commands it through the queryable with the
//! local path's validation and words (docs/remote.md).

use std::sync::mpsc::{Receiver, sync_channel};
use std::time::{Duration, Instant};

use serde_json::Value;
use usm_tests::gateway::{Gateway, LIMIT};
use usm_tests::{Daemon, leftover_files, unique_instance};
use zenoh::Wait;

/// One command through the queryable: the reply's JSON, or its refusal.
fn command(session: &zenoh::Session, key: &str, payload: &str) -> Result<Value, String> {
    let replies = session
        .get(key)
        .payload(payload)
        .timeout(Duration::from_secs(10))
        .wait()
        .expect("send the query");
    let reply = replies
        .recv()
        .unwrap_or_else(|_| panic!("no reply to {payload} on {key}"));
    match reply.result() {
        Ok(sample) => {
            let text = sample.payload().try_to_string().expect("UTF-8 reply");
            Ok(serde_json::from_str(&text).expect("the acceptance is JSON"))
        }
        Err(error) => Err(error
            .payload()
            .try_to_string()
            .expect("UTF-8 refusal")
            .into_owned()),
    }
}

/// Subscribes to `key`, each sample's JSON into a bounded channel.
fn subscribe(
    session: &zenoh::Session,
    key: &str,
) -> (zenoh::pubsub::Subscriber<()>, Receiver<Value>) {
    let (sender, receiver) = sync_channel::<Value>(16_384);
    let subscriber = session
        .declare_subscriber(key)
        .callback(move |sample| {
            if let Ok(text) = sample.payload().try_to_string()
                && let Ok(value) = serde_json::from_str(&text)
            {
                let _ = sender.try_send(value);
            }
        })
        .wait()
        .expect("subscribe");
    (subscriber, receiver)
}

fn next(receiver: &Receiver<Value>, what: &str) -> Value {
    receiver
        .recv_timeout(LIMIT)
        .unwrap_or_else(|_| panic!("no {what} within {LIMIT:?}"))
}

#[test]
fn a_remote_client_reads_the_axis_and_moves_it_with_the_local_words() {
    let daemon = Daemon::start("gw", &[]);
    let instance = daemon.instance.clone();
    let mut gateway = Gateway::start(&instance);
    gateway.wait_for(&format!("serving instance '{instance}'"));
    let session = gateway.client();

    // Found by its token.
    let tokens = session
        .liveliness()
        .get(format!("usm/{}/*", gateway.host))
        .timeout(Duration::from_secs(5))
        .wait()
        .expect("liveliness query");
    let mut found = Vec::new();
    while let Ok(reply) = tokens.recv() {
        if let Ok(sample) = reply.result() {
            found.push(sample.key_expr().as_str().to_string());
        }
    }
    assert_eq!(found, [format!("usm/{}/{instance}", gateway.host)]);

    // Info on request, with what a recorder needs.
    let replies = session
        .get(gateway.key(&instance, "info"))
        .timeout(Duration::from_secs(5))
        .wait()
        .expect("info query");
    let info = replies.recv().expect("an info reply");
    let info: Value = serde_json::from_str(
        &info
            .result()
            .expect("info is answered")
            .payload()
            .try_to_string()
            .expect("UTF-8"),
    )
    .expect("info is JSON");
    assert_eq!(info["instance"], instance.as_str());
    assert!(info["daemon_version"].is_string(), "{info}");
    assert!(info["monotonic_minus_realtime_ns"].is_i64(), "{info}");

    // States in order: the daemon's own seq, a thousand of them.
    let (_states, states) = subscribe(&session, &gateway.key(&instance, "state"));
    let first = next(&states, "state")["seq"].as_u64().expect("seq");
    let mut last = first;
    let mut received = 1u64;
    while last < first + 1000 {
        let seq = next(&states, "state")["seq"].as_u64().expect("seq");
        assert!(seq > last, "seq went from {last} to {seq}");
        last = seq;
        received += 1;
    }
    let expected = last - first + 1;
    // Loopback on a shared VM: a slow moment may drop a few, never many.
    assert!(
        received * 100 >= expected * 99,
        "{received} of {expected} states arrived"
    );

    // Refused in usmctl's words, before anything reaches the daemon.
    let command_key = gateway.key(&instance, "command");
    let refused = command(
        &session,
        &command_key,
        r#"{"command":"setpoint","position":"36"}"#,
    )
    .expect_err("a position without a unit is refused");
    assert!(refused.contains("'36' has no unit"), "{refused}");
    let refused = command(&session, &command_key, r#"{"command":"fly"}"#)
        .expect_err("an unknown command is refused");
    assert!(refused.contains("setpoint"), "{refused}");
    let wildcard = command(
        &session,
        &format!("usm/{}/*/command", gateway.host),
        r#"{"command":"disable"}"#,
    )
    .expect_err("a command to a wildcard is refused");
    assert!(wildcard.contains("exact key"), "{wildcard}");

    // Moved remotely; the daemon's own state says it arrived.
    let enabled = command(&session, &command_key, r#"{"command":"enable"}"#);
    assert!(enabled.is_ok(), "{enabled:?}");
    let accepted = command(
        &session,
        &command_key,
        r#"{"command":"setpoint","position":"36deg"}"#,
    )
    .expect("setpoint 36deg accepted");
    assert_eq!(accepted["target_counts"], 1000, "{accepted}");
    let start = Instant::now();
    loop {
        let state = next(&states, "state");
        if state["position_counts"] == 1000 && state["error_counts"] == 0 {
            break;
        }
        assert!(
            start.elapsed() < LIMIT,
            "never reached 1000 counts: {state}"
        );
    }

    // The gateway's counters: what it passed on, what it lost, the commands.
    let (_counters, counters) = subscribe(&session, &gateway.key(&instance, "gateway"));
    let counters = next(&counters, "gateway counters");
    assert!(
        counters["states_published"].as_u64() > Some(1000),
        "{counters}"
    );
    assert_eq!(counters["commands_accepted"], 2, "{counters}");
    assert_eq!(counters["commands_refused"], 3, "{counters}");

    drop(session);
    assert_eq!(gateway.stop(), Some(0), "{}", gateway.stderr());
}

#[test]
fn instances_are_served_as_they_start_and_let_go_when_they_stop() {
    let instance = unique_instance("gwlife");
    let mut gateway = Gateway::start(&instance);
    let session = gateway.client();
    let (sender, tokens) = sync_channel::<(String, bool)>(64);
    let _tokens = session
        .liveliness()
        .declare_subscriber(format!("usm/{}/*", gateway.host))
        .callback(move |sample| {
            let alive = sample.kind() == zenoh::sample::SampleKind::Put;
            let _ = sender.try_send((sample.key_expr().as_str().to_string(), alive));
        })
        .wait()
        .expect("liveliness subscriber");
    let token = format!("usm/{}/{instance}", gateway.host);

    let mut daemon = Daemon::start_on(&instance, &[]);
    let seen = tokens.recv_timeout(LIMIT).expect("a token once usmd runs");
    assert_eq!(seen, (token.clone(), true));

    // Gone when its daemon stops, and the instance's files with it.
    daemon.check_leftovers = false;
    drop(daemon);
    let seen = tokens.recv_timeout(LIMIT).expect("the token's end");
    assert_eq!(seen, (token, false));
    gateway.wait_for(&format!("no longer serving instance '{instance}'"));
    assert!(
        leftover_files(&instance).is_empty(),
        "{:?}",
        leftover_files(&instance)
    );
    assert_eq!(gateway.stop(), Some(0), "{}", gateway.stderr());
}

//! `usmctl --connect` as an operator on another host uses it: through a
//! usm-gateway on loopback, with no shared memory of its own (proved under
//! strace), a recording that re-executes, the local path's words, and the faults of a network: a link
//! cut mid-move, a gateway killed and started again, two gateways routed
//! together (docs/remote.md).

use std::process::{Command, Output};
use std::time::{Duration, Instant};

use serde_json::Value;
use usm_shm_schema::CommandKind;
use usm_tests::gateway::{
    Gateway, LIMIT, SLOW_MOVE, assert_reexecutes, credentials, free_port, secure_config,
    wait_arrived, wait_for_command,
};
use usm_tests::{
    Background, Daemon, config_file, leftover_files, run_bounded, stderr, stdout, usmctl,
    usmctl_path,
};
use zenoh::Wait;

/// Waits until the gateway has put states on the network: a remote
/// subscriber (a usmctl started in the background) is there.
fn wait_for_a_remote_subscriber(gateway: &Gateway, instance: &str) {
    let session = gateway.client();
    let counters = session
        .declare_subscriber(gateway.key(instance, "gateway"))
        .wait()
        .expect("subscribe to the gateway's counters");
    let start = Instant::now();
    loop {
        assert!(
            start.elapsed() < LIMIT,
            "no remote subscriber came: {}",
            gateway.stderr()
        );
        if let Ok(Some(sample)) = counters.recv_timeout(Duration::from_millis(200)) {
            let value: Value =
                serde_json::from_slice(&sample.payload().to_bytes()).unwrap_or_default();
            if value["states_published"].as_u64() > Some(0) {
                return;
            }
        }
    }
}

/// `usmctl --connect <gateway> --instance <instance> <args…>`.
fn remote(gateway: &Gateway, instance: &str, args: &[&str]) -> Output {
    let endpoint = gateway.endpoint();
    let mut all = vec!["--connect", endpoint.as_str()];
    all.extend_from_slice(args);
    usmctl(instance, &all)
}

fn ok(output: Output, what: &str) -> String {
    assert!(
        output.status.success(),
        "{what} failed: {}{}",
        stdout(&output),
        stderr(&output)
    );
    stdout(&output)
}

fn remote_status(gateway: &Gateway, instance: &str) -> Value {
    let text = ok(remote(gateway, instance, &["status", "--json"]), "status");
    serde_json::from_str(&text).expect("status --json is JSON")
}

fn strace_missing() -> bool {
    let missing = Command::new("strace").arg("-V").output().is_err();
    if missing {
        eprintln!("not proved: strace is not installed (apt-get install strace)");
    }
    missing
}

/// usmctl under `strace -f` of every file and network call, into `trace`
/// (usmctl alone where strace is missing).
fn traced_usmctl(trace: &std::path::Path) -> Command {
    if strace_missing() {
        return Command::new(usmctl_path());
    }
    let mut strace = Command::new("strace");
    // --seccomp-bpf: only the traced calls stop the process, so a
    // recorder under trace keeps up with the states.
    strace
        .args(["-f", "--seccomp-bpf", "-e", "trace=%file,%network", "-o"])
        .arg(trace)
        .arg(usmctl_path());
    strace
}

/// The trace shows a connection and no path of local shared memory: no
/// /dev/shm, no iceoryx2, nothing under the instances' base.
fn assert_no_local_shared_memory(trace: &std::path::Path) {
    let Ok(traced) = std::fs::read_to_string(trace) else {
        return;
    };
    let _ = std::fs::remove_file(trace);
    let base = &usm_shm_schema::instance_dir::this_users_base().path;
    let base = base.display().to_string();
    let touched: Vec<&str> = traced
        .lines()
        .filter(|line| {
            line.contains("/dev/shm") || line.contains("iceoryx2") || line.contains(&base)
        })
        .collect();
    assert!(
        touched.is_empty(),
        "a remote usmctl touched local shared memory:\n{}",
        touched.join("\n")
    );
    assert!(traced.contains("connect("), "the trace shows no connection");
}

/// The one-line error, asserted to be one line without a panic.
fn refusal(output: &Output, what: &str) -> String {
    assert!(!output.status.success(), "{what} was accepted");
    let words = stderr(output);
    assert_eq!(words.trim().lines().count(), 1, "{what}: {words}");
    assert!(!words.contains("panicked"), "{what}: {words}");
    words
}

#[test]
fn a_remote_usmctl_moves_and_reads_the_axis_without_shared_memory() {
    let daemon = Daemon::start("rmt", &[]);
    let instance = daemon.instance.clone();
    let gateway = Gateway::start(&instance);
    gateway.wait_serving();

    let listed = ok(remote(&gateway, &instance, &["list"]), "list");
    assert_eq!(listed.trim(), format!("{}/{instance}", gateway.host));
    ok(remote(&gateway, &instance, &["enable"]), "enable");

    // The move of the issue, traced: every file it opens or names.
    let trace = std::env::temp_dir().join(format!("{instance}.strace"));
    let mut command = traced_usmctl(&trace);
    command
        .args(["--connect", &gateway.endpoint(), "--instance", &instance])
        .args(["move", "36deg", "--wait"])
        .env_remove("USM_INSTANCE");
    let moved = ok(run_bounded(command), "move 36deg --wait");
    assert!(moved.contains("on target at"), "{moved}");
    assert_no_local_shared_memory(&trace);
    let status = remote_status(&gateway, &instance);
    usm_tests::assert_on_target(&status["position_counts"], 1000, &status.to_string());
    assert_eq!(status["instance"], instance.as_str());

    // The refusal's words are the local ones, to the letter.
    ok(remote(&gateway, &instance, &["disable"]), "disable");
    let far = refusal(
        &remote(&gateway, &instance, &["setpoint", "10deg"]),
        "remote setpoint while disabled",
    );
    let near = refusal(
        &usmctl(&instance, &["setpoint", "10deg"]),
        "local setpoint while disabled",
    );
    assert_eq!(far, near);
    assert!(far.contains("the drive is disabled"), "{far}");

    // Events, with the disable and enable of this test (the simulated
    // axis starts enabled); statistics.
    ok(remote(&gateway, &instance, &["enable"]), "enable again");
    let events = ok(remote(&gateway, &instance, &["events"]), "events");
    assert!(events.contains("disabled → enabled"), "{events}");
    assert!(events.contains("enabled → disabled"), "{events}");
    let local_events = ok(usmctl(&instance, &["events", "--json"]), "local events");
    let remote_events = ok(
        remote(&gateway, &instance, &["events", "--json"]),
        "remote events",
    );
    let last_line = |text: &str| text.trim().lines().last().unwrap_or_default().to_string();
    assert_eq!(last_line(&remote_events), last_line(&local_events));
    let stats: Value = serde_json::from_str(&ok(
        remote(&gateway, &instance, &["stats", "--json"]),
        "stats",
    ))
    .expect("stats --json is JSON");
    assert!(stats["ticks"].as_u64() > Some(0), "{stats}");
    let watched = ok(
        remote(&gateway, &instance, &["watch", "--count", "2"]),
        "watch",
    );
    assert_eq!(watched.lines().count(), 2, "{watched}");
}

#[test]
fn a_remote_recording_has_every_tick_and_re_executes() {
    let daemon = Daemon::start("rmtrec", &[]);
    let instance = daemon.instance.clone();
    let gateway = Gateway::start(&instance);
    gateway.wait_serving();
    let file = std::env::temp_dir().join(format!("{instance}.mcap"));
    let path = file.to_str().expect("temp paths are UTF-8");
    let endpoint = gateway.endpoint();
    // Traced too: a remote recorder touches no local shared memory.
    let trace = std::env::temp_dir().join(format!("{instance}-record.strace"));
    let mut recorder = Background::start_as(
        traced_usmctl(&trace),
        &instance,
        &["--connect", &endpoint, "record", path, "--duration", "4s"],
    );
    recorder.wait_for("recording instance");
    ok(remote(&gateway, &instance, &["disable"]), "disable");
    ok(remote(&gateway, &instance, &["enable"]), "enable");
    ok(
        remote(&gateway, &instance, &["setpoint", "36deg", "--wait"]),
        "setpoint 36deg --wait",
    );
    let exit = recorder.finish(None);
    let words = recorder.stderr();
    assert!(exit.success(), "{words}");
    assert!(words.contains("samples lost: 0"), "{words}");
    let count = |what: &str| -> u64 {
        let before = words.split(what).next().unwrap_or_default();
        let number = before.trim_end().rsplit([' ', ',']).next().unwrap_or("");
        number.parse().unwrap_or(0)
    };
    assert!(count(" state samples") > 1000, "{words}");
    assert!(count(" controller snapshots") >= 1, "{words}");
    // disable, enable and the setpoint, as the daemon logged them.
    assert!(count(" commands") >= 3, "{words}");
    assert!(count(" events") >= 2, "{words}");
    assert_no_local_shared_memory(&trace);
    // It asked for a snapshot at its start, before the operator's first
    // command, as a local recorder does (without, the first came within a
    // second, and the ticks before it could not be re-executed).
    let recording = usm_recording::Recording::open(&file).expect("read the recording");
    let kinds: Vec<_> = recording
        .commands
        .iter()
        .map(|(_, _, entry)| CommandKind::from_code(entry.request.kind))
        .collect();
    assert_eq!(
        kinds.first(),
        Some(&Some(CommandKind::Snapshot)),
        "{kinds:?}"
    );

    // Re-executed from its first snapshot, bit for bit, with no gap: the
    // file a local recorder writes.
    assert_reexecutes(&instance, &file);
}

#[test]
fn a_flood_of_remote_commands_is_checked_queued_and_merged_as_local_ones_are() {
    let daemon = Daemon::start("rmtflood", &[]);
    let instance = daemon.instance.clone();
    let gateway = Gateway::start(&instance);
    gateway.wait_serving();
    let session = gateway.client();
    let key = gateway.key(&instance, "command");

    // 60 queries at once, without waiting for any reply: every fifth has
    // no unit, the others are setpoints of 1 to 48 degrees.
    let mut sent = Vec::new();
    for n in 0..60 {
        let (payload, good) = if n % 5 == 4 {
            (
                r#"{"command":"setpoint","position":"36"}"#.to_string(),
                false,
            )
        } else {
            let degrees = sent.iter().filter(|(_, good, _)| *good).count() + 1;
            (
                format!(r#"{{"command":"setpoint","position":"{degrees}deg"}}"#),
                true,
            )
        };
        let replies = session
            .get(&key)
            .payload(payload)
            .timeout(Duration::from_secs(20))
            .wait()
            .expect("send a query");
        sent.push((replies, good, n));
    }
    let (mut accepted, mut busy) = (Vec::new(), 0);
    for (replies, good, n) in sent {
        let reply = replies
            .recv()
            .unwrap_or_else(|_| panic!("query {n} got no reply: {}", gateway.stderr()));
        match (reply.result(), good) {
            (Ok(sample), true) => {
                let value: Value = serde_json::from_slice(&sample.payload().to_bytes())
                    .expect("an acceptance is JSON");
                accepted.push((
                    value["command_id"].as_u64().expect("command_id"),
                    value["target_counts"].as_i64().expect("target_counts"),
                ));
            }
            (Err(refusal), good) => {
                let words = refusal.payload().try_to_string().unwrap_or_default();
                if good {
                    assert!(words.starts_with("busy:"), "query {n}: {words}");
                    busy += 1;
                } else {
                    assert!(
                        words.starts_with("bad position: '36' has no unit"),
                        "query {n}: {words}"
                    );
                }
            }
            (Ok(_), false) => panic!("query {n}, without a unit, was accepted"),
        }
        assert!(replies.recv().is_err(), "query {n} got two replies");
    }
    assert!(!accepted.is_empty(), "none accepted: {}", gateway.stderr());
    assert_eq!(accepted.len() + busy, 48);
    // Sent one at a time in the order they came: the daemon's ids rise.
    assert!(
        accepted.windows(2).all(|pair| pair[0].0 < pair[1].0),
        "{accepted:?}"
    );
    // The daemon merged them as it merges local ones: the last accepted
    // is where the axis goes, and the last it answered.
    let (last_id, last_target) = *accepted.last().unwrap();
    let start = Instant::now();
    let mut status = usm_tests::status_json(&instance);
    while (status["position_counts"].as_i64().unwrap_or(0) - last_target).abs()
        > usm_tests::on_target_counts()
    {
        assert!(start.elapsed() < LIMIT, "never arrived: {status}");
        std::thread::sleep(Duration::from_millis(50));
        status = usm_tests::status_json(&instance);
    }
    assert_eq!(status["setpoint_counts"].as_i64(), Some(last_target));
    assert_eq!(status["last_command_id"].as_u64(), Some(last_id));
}

#[test]
fn remote_mistakes_are_said_in_one_line() {
    let daemon = Daemon::start("rmtbad", &[]);
    let instance = daemon.instance.clone();
    let gateway = Gateway::start(&instance);
    gateway.wait_serving();

    let nobody = format!("tcp/127.0.0.1:{}", free_port());
    let unreachable = refusal(
        &usmctl(&instance, &["--connect", &nobody, "status"]),
        "status through no gateway",
    );
    assert!(unreachable.contains("host unreachable"), "{unreachable}");
    assert!(!unreachable.contains(".rs:"), "{unreachable}");
    let bad = refusal(
        &usmctl(&instance, &["--connect", "127.0.0.1:7447", "status"]),
        "an endpoint without its protocol",
    );
    assert!(bad.contains("use tcp/HOST:PORT"), "{bad}");
    let missing = refusal(
        &remote(&gateway, "nosuch", &["status"]),
        "an instance no gateway serves",
    );
    assert!(missing.contains("serves instance 'nosuch'"), "{missing}");
    let wrong_host = refusal(
        &remote(&gateway, &instance, &["--host", "elsewhere", "status"]),
        "the instance on another host",
    );
    assert!(wrong_host.contains("on host 'elsewhere'"), "{wrong_host}");
    let local_only = remote(&gateway, &instance, &["home"]);
    assert_eq!(local_only.status.code(), Some(2));
    assert!(
        stderr(&local_only).contains("does not work over --connect"),
        "{}",
        stderr(&local_only)
    );
    let no_connect = refusal(
        &usmctl(&instance, &["--host", "h", "status"]),
        "--host without --connect",
    );
    assert!(no_connect.contains("--connect"), "{no_connect}");
}

/// A gateway of another release (here a zenoh router that answers as one,
/// with the schema after ours) is refused by name before anything of it is
/// read, for status and for a command alike.
#[test]
fn a_gateway_of_another_schema_is_refused_by_name() {
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let config = format!(
        r#"{{ mode: "router", listen: {{ endpoints: ["{endpoint}"] }},
             scouting: {{ multicast: {{ enabled: false }}, gossip: {{ enabled: false }} }} }}"#
    );
    let config = zenoh::Config::from_json5(&config).expect("router config");
    let session = zenoh::open(config).wait().expect("open the router");
    let liveliness = session.liveliness();
    let _host = liveliness
        .declare_token("usm/elder")
        .wait()
        .expect("host token");
    let _axis = liveliness
        .declare_token("usm/elder/rmtschema")
        .wait()
        .expect("axis token");
    let theirs = usm_shm_schema::SCHEMA_VERSION + 1;
    let info = serde_json::json!({
        "host": "elder",
        "instance": "rmtschema",
        "daemon_version": "0.0.0",
        "schema_version": theirs,
        "monotonic_minus_realtime_ns": null,
        "config": null,
    })
    .to_string();
    let _queryable = session
        .declare_queryable("usm/elder/rmtschema/info")
        .callback(move |query| {
            let _ = query
                .reply("usm/elder/rmtschema/info", info.as_str())
                .wait();
        })
        .wait()
        .expect("info queryable");
    for args in [&["status"][..], &["setpoint", "10counts"][..]] {
        let mut all = vec!["--connect", endpoint.as_str()];
        all.extend_from_slice(args);
        let output = usmctl("rmtschema", &all);
        assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
        let words = refusal(&output, "a gateway of another schema");
        let expected = format!(
            "serves instance 'rmtschema' in usm schema {theirs}, and this client speaks schema {}",
            usm_shm_schema::SCHEMA_VERSION
        );
        assert!(words.contains(&expected), "{words}");
        assert!(words.contains("host 'elder'"), "{words}");
    }
}

#[test]
fn a_cut_link_ends_a_remote_move_in_words_and_the_axis_finishes_it() {
    let daemon = Daemon::start("rmtcut", &[]);
    let instance = daemon.instance.clone();
    let gateway = Gateway::start(&instance);
    gateway.wait_serving();
    ok(remote(&gateway, &instance, &["enable"]), "enable");

    // 2500 counts at 30 deg/s: three seconds of move, cut after half a second.
    let endpoint = gateway.endpoint();
    let mut mover = Background::start(
        &instance,
        &[&["--connect", endpoint.as_str()][..], &SLOW_MOVE[..]].concat(),
    );
    wait_for_command(&instance, 2);
    std::thread::sleep(Duration::from_millis(500));
    gateway.pause();
    let exit = mover.finish(None);
    assert!(!exit.success(), "the move's wait ended well without a link");
    let words = mover.stderr();
    assert!(words.contains("connection lost"), "{words}");
    assert_eq!(words.trim().lines().count(), 1, "{words}");

    // The network's silence did not stop the axis: it arrives.
    let status = wait_arrived(&instance, 2500);
    assert_eq!(status["mode"], "enabled", "{status}");
    gateway.resume();
}

#[test]
fn a_gateway_killed_and_started_again_is_reached_again_and_the_daemon_never_notices() {
    let daemon = Daemon::start("rmtre", &[]);
    let instance = daemon.instance.clone();
    let mut gateway = Gateway::start(&instance);
    gateway.wait_serving();
    ok(remote(&gateway, &instance, &["enable"]), "enable");
    let endpoint = gateway.endpoint();
    let mut watcher = Background::start(&instance, &["--connect", &endpoint, "watch"]);
    wait_for_a_remote_subscriber(&gateway, &instance);

    gateway.kill();
    let exit = watcher.finish(None);
    assert!(!exit.success(), "watch went on without its gateway");
    assert!(
        watcher.stderr().contains("connection lost"),
        "{}",
        watcher.stderr()
    );
    let down = refusal(
        &remote(&gateway, &instance, &["status"]),
        "status with the gateway down",
    );
    assert!(down.contains("host unreachable"), "{down}");

    gateway.restart();
    gateway.wait_serving();
    let status = remote_status(&gateway, &instance);
    assert_eq!(status["mode"], "enabled", "{status}");
    ok(
        remote(&gateway, &instance, &["setpoint", "36deg", "--wait"]),
        "setpoint after the restart",
    );
    // The daemon saw one client go and another come, nothing else.
    let local = usm_tests::status_json(&instance);
    assert_eq!(local["mode"], "enabled", "{local}");
    assert_eq!(local["fault"], "none", "{local}");
}

#[test]
fn a_daemon_that_stops_behind_a_gateway_is_not_called_a_lost_connection() {
    let mut daemon = Daemon::start("rmtstop", &[]);
    let instance = daemon.instance.clone();
    let gateway = Gateway::start(&instance);
    gateway.wait_serving();
    let endpoint = gateway.endpoint();
    let mut watcher = Background::start(&instance, &["--connect", &endpoint, "watch"]);
    wait_for_a_remote_subscriber(&gateway, &instance);

    // The gateway reads it until it lets it go; the files are checked after.
    daemon.check_leftovers = false;
    drop(daemon);
    let exit = watcher.finish(None);
    assert!(!exit.success(), "watch went on without its daemon");
    let words = watcher.stderr();
    assert!(words.contains(&format!("instance '{instance}'")), "{words}");
    assert!(!words.contains("connection lost"), "{words}");
    assert!(
        words.contains("stopped") || words.contains("sent nothing"),
        "{words}"
    );
    gateway.wait_for(&format!("no longer serving instance '{instance}'"));
    assert!(
        leftover_files(&instance).is_empty(),
        "{:?}",
        leftover_files(&instance)
    );
}

#[test]
fn two_gateways_routed_together_list_every_axis_and_reach_both() {
    let near = Daemon::start("rmtA", &[]);
    let far = Daemon::start("rmtB", &[]);
    let first = Gateway::start(&near.instance);
    first.wait_serving();
    // The second gateway joins the first, as a site's routers mesh.
    let joined = config_file(
        "gwjoin",
        &format!(
            r#"{{ connect: {{ endpoints: ["{}"] }} }}"#,
            first.endpoint()
        ),
    );
    let joined_path = joined.display().to_string();
    let second = Gateway::start_with(&[&far.instance], &["--config", &joined_path]);
    second.wait_serving();

    let start = Instant::now();
    let listed = loop {
        let listed = ok(remote(&first, &near.instance, &["list"]), "list");
        if listed.lines().count() == 2 || start.elapsed() > LIMIT {
            break listed;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let mut expected = [
        format!("{}/{}", first.host, near.instance),
        format!("{}/{}", second.host, far.instance),
    ];
    expected.sort();
    assert_eq!(listed.lines().collect::<Vec<_>>(), expected);

    // The far axis, through the near gateway.
    ok(remote(&first, &far.instance, &["enable"]), "enable far");
    let moved = ok(
        remote(&first, &far.instance, &["setpoint", "36deg", "--wait"]),
        "setpoint far",
    );
    assert!(moved.contains("reached 1000 counts"), "{moved}");
    let _ = std::fs::remove_file(&joined);
}

#[test]
fn without_credentials_nothing_is_seen_and_a_watcher_commands_nothing() {
    let daemon = Daemon::start("rmtacl", &[]);
    let instance = daemon.instance.clone();
    // The shipped example, with a users' file of the test's own.
    let (secure, users) = secure_config();
    let gateway = Gateway::start_with(&[&instance], &["--config", &secure.display().to_string()]);
    gateway.wait_serving();
    let alice = credentials("alice", "alice", "alice-watches");
    let bob = credentials("bob", "bob", "bob-operates");
    let mallory = credentials("mallory", "bob", "guessed");
    let config = |path: &std::path::PathBuf| path.display().to_string();

    // No credentials, or wrong ones: no session, so no key at all.
    for (who, extra) in [
        ("no credentials", vec![]),
        (
            "a wrong password",
            vec!["--zenoh-config".to_string(), config(&mallory)],
        ),
    ] {
        let mut args: Vec<&str> = extra.iter().map(String::as_str).collect();
        args.push("list");
        let output = remote(&gateway, &instance, &args);
        let words = refusal(&output, who);
        assert!(words.contains("host unreachable"), "{who}: {words}");
        assert!(!stdout(&output).contains(&instance), "{who} saw the axis");
    }

    // The watcher sees the axis and its state, and commands nothing.
    let watch = config(&alice);
    let listed = ok(
        remote(&gateway, &instance, &["--zenoh-config", &watch, "list"]),
        "list as a watcher",
    );
    assert!(listed.contains(&instance), "{listed}");
    let status: Value = serde_json::from_str(&ok(
        remote(
            &gateway,
            &instance,
            &["--zenoh-config", &watch, "status", "--json"],
        ),
        "status as a watcher",
    ))
    .expect("status --json is JSON");
    let commands_before = status["last_command_id"].clone();
    let refused = refusal(
        &remote(&gateway, &instance, &["--zenoh-config", &watch, "disable"]),
        "disable as a watcher",
    );
    assert!(refused.contains("watch, not operate"), "{refused}");
    let local = usm_tests::status_json(&instance);
    assert_eq!(local["last_command_id"], commands_before, "{local}");
    assert_eq!(local["mode"], "enabled", "{local}");

    // The operator commands.
    let operate = config(&bob);
    ok(
        remote(
            &gateway,
            &instance,
            &["--zenoh-config", &operate, "setpoint", "36deg", "--wait"],
        ),
        "setpoint as an operator",
    );
    usm_tests::assert_position_on_target(&instance, 1000);
    for path in [users, secure, alice, bob, mallory] {
        let _ = std::fs::remove_file(path);
    }
}

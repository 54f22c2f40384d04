//! How usmd starts and refuses to start.

use std::process::Command;

use usm_tests::{Daemon, leftover_files, stderr, unique_instance, usmd_path};

#[test]
fn a_second_daemon_on_the_same_instance_is_refused() {
    let first = Daemon::start("twice", &[]);
    let mut second = Daemon::spawn(&first.instance, &[]);
    second.check_leftovers = false;
    let status = second.wait_exit();
    assert_eq!(status.code(), Some(1));
    let log = second.log();
    assert!(
        log.contains(&format!(
            "instance '{}' is already served by a running usmd (pid {})",
            first.instance,
            first.pid().unwrap()
        )),
        "{log}"
    );
    assert_eq!(log.trim().lines().count(), 1, "{log}");
    // The first one is unharmed.
    assert_eq!(usm_tests::status_json(&first.instance)["mode"], "enabled");
}

#[test]
fn bad_config_and_flags_are_one_line_errors() {
    let dir = std::env::temp_dir().join(unique_instance("cfg"));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[controller]\nkp = 0.0\n").unwrap();
    let typo = dir.join("typo.toml");
    std::fs::write(&typo, "[loop]\npriorty = 50\n").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["--config".into(), bad.display().to_string()],
            "kp = 0 is not accepted: use a finite number > 0",
        ),
        (
            vec!["--config".into(), typo.display().to_string()],
            "unknown field `priorty`",
        ),
        (
            vec![
                "--config".into(),
                dir.join("missing.toml").display().to_string(),
            ],
            "cannot read config file",
        ),
        (vec!["--priority".into(), "0".into()], "--priority"),
        (vec!["--priority".into(), "high".into()], "--priority"),
        (
            vec!["--backend".into(), "fpga".into()],
            "possible values: sim",
        ),
        (
            vec!["--cpu".into(), "4096".into()],
            "--cpu 4096 is not accepted",
        ),
        (
            vec!["--instance".into(), "a b".into()],
            "instance name 'a b' is not valid",
        ),
    ];
    for (args, expected) in cases {
        let instance = unique_instance("cfg");
        let output = usm_tests::run_bounded({
            let mut command = Command::new(usmd_path());
            if !args.contains(&"--instance".to_string()) {
                command.arg("--instance").arg(&instance);
            }
            command.args(&args);
            command
        });
        assert!(!output.status.success(), "{args:?} started");
        let error = stderr(&output);
        assert!(error.contains(expected), "{args:?}: {error}");
        assert_eq!(error.trim().lines().count(), 1, "{args:?}: {error}");
        assert!(!error.contains("panicked"), "{args:?}: {error}");
        assert_eq!(leftover_files(&instance), Vec::<String>::new());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `setpriv` from util-linux drops the capabilities that SCHED_FIFO and
/// mlockall need, so root can play the unprivileged developer.
fn without_rt_privileges() -> Option<Command> {
    if !usm_tests::can_switch_users() {
        eprintln!("skipped: needs root and setpriv to drop CAP_SYS_NICE and CAP_IPC_LOCK");
        return None;
    }
    let mut command = Command::new("setpriv");
    command
        .args([
            "--bounding-set",
            "-sys_nice,-ipc_lock",
            "--inh-caps",
            "-sys_nice,-ipc_lock",
            "--",
        ])
        // RLIMIT_RTPRIO 0 and a small RLIMIT_MEMLOCK, as for a normal user.
        .arg("prlimit")
        .args(["--rtprio=0", "--memlock=65536", "--"])
        .arg(usmd_path());
    Some(command)
}

#[test]
fn without_privilege_it_runs_with_a_warning() {
    let Some(command) = without_rt_privileges() else {
        return;
    };
    let instance = unique_instance("nort");
    let daemon = Daemon::spawn_command(&instance, command, &[]);
    let start = std::time::Instant::now();
    while usm_tests::usmctl(&instance, &["status"]).status.code() != Some(0) {
        assert!(
            start.elapsed() < usm_tests::HANG_LIMIT,
            "never served; log:\n{}",
            daemon.log()
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let output = usm_tests::usmctl(&instance, &["setpoint", "36deg", "--wait"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let log = daemon.log();
    let warnings: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("NOT REAL-TIME"))
        .collect();
    assert_eq!(warnings.len(), 1, "{log}");
    assert!(
        warnings[0].contains("SCHED_FIFO") && warnings[0].contains("--require-rt"),
        "{log}"
    );
}

#[test]
fn require_rt_without_privilege_is_fatal() {
    let Some(command) = without_rt_privileges() else {
        return;
    };
    let instance = unique_instance("reqrt");
    let mut daemon = Daemon::spawn_command(&instance, command, &["--require-rt"]);
    let status = daemon.wait_exit();
    assert_eq!(status.code(), Some(1));
    let log = daemon.log();
    assert!(
        log.contains("real-time setup failed and --require-rt was given"),
        "{log}"
    );
    assert_eq!(leftover_files(&instance), Vec::<String>::new());
}

//! Another Unix user: iceoryx2's files are owner-only, so a process of
//! another user is refused in words that name the instance and its owner,
//! at once, without a hang, a panic or files left behind. Needs root (to
//! act as `nobody` with setpriv); skips with a message otherwise.

use std::process::Command;

use usm_tests::{
    Daemon, leftover_files, run_bounded, stderr, unique_instance, usmctl_path, usmd_path,
};

fn as_nobody(program: std::path::PathBuf) -> Command {
    let mut command = Command::new("setpriv");
    command
        .args(["--reuid=nobody", "--regid=nogroup", "--clear-groups", "--"])
        .arg(program);
    command
}

#[test]
fn another_user_is_refused_naming_the_owner() {
    if !usm_tests::can_switch_users() {
        eprintln!("skipped: needs root and setpriv to act as another user");
        return;
    }
    let daemon = Daemon::start("access", &[]);
    let owner = usm_shm_schema::owner::user_name(nix::unistd::Uid::effective().as_raw());
    let expected = format!(
        "permission denied for instance '{}' (owned by user '{owner}')",
        daemon.instance
    );
    for args in [
        vec!["status"],
        vec!["setpoint", "10deg"],
        vec!["stats", "--json"],
    ] {
        let mut command = as_nobody(usmctl_path());
        command.arg("--instance").arg(&daemon.instance).args(&args);
        let output = run_bounded(command);
        assert_eq!(
            output.status.code(),
            Some(1),
            "{args:?}: {}",
            stderr(&output)
        );
        let error = stderr(&output);
        assert_eq!(error.trim().lines().count(), 1, "{error}");
        assert!(error.contains(&expected), "{args:?}: {error}");
        assert!(!error.contains("panicked"));
    }
    // A daemon of another user on the same instance: refused the same way.
    let mut command = as_nobody(usmd_path());
    command.arg("--instance").arg(&daemon.instance);
    let output = run_bounded(command);
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    assert!(stderr(&output).contains(&expected), "{}", stderr(&output));
    // The daemon is unharmed and still answers its own user.
    assert_eq!(usm_tests::status_json(&daemon.instance)["mode"], "enabled");
}

#[test]
fn an_instance_nobody_runs_is_not_a_permission_problem() {
    let instance = unique_instance("access-none");
    let output = usm_tests::usmctl(&instance, &["status"]);
    assert!(
        stderr(&output).contains("no usmd is running"),
        "{}",
        stderr(&output)
    );
    assert_eq!(leftover_files(&instance), Vec::<String>::new());
}

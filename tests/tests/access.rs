//! Another Unix user: iceoryx2's files are owner-only, so a process of
//! another user is refused in words that name the instance and its owner,
//! at once, without a hang, a panic or files left behind; and what one user
//! left does not stop another user's instance. Needs root (to act as
//! `nobody` with setpriv); skips with a message otherwise.

use std::os::unix::fs::{DirBuilderExt, MetadataExt};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use nix::sys::signal::Signal;
use usm_shm_schema::InstanceName;
use usm_shm_schema::instance_dir::{choose_base, instance_root};
use usm_tests::{
    Daemon, HANG_LIMIT, leftover_files, run_bounded, stderr, unique_instance, usmctl_path,
    usmd_path,
};

fn as_nobody(program: std::path::PathBuf) -> Command {
    let mut command = Command::new("setpriv");
    command
        .args(["--reuid=nobody", "--regid=nogroup", "--clear-groups", "--"])
        .arg(program);
    command
}

/// `usmctl --instance <instance> <args…>` as nobody.
fn usmctl_as_nobody(instance: &str, args: &[&str]) -> std::process::Output {
    let mut command = as_nobody(usmctl_path());
    command
        .arg("--instance")
        .arg(instance)
        .args(args)
        .env_remove("USM_INSTANCE");
    run_bounded(command)
}

/// Where nobody's usmd keeps `instance`: /run/usm is not nobody's to write,
/// so its own directory under /tmp.
fn nobody_instance_root(instance: &str) -> PathBuf {
    let nobody = nix::unistd::User::from_name("nobody")
        .expect("passwd")
        .expect("user nobody");
    choose_base(false, nobody.uid.as_raw()).path.join(instance)
}

/// Removes, also when the test fails, the directories the test made.
struct MadeDirs(Vec<PathBuf>);

impl Drop for MadeDirs {
    fn drop(&mut self) {
        for dir in self.0.iter().rev() {
            let _ = std::fs::remove_dir(dir);
        }
    }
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

#[test]
fn what_root_left_does_not_stop_another_user_and_another_users_directory_is_named() {
    if !usm_tests::can_switch_users() {
        eprintln!("skipped: needs root and setpriv to act as another user");
        return;
    }
    // Root's usmd, killed: its directory stays, with its dead nodes.
    let mut stale = Daemon::start("stale-root", &[]);
    stale.check_leftovers = false;
    stale.stop_with(Signal::SIGKILL);
    let stale_root = instance_root(&InstanceName::new(&stale.instance).unwrap());
    assert!(stale_root.exists(), "{} is gone", stale_root.display());
    assert_eq!(std::fs::metadata(&stale_root).unwrap().uid(), 0);

    // Another user's instance starts, serves that user, and leaves nothing.
    let instance = unique_instance("after-root");
    let mut daemon = Daemon::spawn_command(&instance, as_nobody(usmd_path()), &[]);
    let start = Instant::now();
    let status = loop {
        let output = usmctl_as_nobody(&instance, &["status", "--json"]);
        if output.status.success() {
            break output;
        }
        assert!(
            start.elapsed() < HANG_LIMIT,
            "nobody's usmd did not serve: {}\nlog:\n{}",
            stderr(&output),
            daemon.log()
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let status: serde_json::Value = serde_json::from_slice(&status.stdout).unwrap();
    assert_eq!(status["mode"], "enabled", "{status}");
    let nobody_root = nobody_instance_root(&instance);
    assert!(nobody_root.exists(), "not in {}", nobody_root.display());
    assert_eq!(daemon.stop_with(Signal::SIGTERM).code(), Some(0));
    assert!(!nobody_root.exists(), "{} stayed", nobody_root.display());
    assert_eq!(leftover_files(&instance), Vec::<String>::new());

    // Root's next usmd on its instance cleans what the killed one left.
    let cleaned = Daemon::start_on(&stale.instance, &[]);
    assert!(
        cleaned.log().contains("died without stopping"),
        "{}",
        cleaned.log()
    );
    drop(cleaned);
    assert!(!stale_root.exists(), "{} stayed", stale_root.display());

    // A directory of root where nobody keeps this instance: both programs
    // name it and its owner, and leave it alone.
    let instance = unique_instance("foreign-dir");
    let foreign = nobody_instance_root(&instance);
    let base = foreign.parent().unwrap().to_path_buf();
    let mut made = MadeDirs(Vec::new());
    if !base.exists() {
        std::fs::DirBuilder::new()
            .mode(0o700)
            .create(&base)
            .unwrap();
        made.0.push(base.clone());
        let nobody = nix::unistd::User::from_name("nobody").unwrap().unwrap();
        nix::unistd::chown(&base, Some(nobody.uid), Some(nobody.gid)).unwrap();
    }
    std::fs::create_dir(&foreign).unwrap();
    made.0.push(foreign.clone());
    let expected = format!(
        "permission denied for instance '{instance}' (owned by user 'root'): {} belongs to that user",
        foreign.display()
    );
    let mut usmd = as_nobody(usmd_path());
    usmd.arg("--instance").arg(&instance);
    for (what, output) in [
        ("usmd", run_bounded(usmd)),
        ("usmctl", usmctl_as_nobody(&instance, &["status"])),
    ] {
        let error = stderr(&output);
        assert_eq!(output.status.code(), Some(1), "{what}: {error}");
        assert!(error.contains(&expected), "{what}: {error}");
        assert!(!error.contains("panicked"), "{what}: {error}");
    }
    assert_eq!(
        usmctl_as_nobody(&instance, &["status"])
            .stderr
            .split(|&b| b == b'\n')
            .filter(|line| !line.is_empty())
            .count(),
        1
    );
    assert!(
        Path::new(&foreign).is_dir(),
        "the refused programs removed it"
    );
    assert_eq!(leftover_files(&instance), Vec::<String>::new());
}

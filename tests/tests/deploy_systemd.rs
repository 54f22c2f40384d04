//! The .deb under a real systemd: `tests/deploy/systemd-nspawn.sh` boots a
//! minimal Debian tree with systemd-nspawn, installs the package, and drives
//! usmd.service (READY=1, usmctl as user usmd, a watchdog restart, a stop
//! that turns the drive off). Skips, saying why, without root, the tools or
//! the package (`cargo deb -p usmd`; .ci/run packs the debug build after
//! `cargo test --workspace` and runs this test again with
//! `USM_DEPLOY_REQUIRED=1`, which turns the missing package into a failure).

use std::fs::File;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use nix::sys::signal::{Signal, killpg};
use nix::unistd::Pid;

/// The whole script: mmdebstrap (downloads a few hundred packages), boot,
/// checks, shutdown. Its own steps have deadlines; this one catches a hang.
const SCRIPT_LIMIT: Duration = Duration::from_secs(25 * 60);
/// After SIGTERM the script tears the container down (its own limit is 30 s).
const TEARDOWN_LIMIT: Duration = Duration::from_secs(60);
/// The script's exit code for "cannot run here" (the automake convention).
const SKIPPED: i32 = 77;

/// What the script prints once each check has passed.
const CHECKS: [&str; 11] = [
    "ok: dpkg -i installed",
    "ok: usmd.service active through READY=1",
    "ok: usmctl status answered as user usmd",
    "ok: usmctl setpoint 36deg --wait: reached 1000 counts",
    "ok: usmctl doctor: OK loop scheduling SCHED_FIFO",
    "ok: usm-gateway.service as shipped: usmctl --connect tcp/127.0.0.1:7447 status answered",
    "ok: usmctl doctor: OK gateway /etc/usm/gateway.json5",
    "ok: watchdog restarted usmd.service after SIGSTOP of usmd-loop",
    "ok: the restarted usmd started in safe mode",
    "ok: systemctl stop: inactive, exit 0, journal: usmd stopped: drive off",
    "ok: all deployment checks passed",
];

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the tests crate sits in the workspace")
        .to_path_buf()
}

/// The newest `usmd_*.deb` that `cargo deb -p usmd` left in target/debian.
fn built_package() -> Option<PathBuf> {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"));
    let entries = std::fs::read_dir(target.join("debian")).ok()?;
    entries
        .filter_map(Result::ok)
        .filter(|entry| {
            let name = entry.file_name();
            let name = name.to_string_lossy();
            name.starts_with("usmd_") && name.ends_with(".deb")
        })
        .max_by_key(|entry| entry.metadata().and_then(|m| m.modified()).ok())
        .map(|entry| entry.path())
}

#[test]
fn the_package_runs_under_systemd_in_a_container() {
    if !nix::unistd::Uid::effective().is_root() {
        eprintln!("skipped: not root (systemd-nspawn needs root)");
        return;
    }
    let Some(deb) = built_package() else {
        let missing = "no target/debian/usmd_*.deb (run `cargo deb -p usmd` first)";
        assert!(
            std::env::var_os("USM_DEPLOY_REQUIRED").is_none(),
            "USM_DEPLOY_REQUIRED is set and there is {missing}"
        );
        eprintln!("skipped: {missing}");
        return;
    };

    let log_path =
        std::env::temp_dir().join(format!("{}.log", usm_tests::unique_instance("deploy")));
    let log = File::create(&log_path).expect("script log");
    let mut script = Command::new("bash")
        .arg(workspace_root().join("tests/deploy/systemd-nspawn.sh"))
        .arg(&deb)
        .stdin(Stdio::null())
        .stdout(log.try_clone().expect("log handle"))
        .stderr(log)
        // Its own process group: a hang is ended for the script and
        // whatever it runs (mmdebstrap, systemd-nspawn) at once.
        .process_group(0)
        .spawn()
        .expect("spawn tests/deploy/systemd-nspawn.sh");

    let started = Instant::now();
    let status = loop {
        if let Some(status) = script.try_wait().expect("wait for the script") {
            break Some(status);
        }
        if started.elapsed() > SCRIPT_LIMIT {
            break None;
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let group = Pid::from_raw(script.id() as i32);
    let status = status.or_else(|| {
        // The script's trap ends the container; SIGKILL only if that hangs
        // too (the script runs as PID 1 of its own PID namespace, so the
        // container and everything else it started die with it).
        let _ = killpg(group, Signal::SIGTERM);
        let asked = Instant::now();
        while asked.elapsed() < TEARDOWN_LIMIT {
            if let Ok(Some(_)) = script.try_wait() {
                return None;
            }
            std::thread::sleep(Duration::from_millis(200));
        }
        let _ = killpg(group, Signal::SIGKILL);
        let _ = script.wait();
        None
    });
    let output = std::fs::read_to_string(&log_path).unwrap_or_default();
    let _ = std::fs::remove_file(&log_path);
    println!("{output}");

    let Some(status) = status else {
        panic!("the deployment script did not finish within {SCRIPT_LIMIT:?}\n{output}");
    };
    if status.code() == Some(SKIPPED) {
        let reason = output.lines().find(|l| l.starts_with("skipped:"));
        eprintln!(
            "{}",
            reason.unwrap_or("skipped: the script cannot run here")
        );
        return;
    }
    let failure = output.lines().find(|line| line.starts_with("FAIL:"));
    assert!(
        status.success(),
        "{} ({status})\n{output}",
        failure.unwrap_or("FAIL: the deployment script failed without saying why")
    );
    for check in CHECKS {
        assert!(
            output.lines().any(|line| line.starts_with(check)),
            "the script passed but never printed `{check}…`\n{output}"
        );
    }
}

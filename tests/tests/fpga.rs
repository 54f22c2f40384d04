//! The hardware path end to end: usmd on `--backend mmap`, the emulated FPGA
//! behind a register file, usmctl moving it; the watchdog; the 2³² wrap;
//! and the devices usmd refuses.

use std::process::Command;
use std::time::{Duration, Instant};

use nix::sys::signal::Signal;
use usm_tests::{
    Background, Daemon, Emulator, HANG_LIMIT, assert_on_target, assert_position_on_target,
    leftover_files, run_bounded, status_json, stderr, unique_instance, usmctl, usmd_path,
};

#[test]
fn setpoint_36deg_reaches_1000_counts_on_the_emulated_fpga() {
    let emulator = Emulator::start("emu", &[]);
    let daemon = Daemon::start_on_emulator("hw", &emulator);
    // Hardware starts with the drive off.
    assert_eq!(status_json(&daemon.instance)["mode"], "disabled");
    assert_eq!(emulator.status()["drive_enabled"], false);
    let enabled = usmctl(&daemon.instance, &["enable"]);
    assert!(enabled.status.success(), "{}", stderr(&enabled));
    // Hardware wants a reference before an absolute target: here will do.
    let homed = usmctl(&daemon.instance, &["home", "--method", "here", "--wait"]);
    assert!(homed.status.success(), "{}", stderr(&homed));
    let moved = usmctl(&daemon.instance, &["setpoint", "36deg", "--wait"]);
    assert!(moved.status.success(), "{}", stderr(&moved));
    assert_position_on_target(&daemon.instance, 1000);
    let registers = emulator.status();
    assert_on_target(&registers["encoder_count"], 1000, &registers.to_string());
    assert_eq!(registers["drive_enabled"], true);
    assert_eq!(registers["watchdog_enabled"], true);
    assert_eq!(registers["watchdog_tripped"], false);
    drop(daemon);
    // Stopped: drive off, watchdog disarmed.
    let registers = emulator.status();
    assert_eq!(registers["drive_enable_requested"], false, "{registers}");
    assert_eq!(registers["watchdog_enabled"], false, "{registers}");
}

/// usmd on the emulated FPGA, enabled and sent a turn on.
fn turning_a_turn(tag: &str) -> (Emulator, Daemon) {
    let emulator = Emulator::start(&format!("emu-{tag}"), &[]);
    let daemon = Daemon::start_on_emulator(&format!("hw-{tag}"), &emulator);
    assert!(usmctl(&daemon.instance, &["enable"]).status.success());
    assert!(
        usmctl(&daemon.instance, &["setpoint", "--relative", "360deg"])
            .status
            .success()
    );
    (emulator, daemon)
}

#[test]
fn a_descheduled_emulator_shows_the_daemon_no_encoder_jump() {
    let (emulator, daemon) = turning_a_turn("stall");
    // At full speed: about 5 counts a period.
    let start = Instant::now();
    while status_json(&daemon.instance)["position_counts"]
        .as_i64()
        .unwrap_or(0)
        < 500
    {
        assert!(start.elapsed() < HANG_LIMIT, "the rotor never got going");
        std::thread::sleep(Duration::from_millis(5));
    }
    // Descheduled for 150 ms, as a loaded machine does (short of the
    // supervisor's 300 ms stall): caught up 100 ms at once, as the emulator
    // did, that was 470 counts in one period, against the 200 the
    // supervisor believes, and an encoder fault.
    emulator.signal(Signal::SIGSTOP);
    std::thread::sleep(Duration::from_millis(150));
    emulator.signal(Signal::SIGCONT);
    std::thread::sleep(Duration::from_millis(100));
    let status = status_json(&daemon.instance);
    assert_eq!(status["mode"], "enabled", "{status}");
    assert_eq!(status["fault"], "none", "{status}");
    // And the move still ends on its target.
    let start = Instant::now();
    while status_json(&daemon.instance)["on_target"] != true {
        assert!(start.elapsed() < HANG_LIMIT, "the move never ended");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_position_on_target(&daemon.instance, 10_000);
    // A rotor stopped at the full drive is no dead-zone to learn.
    let learned = status_json(&daemon.instance)["dead_zone_estimate_deg"]
        .as_f64()
        .unwrap_or(f64::NAN);
    assert!(learned < 10.0, "dead-zone estimate {learned}°");
}

#[test]
fn a_stopped_daemon_trips_the_watchdog_and_the_drive_goes_off() {
    let (emulator, daemon) = turning_a_turn("wd");
    let start = Instant::now();
    while emulator.status()["drive_enabled"] != true {
        assert!(start.elapsed() < HANG_LIMIT, "the drive never came on");
        std::thread::sleep(Duration::from_millis(5));
    }
    daemon.signal(Signal::SIGSTOP);
    let start = Instant::now();
    while emulator.status()["watchdog_tripped"] != true {
        assert!(start.elapsed() < HANG_LIMIT, "the watchdog never tripped");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(emulator.status()["drive_enabled"], false);
    daemon.signal(Signal::SIGCONT);
    let start = Instant::now();
    loop {
        let status = status_json(&daemon.instance);
        if status["mode"] == "fault" {
            assert!(
                status["fault"]
                    .as_str()
                    .unwrap()
                    .contains("watchdog tripped"),
                "{status}"
            );
            break;
        }
        assert!(
            start.elapsed() < HANG_LIMIT,
            "usmd never saw the trip: {status}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let refused = usmctl(&daemon.instance, &["setpoint", "0deg"]);
    assert!(
        stderr(&refused).contains("in fault"),
        "{}",
        stderr(&refused)
    );
}

#[test]
fn a_move_across_the_32_bit_wrap_has_no_jump() {
    // −1000 as a signed 32-bit count: the move to 0 crosses 2³².
    let emulator = Emulator::start("emu-wrap", &["--initial-count", "4294966296"]);
    let daemon = Daemon::start_on_emulator("hw-wrap", &emulator);
    assert_position_on_target(&daemon.instance, -1000);
    let file = std::env::temp_dir().join(format!("{}.mcap", daemon.instance));
    let mut recorder = Background::start(
        &daemon.instance,
        &["record", file.to_str().unwrap(), "--duration", "2s"],
    );
    recorder.wait_for("recording instance");
    assert!(usmctl(&daemon.instance, &["enable"]).status.success());
    let moved = usmctl(
        &daemon.instance,
        &["setpoint", "--relative", "36deg", "--wait"],
    );
    assert!(moved.status.success(), "{}", stderr(&moved));
    assert!(recorder.finish(None).success(), "{}", recorder.stderr());
    assert_position_on_target(&daemon.instance, 0);
    assert_on_target(&emulator.status()["encoder_count"], 0, "encoder");
    let recording = usm_recording::Recording::open(&file).unwrap();
    let positions: Vec<i64> = recording
        .states
        .iter()
        .map(|(_, _, s)| s.position_counts)
        .collect();
    // A wrap mistake jumps by about 2³² counts. Real steps stay far below
    // 500, even when the emulator (an ordinary process) is descheduled for
    // milliseconds and then catches its motor up in one step.
    let largest_step = positions
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .max()
        .unwrap();
    assert!(
        largest_step <= 500,
        "the position jumped by {largest_step} counts"
    );
    assert_eq!(positions.first(), Some(&-1000));
    assert_eq!(positions.last(), Some(&0));
    std::fs::remove_file(file).unwrap();
}

fn refused_with(device: &str, extra: &[&str], expected: &str) {
    let instance = unique_instance("refuse");
    let mut command = Command::new(usmd_path());
    command
        .args([
            "--instance",
            &instance,
            "--backend",
            "mmap",
            "--device",
            device,
        ])
        .args(extra);
    let output = run_bounded(command);
    assert_eq!(
        output.status.code(),
        Some(1),
        "{device}: {}",
        stderr(&output)
    );
    let error = stderr(&output);
    assert!(error.contains(expected), "{device}: {error}");
    assert!(
        error.contains(device),
        "{device}: the error does not name the device: {error}"
    );
    assert_eq!(error.trim().lines().count(), 1, "{device}: {error}");
    assert!(!error.contains("panicked"));
    assert_eq!(leftover_files(&instance), Vec::<String>::new());
}

#[test]
fn unusable_devices_are_refused_in_one_line_naming_them() {
    let dir = std::env::temp_dir().join(unique_instance("devices"));
    std::fs::create_dir_all(&dir).unwrap();
    let blank = dir.join("blank.regs");
    std::fs::write(&blank, vec![0u8; 4096]).unwrap();
    refused_with(
        blank.to_str().unwrap(),
        &[],
        "is not a usm encoder/drive block: ID reads 0x00000000",
    );
    let small = dir.join("small.regs");
    std::fs::write(&small, vec![0u8; 100]).unwrap();
    refused_with(
        small.to_str().unwrap(),
        &[],
        "is 100 bytes; the register block needs 4096",
    );
    let newer = dir.join("newer.regs");
    let mut bytes = vec![0u8; 4096];
    bytes[0..4].copy_from_slice(b"USM1");
    bytes[4..8].copy_from_slice(&(2u32 << 16).to_le_bytes());
    std::fs::write(&newer, &bytes).unwrap();
    refused_with(
        newer.to_str().unwrap(),
        &[],
        "has register map version 2.0; this usmd drives version 1.x",
    );
    refused_with(
        dir.join("missing.regs").to_str().unwrap(),
        &[],
        "does not exist",
    );
    refused_with(
        "/dev/mem",
        &[],
        "give the block's physical address with --address",
    );
    refused_with(
        "/dev/mem",
        &["--address", "0x1001"],
        "must be a multiple of 4096",
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_device_the_user_may_not_open_is_refused() {
    if !usm_tests::can_switch_users() {
        eprintln!("skipped: needs root and setpriv to run usmd as another user");
        return;
    }
    let emulator = Emulator::start("emu-perm", &[]);
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&emulator.file, std::fs::Permissions::from_mode(0o600)).unwrap();
    let instance = unique_instance("perm");
    let mut command = Command::new("setpriv");
    command
        .args(["--reuid=65534", "--regid=65534", "--clear-groups", "--"])
        .arg(usmd_path())
        .args([
            "--instance",
            &instance,
            "--backend",
            "mmap",
            "--device",
            emulator.file_str(),
        ]);
    let output = run_bounded(command);
    assert_eq!(output.status.code(), Some(1));
    let error = stderr(&output);
    assert!(
        error.contains(&format!(
            "no permission to open FPGA device {}",
            emulator.file_str()
        )),
        "{error}"
    );
    assert_eq!(error.trim().lines().count(), 1, "{error}");
}

#[test]
fn the_emulator_latches_the_index_a_move_passes_and_shows_the_home_switch() {
    let emulator = Emulator::start(
        "emu-marks",
        &[
            "--index-at",
            "500",
            "--limits=-100000,100000",
            "--home-switch",
            "200",
        ],
    );
    let status = emulator.status();
    assert_eq!(status["version_minor"], 1);
    assert_eq!(status["index_events"], 0);
    assert_eq!(status["home_switch"], false);
    let daemon = Daemon::start_on_emulator("hw-marks", &emulator);
    assert!(usmctl(&daemon.instance, &["enable"]).status.success());
    // Not referenced: a relative setpoint is taken.
    let moved = usmctl(
        &daemon.instance,
        &["setpoint", "--relative", "36deg", "--wait"],
    );
    assert!(moved.status.success(), "{}", stderr(&moved));
    let status = emulator.status();
    assert_eq!(status["index_events"], 1, "{status}");
    assert_eq!(status["index_count"], 500, "{status}");
    assert_eq!(status["home_switch"], true, "{status}");
    assert_eq!(status["limit_negative"], false);
    assert_eq!(status["limit_positive"], false);
}

#[test]
fn usmd_still_drives_a_1_0_block() {
    let emulator = Emulator::start(
        "emu-v10",
        &["--register-version", "1.0", "--index-at", "500"],
    );
    let status = emulator.status();
    assert_eq!(status["version_minor"], 0);
    let daemon = Daemon::start_on_emulator("hw-v10", &emulator);
    assert!(usmctl(&daemon.instance, &["enable"]).status.success());
    // No index or switches to home with: only `here`.
    usm_tests::assert_refused(
        &daemon.instance,
        &["home", "--method", "index"],
        "register block 1.0",
    );
    let homed = usmctl(&daemon.instance, &["home", "--method", "here", "--wait"]);
    assert!(homed.status.success(), "{}", stderr(&homed));
    let moved = usmctl(&daemon.instance, &["setpoint", "36deg", "--wait"]);
    assert!(moved.status.success(), "{}", stderr(&moved));
    assert_position_on_target(&daemon.instance, 1000);
    // The new registers are not there: they stay 0.
    let status = emulator.status();
    assert_eq!(status["index_events"], 0);
    assert_eq!(status["index_count"], 0);
}

#[test]
fn bad_mark_flags_are_refused_in_one_line() {
    let file = std::env::temp_dir().join(format!("{}.regs", unique_instance("emu-bad")));
    for (flags, expected) in [
        (&["--limits", "5,3"][..], "use NEG,POS with NEG < POS"),
        (&["--bounce", "2000"][..], "use 0 to 1000 (ms)"),
        (&["--register-version", "2.0"][..], "1.0, 1.1"),
    ] {
        let mut command = Command::new(usm_tests::emulator_path());
        command.arg("--file").arg(&file).args(flags);
        let output = run_bounded(command);
        assert_eq!(output.status.code(), Some(2), "{flags:?}");
        let error = stderr(&output);
        assert!(error.contains(expected), "{flags:?}: {error}");
        assert_eq!(error.trim().lines().count(), 1, "{flags:?}: {error}");
    }
    assert!(!file.exists(), "a refused emulator created its file");
}

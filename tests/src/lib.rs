//! Harness for the end-to-end tests: start `usmd` on an instance of its own,
//! run `usmctl` against it, and make sure nothing is left behind (processes
//! or shared-memory files) whatever the test does.
//!
//! The binaries are the ones `cargo test --workspace` builds next to the
//! test executables (target/<profile>/usmd and usmctl).

pub mod certificates;
pub mod gateway;
pub mod netns;
pub mod units;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;

/// Longest any single command may take before the test calls it a hang.
/// Generous: it guards against hangs, it does not measure speed.
pub const HANG_LIMIT: Duration = Duration::from_secs(30);

/// A configuration file with `text`, under a unique name in the temp dir.
pub fn config_file(tag: &str, text: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("{}.toml", unique_instance(tag)));
    std::fs::write(&path, text).expect("config file");
    path
}

/// Root with `setpriv` (util-linux): a test can run usmd as another user
/// or without capabilities. Says why when not, for the skip message.
pub fn can_switch_users() -> bool {
    let root = nix::unistd::Uid::effective().is_root();
    let setpriv = Command::new("setpriv")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    root && setpriv
}

/// Where files of an instance may be found by its prefix: its shared memory,
/// and the directory of iceoryx2's default configuration, which usm must
/// not use (each instance has a directory of its own).
const SHARED_MEMORY_DIRS: [&str; 2] = ["/dev/shm", "/tmp/iceoryx2"];

static NEXT_INSTANCE: AtomicU32 = AtomicU32::new(0);

/// A fresh instance name for this test process: `<tag>-<pid>-<n>`.
pub fn unique_instance(tag: &str) -> String {
    let n = NEXT_INSTANCE.fetch_add(1, Ordering::Relaxed);
    let name = format!("{tag}-{}-{n}", std::process::id());
    assert!(
        name.len() <= 32,
        "instance name {name} too long; shorten the tag"
    );
    name
}

fn binary(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test> → target/<profile>/<name>
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target directory");
    let path = dir.join(name);
    assert!(
        path.exists(),
        "{} not found: run the tests with `cargo test --workspace`, which builds it",
        path.display()
    );
    path
}

pub fn usmd_path() -> PathBuf {
    binary("usmd")
}

pub fn usmctl_path() -> PathBuf {
    binary("usmctl")
}

pub fn emulator_path() -> PathBuf {
    binary("usm-fpga-emu")
}

pub fn gateway_path() -> PathBuf {
    binary("usm-gateway")
}

/// `usm-fpga-emu` playing the FPGA behind a register file of its own;
/// stopped, and the file removed, on drop.
pub struct Emulator {
    child: Option<Child>,
    pub file: PathBuf,
}

impl Emulator {
    pub fn start(tag: &str, extra: &[&str]) -> Emulator {
        let file = std::env::temp_dir().join(format!("{}.regs", unique_instance(tag)));
        let child = Command::new(emulator_path())
            .arg("--file")
            .arg(&file)
            .args(extra)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn usm-fpga-emu");
        let emulator = Emulator {
            child: Some(child),
            file,
        };
        let start = Instant::now();
        while emulator.try_status().is_none() {
            assert!(
                start.elapsed() < HANG_LIMIT,
                "the emulator never created its register file"
            );
            std::thread::sleep(Duration::from_millis(10));
        }
        emulator
    }

    pub fn file_str(&self) -> &str {
        self.file.to_str().expect("temp paths are UTF-8")
    }

    fn try_status(&self) -> Option<serde_json::Value> {
        let mut command = Command::new(emulator_path());
        command
            .arg("--file")
            .arg(&self.file)
            .args(["--status", "--json"]);
        let output = run_bounded(command);
        output
            .status
            .success()
            .then(|| serde_json::from_slice(&output.stdout).ok())
            .flatten()
    }

    /// `usm-fpga-emu --status --json`.
    pub fn status(&self) -> serde_json::Value {
        self.try_status().expect("emulator status")
    }

    /// Sends the emulator a signal (SIGSTOP: descheduled, as a loaded
    /// machine does to it).
    pub fn signal(&self, signal: Signal) {
        let child = self.child.as_ref().expect("emulator running");
        kill(Pid::from_raw(child.id() as i32), signal).expect("signal usm-fpga-emu");
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = kill(Pid::from_raw(child.id() as i32), Signal::SIGTERM);
            let _ = child.wait();
        }
        let _ = std::fs::remove_file(&self.file);
    }
}

/// Runs a command to completion, killing it (and failing) if it hangs.
/// Its output is drained as it comes: a child that writes more than a pipe
/// holds would otherwise wait for a reader that waits for it.
pub fn run_bounded(mut command: Command) -> Output {
    let mut child = command
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let drain = |pipe: Option<Box<dyn std::io::Read + Send>>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            if let Some(mut pipe) = pipe {
                let _ = pipe.read_to_end(&mut bytes);
            }
            bytes
        })
    };
    let stdout = drain(child.stdout.take().map(|p| Box::new(p) as _));
    let stderr = drain(child.stderr.take().map(|p| Box::new(p) as _));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("try_wait") {
            break status;
        }
        if start.elapsed() > HANG_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            // A grandchild may still hold the pipe: read it only if it closed.
            std::thread::sleep(Duration::from_millis(200));
            let stderr = if stderr.is_finished() {
                stderr.join().unwrap_or_default()
            } else {
                b"(still open)".to_vec()
            };
            panic!(
                "{command:?} hung for {HANG_LIMIT:?}; stderr: {}",
                String::from_utf8_lossy(&stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Output {
        status,
        stdout: stdout.join().unwrap_or_default(),
        stderr: stderr.join().unwrap_or_default(),
    }
}

/// `usmd <args…>` run to completion (offline subcommands, refused starts).
pub fn usmd(args: &[&str]) -> Output {
    let mut command = Command::new(usmd_path());
    command.args(args).env_remove("USM_INSTANCE");
    run_bounded(command)
}

/// `usmctl --instance <instance> <args…>`.
pub fn usmctl(instance: &str, args: &[&str]) -> Output {
    let mut command = Command::new(usmctl_path());
    command.arg("--instance").arg(instance).args(args);
    command
        .env_remove("USM_INSTANCE")
        .env_remove("USM_CONNECT")
        .env_remove("USM_ZENOH_CONFIG");
    run_bounded(command)
}

pub fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

pub fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// `usmctl status --json`, parsed.
pub fn status_json(instance: &str) -> serde_json::Value {
    let output = usmctl(instance, &["status", "--json"]);
    assert!(
        output.status.success(),
        "status failed: {}",
        stderr(&output)
    );
    serde_json::from_slice(&output.stdout).expect("status --json prints one JSON object")
}

/// The on-target window of the default configuration, in whole counts: a
/// move that `--wait` calls done may rest anywhere inside it (a missed tick
/// on a shared machine moves the simulated motor on, as a stalled loop
/// would).
pub fn on_target_counts() -> i64 {
    usmd::motion_config::MotionConfig::default()
        .on_target_window_counts
        .floor() as i64
}

/// Asserts that `value` (a position or an error in counts) lies within the
/// on-target window of `target`.
pub fn assert_on_target(value: &serde_json::Value, target: i64, context: &str) {
    let counts = value.as_i64().unwrap_or(i64::MAX);
    let window = on_target_counts();
    assert!(
        (counts - target).abs() <= window,
        "{counts} counts is not within {window} of {target}: {context}"
    );
}

/// Asserts that the instance's position lies within the on-target window
/// of `target`.
pub fn assert_position_on_target(instance: &str, target: i64) {
    let status = status_json(instance);
    assert_on_target(&status["position_counts"], target, &status.to_string());
}

/// The error in "final error N counts" of a `--wait` line, if it has one.
pub fn final_error_counts(text: &str) -> Option<i64> {
    let rest = text.split("final error ").nth(1)?;
    rest.split(' ').next()?.parse().ok()
}

/// Waits, at most `limit`, until what `read` returns contains `text`;
/// fails with what it last read, in `who`'s name.
pub fn wait_until_contains(read: impl Fn() -> String, text: &str, limit: Duration, who: &str) {
    let start = Instant::now();
    loop {
        let now = read();
        if now.contains(text) {
            return;
        }
        assert!(
            start.elapsed() < limit,
            "{who} never printed {text:?}:\n{now}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Polls `status --json` until `done` holds, for at most 5 s; returns the
/// last status either way (the caller asserts what it needed).
pub fn wait_for_status(
    instance: &str,
    done: impl Fn(&serde_json::Value) -> bool,
) -> serde_json::Value {
    let mut status = status_json(instance);
    for _ in 0..250 {
        if done(&status) {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
        status = status_json(instance);
    }
    status
}

/// Starts `usmctl args` (a command that waits), waits (5 s at most) until
/// the state shows `under_way`, runs `usmctl interrupt` (a stop, or
/// another command), and returns the waiting command's error once it has
/// failed; asserted to be one line.
pub fn interrupted_wait(
    instance: &str,
    args: &[&str],
    under_way: impl Fn(&serde_json::Value) -> bool,
    interrupt: &[&str],
) -> String {
    let mut waiting = Background::start(instance, args);
    let status = wait_for_status(instance, &under_way);
    assert!(under_way(&status), "{args:?} never under way: {status}");
    let interrupted = usmctl(instance, interrupt);
    assert!(interrupted.status.success(), "{}", stderr(&interrupted));
    assert!(
        !waiting.finish(None).success(),
        "{args:?}: {}",
        waiting.stderr()
    );
    let words = waiting.stderr();
    assert_eq!(words.trim().lines().count(), 1, "{words}");
    words
}

/// Runs `usmctl args` and asserts it is refused in one line that contains
/// `words`, without a panic.
pub fn assert_refused(instance: &str, args: &[&str], words: &str) {
    let output = usmctl(instance, args);
    assert!(!output.status.success(), "{args:?} was accepted");
    let error = stderr(&output);
    assert!(error.contains(words), "{args:?}: {error}");
    assert_eq!(error.trim().lines().count(), 1, "{args:?}: {error}");
    assert!(!error.contains("panicked"), "{args:?}: {error}");
}

/// A `usmctl` left running in the background (record, replay); stopped on drop.
pub struct Background {
    child: Option<Child>,
    pub stderr_path: PathBuf,
}

impl Background {
    pub fn start(instance: &str, args: &[&str]) -> Background {
        Background::start_as(Command::new(usmctl_path()), instance, args)
    }

    /// `usmctl --instance instance args…` as `command` runs it (`ip netns
    /// exec NS usmctl`, for one).
    pub fn start_as(mut command: Command, instance: &str, args: &[&str]) -> Background {
        let stderr_path = std::env::temp_dir().join(format!(
            "usmctl-{instance}-{}.log",
            NEXT_INSTANCE.fetch_add(1, Ordering::Relaxed)
        ));
        let log = std::fs::File::create(&stderr_path).expect("log file");
        let child = command
            .arg("--instance")
            .arg(instance)
            .args(args)
            .env_remove("USM_INSTANCE")
            .env_remove("USM_CONNECT")
            .env_remove("USM_ZENOH_CONFIG")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .expect("spawn usmctl");
        Background {
            child: Some(child),
            stderr_path,
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.as_ref().map_or(0, Child::id)
    }

    pub fn stderr(&self) -> String {
        std::fs::read_to_string(&self.stderr_path).unwrap_or_default()
    }

    /// Waits until its stderr contains `text` (it has started), or fails.
    pub fn wait_for(&self, text: &str) {
        wait_until_contains(|| self.stderr(), text, HANG_LIMIT, "it");
    }

    /// Sends `signal` (if given) and waits for the exit status.
    pub fn finish(&mut self, signal: Option<Signal>) -> ExitStatus {
        let mut child = self.child.take().expect("still running");
        if let Some(signal) = signal {
            let _ = kill(Pid::from_raw(child.id() as i32), signal);
        }
        let start = Instant::now();
        loop {
            if let Some(status) = child.try_wait().expect("try_wait") {
                return status;
            }
            if start.elapsed() > HANG_LIMIT {
                let _ = child.kill();
                panic!("usmctl did not exit: {}", self.stderr());
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

impl Drop for Background {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
        let _ = std::fs::remove_file(&self.stderr_path);
    }
}

/// Names of the shared-memory files of an instance that exist now, and its
/// directory (this user's) if it is still there.
pub fn leftover_files(instance: &str) -> Vec<String> {
    let prefix = format!("usm_{instance}_");
    let mut found = Vec::new();
    for dir in SHARED_MEMORY_DIRS {
        collect_with_prefix(Path::new(dir), &prefix, &mut found);
    }
    if let Ok(name) = usm_shm_schema::InstanceName::new(instance) {
        let root = usm_shm_schema::instance_dir::instance_root(&name);
        if root.exists() {
            found.push(root.display().to_string());
        }
    }
    found
}

fn collect_with_prefix(dir: &Path, prefix: &str, found: &mut Vec<String>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if entry.file_name().to_string_lossy().starts_with(prefix) {
            found.push(path.display().to_string());
        }
        if path.is_dir() {
            collect_with_prefix(&path, prefix, found);
        }
    }
}

/// A running `usmd` on its own instance; stopped (and checked) on drop.
pub struct Daemon {
    pub instance: String,
    /// Check on drop that the instance left no files; off for a daemon that
    /// shares its instance with another one still running.
    pub check_leftovers: bool,
    child: Option<Child>,
    log_path: PathBuf,
}

/// The configuration of [`Daemon::start_on_emulator`].
pub const EMULATOR_CONFIG: &str = "[mmap]\nwatchdog_timeout_us = 200000\n";

impl Daemon {
    /// Starts `usmd --instance <unique> <extra…>` and waits until it serves.
    pub fn start(tag: &str, extra: &[&str]) -> Daemon {
        let instance = unique_instance(tag);
        let daemon = Daemon::spawn(&instance, extra);
        daemon.wait_until_serving();
        daemon
    }

    /// [`Daemon::start`] with the loop's stall fault off, so that a SIGSTOP
    /// of seconds leaves it enabled, as under qemu (docs/fpga-core.md).
    pub fn start_stoppable(tag: &str) -> Daemon {
        let config = config_file(tag, "[supervisor]\nmax_missed_periods = 0\n");
        let daemon = Daemon::start(
            tag,
            &["--config", config.to_str().expect("temp paths are UTF-8")],
        );
        let _ = std::fs::remove_file(&config);
        daemon
    }

    /// Starts `usmd --backend mmap` on the emulator's register file, with a
    /// hardware watchdog of 200 ms: generous for a shared VM, where a tick
    /// can stall for several ms.
    pub fn start_on_emulator(tag: &str, emulator: &Emulator) -> Daemon {
        Daemon::start_on_emulator_with(tag, emulator, EMULATOR_CONFIG)
    }

    /// As [`Daemon::start_on_emulator`], with this configuration file.
    pub fn start_on_emulator_with(tag: &str, emulator: &Emulator, toml: &str) -> Daemon {
        Daemon::start_on_emulator_as(&unique_instance(tag), emulator, toml)
    }

    /// As [`Daemon::start_on_emulator_with`], on a given instance (e.g. a
    /// restart on the one a stopped daemon served).
    pub fn start_on_emulator_as(instance: &str, emulator: &Emulator, toml: &str) -> Daemon {
        let config = config_file(instance, toml);
        let args = [
            "--backend",
            "mmap",
            "--device",
            emulator.file_str(),
            "--config",
            config.to_str().expect("temp paths are UTF-8"),
        ];
        let daemon = Daemon::start_on(instance, &args);
        // Read once at start; the daemon no longer needs it.
        let _ = std::fs::remove_file(&config);
        daemon
    }

    /// Starts a prepared `usmd` command (e.g. with environment) on a unique
    /// instance and waits until it serves.
    pub fn start_command(tag: &str, command: Command, extra: &[&str]) -> Daemon {
        let instance = unique_instance(tag);
        let daemon = Daemon::spawn_command(&instance, command, extra);
        daemon.wait_until_serving();
        daemon
    }

    /// Kernel thread id of the daemon's loop thread (named `usmd-loop`).
    pub fn loop_thread_id(&self) -> u32 {
        let pid = self.pid().expect("daemon running");
        let tasks = std::fs::read_dir(format!("/proc/{pid}/task")).expect("/proc task list");
        for task in tasks.flatten() {
            let comm = std::fs::read_to_string(task.path().join("comm")).unwrap_or_default();
            if comm.trim() == "usmd-loop" {
                return task.file_name().to_string_lossy().parse().expect("tid");
            }
        }
        panic!("usmd {pid} has no thread named usmd-loop");
    }

    /// Starts usmd on a given instance (e.g. after a crash on it) and waits until it serves.
    pub fn start_on(instance: &str, extra: &[&str]) -> Daemon {
        let daemon = Daemon::spawn(instance, extra);
        daemon.wait_until_serving();
        daemon
    }

    /// Starts usmd without waiting (for tests of start-up failures).
    pub fn spawn(instance: &str, extra: &[&str]) -> Daemon {
        Daemon::spawn_command(instance, Command::new(usmd_path()), extra)
    }

    /// Starts usmd through a wrapper command (e.g. `setpriv … usmd`).
    pub fn spawn_command(instance: &str, mut command: Command, extra: &[&str]) -> Daemon {
        let log_path = std::env::temp_dir().join(format!("usmd-{instance}.log"));
        let log = std::fs::File::create(&log_path).expect("log file");
        command
            .arg("--instance")
            .arg(instance)
            .args(extra)
            .env_remove("USM_INSTANCE")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(log);
        let child = command.spawn().expect("spawn usmd");
        Daemon {
            instance: instance.to_string(),
            check_leftovers: true,
            child: Some(child),
            log_path,
        }
    }

    pub fn pid(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    /// What the daemon has logged so far.
    pub fn log(&self) -> String {
        std::fs::read_to_string(&self.log_path).unwrap_or_default()
    }

    /// Waits until its log contains `text`, or fails.
    pub fn wait_for_log(&self, text: &str) {
        wait_until_contains(|| self.log(), text, HANG_LIMIT, "usmd");
    }

    fn wait_until_serving(&self) {
        let start = Instant::now();
        loop {
            let output = usmctl(&self.instance, &["status", "--json"]);
            if output.status.success() {
                return;
            }
            assert!(
                start.elapsed() < HANG_LIMIT,
                "usmd on {} did not start serving; log:\n{}",
                self.instance,
                self.log()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Waits for the daemon to exit by itself (e.g. a refused start-up).
    pub fn wait_exit(&mut self) -> ExitStatus {
        let child = self.child.as_mut().expect("daemon was already stopped");
        let start = Instant::now();
        loop {
            if let Some(status) = child.try_wait().expect("try_wait") {
                self.child = None;
                return status;
            }
            if start.elapsed() > HANG_LIMIT {
                let _ = child.kill();
                panic!("usmd did not exit; log:\n{}", self.log());
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Sends a signal and returns at once.
    pub fn signal(&self, signal: Signal) {
        let pid = self.pid().expect("daemon running");
        kill(Pid::from_raw(pid as i32), signal).expect("signal usmd");
    }

    /// Sends a signal and waits for the exit status.
    pub fn stop_with(&mut self, signal: Signal) -> ExitStatus {
        let pid = self.pid().expect("daemon running");
        kill(Pid::from_raw(pid as i32), signal).expect("signal usmd");
        self.wait_exit()
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = kill(Pid::from_raw(child.id() as i32), Signal::SIGTERM);
            let start = Instant::now();
            while child.try_wait().ok().flatten().is_none() {
                if start.elapsed() > HANG_LIMIT {
                    let _ = child.kill();
                    let _ = child.wait();
                    break;
                }
                std::thread::sleep(Duration::from_millis(5));
            }
        }
        let log = self.log();
        let _ = std::fs::remove_file(&self.log_path);
        // Every test that starts a daemon also checks it left nothing behind.
        if self.check_leftovers && !std::thread::panicking() {
            let left = leftover_files(&self.instance);
            assert!(
                left.is_empty(),
                "usmd on {} left {left:?}; log:\n{log}",
                self.instance
            );
        }
    }
}

/// A bare iceoryx2 command client of an instance, for tests that send
/// requests faster, or with more in flight, than usmctl does. The node and
/// the service live as long as the client (fields drop in order).
pub struct RawCommandClient {
    pub client: iceoryx2::port::client::Client<
        iceoryx2::prelude::ipc::Service,
        usm_shm_schema::CommandRequest,
        (),
        usm_shm_schema::CommandReply,
        (),
    >,
    _service: iceoryx2::service::port_factory::request_response::PortFactory<
        iceoryx2::prelude::ipc::Service,
        usm_shm_schema::CommandRequest,
        (),
        usm_shm_schema::CommandReply,
        (),
    >,
    _node: iceoryx2::node::Node<iceoryx2::prelude::ipc::Service>,
}

impl RawCommandClient {
    pub fn open(instance: &str) -> RawCommandClient {
        use usm_shm_schema::{CommandReply, CommandRequest, InstanceName, ServiceNames};
        let instance = InstanceName::new(instance).unwrap();
        let node = usm_shm_schema::channel::create_node(&instance, "raw-client").unwrap();
        let name = ServiceNames::service_name(&instance.services().command).unwrap();
        let service = node
            .service_builder(&name)
            .request_response::<CommandRequest, CommandReply>()
            .open()
            .unwrap();
        let client = service.client_builder().create().unwrap();
        RawCommandClient {
            client,
            _service: service,
            _node: node,
        }
    }
}

//! A `usm-gateway` for the tests: on a loopback port of its own, under a
//! host name of its own, serving the instances it is told; killed on drop.
//! Paused (SIGSTOP) it is a cut link: nothing is sent or answered, and no
//! connection is closed.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;
use zenoh::Wait;

use crate::{gateway_path, unique_instance};

/// Every wait on a gateway ends: a hang fails the test instead.
pub const LIMIT: Duration = Duration::from_secs(20);

/// A free loopback port.
pub fn free_port() -> u16 {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind a free port");
    listener.local_addr().expect("local address").port()
}

pub struct Gateway {
    child: Option<Child>,
    log: PathBuf,
    pub port: u16,
    pub host: String,
    instances: Vec<String>,
    extra: Vec<String>,
    /// The network namespace it runs in (tests/src/netns.rs), and the
    /// address it listens on there.
    netns: Option<String>,
    ip: String,
    /// "tcp", or "tls" (the certificates in its config file).
    protocol: &'static str,
}

impl Gateway {
    /// Serving `instance` alone.
    pub fn start(instance: &str) -> Gateway {
        Gateway::start_with(&[instance], &[])
    }

    /// Serving `instances`, with `extra` options (`--config FILE`).
    pub fn start_with(instances: &[&str], extra: &[&str]) -> Gateway {
        Gateway::start_in(None, "127.0.0.1", instances, extra)
    }

    /// In network namespace `netns` (None: this one), listening on `ip`.
    pub fn start_in(netns: Option<&str>, ip: &str, instances: &[&str], extra: &[&str]) -> Gateway {
        Gateway::launch(netns, ip, "tcp", instances, extra)
    }

    /// On `tls/127.0.0.1:PORT`, with `extra` options (its `--config` names
    /// the certificates).
    pub fn start_tls(instances: &[&str], extra: &[&str]) -> Gateway {
        Gateway::launch(None, "127.0.0.1", "tls", instances, extra)
    }

    fn launch(
        netns: Option<&str>,
        ip: &str,
        protocol: &'static str,
        instances: &[&str],
        extra: &[&str],
    ) -> Gateway {
        let host = unique_instance("gwhost");
        let log = std::env::temp_dir().join(format!("usm-gateway-{host}.log"));
        let mut gateway = Gateway {
            child: None,
            log,
            port: free_port(),
            host,
            instances: instances.iter().map(|s| s.to_string()).collect(),
            extra: extra.iter().map(|s| s.to_string()).collect(),
            netns: netns.map(str::to_string),
            ip: ip.to_string(),
            protocol,
        };
        gateway.spawn();
        gateway
    }

    fn spawn(&mut self) {
        let mut command = match &self.netns {
            None => Command::new(gateway_path()),
            Some(netns) => crate::netns::TwoHosts::command_in(netns, &gateway_path()),
        };
        command
            .args(["--listen", &self.endpoint()])
            .args(["--host", &self.host])
            .args(&self.extra);
        for instance in &self.instances {
            command.args(["--instance", instance]);
        }
        let child = command
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(&self.log).expect("gateway log"))
            .spawn()
            .expect("spawn usm-gateway (built by cargo test --workspace)");
        self.child = Some(child);
    }

    /// `tcp/IP:PORT` (or `tls/…`), what a remote client connects to.
    pub fn endpoint(&self) -> String {
        format!("{}/{}:{}", self.protocol, self.ip, self.port)
    }

    pub fn stderr(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// Waits until its stderr says `text`.
    pub fn wait_for(&self, text: &str) {
        crate::wait_until_contains(|| self.stderr(), text, LIMIT, "usm-gateway");
    }

    /// Waits until it serves every one of its instances.
    pub fn wait_serving(&self) {
        for instance in &self.instances {
            self.wait_for(&format!("serving instance '{instance}'"));
        }
    }

    pub fn key(&self, instance: &str, topic: &str) -> String {
        format!("usm/{}/{instance}/{topic}", self.host)
    }

    /// A client session to it, as a remote host opens one.
    pub fn client(&self) -> zenoh::Session {
        let config = format!(
            r#"{{ mode: "client", connect: {{ endpoints: ["{}"] }},
                 scouting: {{ multicast: {{ enabled: false }}, gossip: {{ enabled: false }} }} }}"#,
            self.endpoint()
        );
        let config = zenoh::Config::from_json5(&config).expect("client config");
        let start = Instant::now();
        loop {
            match zenoh::open(config.clone()).wait() {
                Ok(session) => return session,
                Err(error) => assert!(
                    start.elapsed() < LIMIT,
                    "cannot reach the gateway: {error}\n{}",
                    self.stderr()
                ),
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn signal(&self, signal: Signal) {
        if let Some(child) = &self.child {
            let _ = kill(Pid::from_raw(child.id() as i32), signal);
        }
    }

    /// SIGSTOP: the link is cut without a word (no connection closes).
    pub fn pause(&self) {
        self.signal(Signal::SIGSTOP);
    }

    pub fn resume(&self) {
        self.signal(Signal::SIGCONT);
    }

    /// SIGKILL, as a crash.
    pub fn kill(&mut self) {
        if let Some(mut child) = self.child.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }

    /// Started again on the same port, host name and instances.
    pub fn restart(&mut self) {
        self.kill();
        self.spawn();
    }

    /// SIGTERM, and its exit code.
    pub fn stop(&mut self) -> Option<i32> {
        let mut child = self.child.take()?;
        let _ = kill(Pid::from_raw(child.id() as i32), Signal::SIGTERM);
        let start = Instant::now();
        loop {
            if let Some(status) = child.try_wait().expect("try_wait") {
                return status.code();
            }
            if start.elapsed() > LIMIT {
                let _ = child.kill();
                let _ = child.wait();
                panic!("usm-gateway did not stop on SIGTERM:\n{}", self.stderr());
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

impl Drop for Gateway {
    fn drop(&mut self) {
        self.kill();
        let _ = std::fs::remove_file(&self.log);
    }
}

/// A zenoh client configuration with a user and password.
pub fn credentials(tag: &str, user: &str, password: &str) -> PathBuf {
    crate::config_file(
        tag,
        &format!(
            r#"{{ transport: {{ auth: {{ usrpwd: {{ user: "{user}", password: "{password}" }} }} }} }}"#
        ),
    )
}

/// The shipped dist/gateway/gateway-secure.json5 with a users' file of the
/// test's own (alice watches, bob operates): the config file's path, and
/// the users' file's, both to remove.
pub fn secure_config() -> (PathBuf, PathBuf) {
    let users = crate::config_file("gwusers", "alice:alice-watches\nbob:bob-operates\n");
    let secure = include_str!("../../dist/gateway/gateway-secure.json5")
        .replace("/etc/usm/gateway-users.txt", &users.display().to_string());
    (crate::config_file("gwsecure", &secure), users)
}

/// Waits until the axis of `instance` is on target at `target` counts
/// (a move that goes on without its client); its last status.
pub fn wait_arrived(instance: &str, target: i64) -> serde_json::Value {
    let start = Instant::now();
    let mut status = crate::status_json(instance);
    while (status["position_counts"].as_i64().unwrap_or(0) - target).abs()
        > crate::on_target_counts()
    {
        assert!(start.elapsed() < LIMIT, "the axis never arrived: {status}");
        std::thread::sleep(Duration::from_millis(50));
        status = crate::status_json(instance);
    }
    status
}

/// `move 90deg` at 30 deg/s with `--wait`: 2500 counts, three seconds of
/// move for a link to be cut in.
pub const SLOW_MOVE: [&str; 7] = [
    "move",
    "90deg",
    "--velocity",
    "30deg/s",
    "--wait",
    "--timeout",
    "20s",
];

/// Waits until the daemon of `instance` has answered command `id`.
pub fn wait_for_command(instance: &str, id: u64) {
    let start = Instant::now();
    while crate::status_json(instance)["last_command_id"].as_u64() < Some(id) {
        assert!(
            start.elapsed() < LIMIT,
            "command {id} never reached the daemon"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `usmctl replay --verify FILE` re-executes the recording bit for bit;
/// the file is removed.
pub fn assert_reexecutes(instance: &str, file: &std::path::Path) {
    let path = file.to_str().expect("temp paths are UTF-8");
    let verified = crate::usmctl(instance, &["replay", "--verify", path]);
    let _ = std::fs::remove_file(file);
    assert!(
        verified.status.success() && crate::stdout(&verified).starts_with("reproduced:"),
        "{}{}",
        crate::stdout(&verified),
        crate::stderr(&verified)
    );
}

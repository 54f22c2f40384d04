//! Two "hosts" on one machine: two network namespaces that the test makes
//! itself, joined by a veth pair (10.77.0.1 and 10.77.0.2), so that a
//! remote client reaches a gateway over a real link that can be taken down.
//! Root and iproute2's `ip` are needed; without them [`TwoHosts::make`]
//! says why and the test skips. Deleted on drop.

use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};

static NEXT: AtomicU32 = AtomicU32::new(0);

pub struct TwoHosts {
    pub a: String,
    pub b: String,
}

/// Host A's address on the link; host B is 10.77.0.2.
pub const A_IP: &str = "10.77.0.1";

fn ip(args: &[&str]) -> Result<(), String> {
    let output = Command::new("ip")
        .args(args)
        .stdin(Stdio::null())
        .output()
        .map_err(|error| format!("cannot run ip: {error}"))?;
    if output.status.success() {
        Ok(())
    } else {
        Err(format!(
            "ip {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&output.stderr).trim()
        ))
    }
}

impl TwoHosts {
    /// The two namespaces and their link, or None (said on stderr) where
    /// this machine cannot make them.
    pub fn make(tag: &str) -> Option<TwoHosts> {
        if !nix::unistd::Uid::effective().is_root() {
            eprintln!("skipped: two network namespaces need root");
            return None;
        }
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let name = |side: &str| format!("usm-{tag}-{}-{n}-{side}", std::process::id());
        let hosts = TwoHosts {
            a: name("a"),
            b: name("b"),
        };
        let made = ip(&["netns", "add", &hosts.a])
            .and_then(|()| ip(&["netns", "add", &hosts.b]))
            .and_then(|()| {
                ip(&[
                    "link", "add", "name", "veth-a", "netns", &hosts.a, "type", "veth", "peer",
                    "name", "veth-b", "netns", &hosts.b,
                ])
            })
            .and_then(|()| {
                ip(&[
                    "-n",
                    &hosts.a,
                    "addr",
                    "add",
                    "10.77.0.1/24",
                    "dev",
                    "veth-a",
                ])
            })
            .and_then(|()| {
                ip(&[
                    "-n",
                    &hosts.b,
                    "addr",
                    "add",
                    "10.77.0.2/24",
                    "dev",
                    "veth-b",
                ])
            })
            .and_then(|()| ip(&["-n", &hosts.a, "link", "set", "lo", "up"]))
            .and_then(|()| ip(&["-n", &hosts.b, "link", "set", "lo", "up"]))
            .and_then(|()| ip(&["-n", &hosts.a, "link", "set", "veth-a", "up"]))
            .and_then(|()| ip(&["-n", &hosts.b, "link", "set", "veth-b", "up"]));
        match made {
            Ok(()) => Some(hosts),
            Err(why) => {
                eprintln!("skipped: cannot make two network namespaces here: {why}");
                None
            }
        }
    }

    /// `program` to run inside namespace `netns`.
    pub fn command_in(netns: &str, program: &Path) -> Command {
        let mut command = Command::new("ip");
        command.args(["netns", "exec", netns]).arg(program);
        command
    }

    /// Takes the link down on host B's side: packets stop, no connection
    /// is closed, as when a cable is pulled.
    pub fn cut(&self) {
        ip(&["-n", &self.b, "link", "set", "veth-b", "down"]).expect("take the link down");
    }
}

impl Drop for TwoHosts {
    fn drop(&mut self) {
        let _ = ip(&["netns", "del", &self.a]);
        let _ = ip(&["netns", "del", &self.b]);
    }
}

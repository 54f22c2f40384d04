//! `usmctl doctor [--json]`: the real-time self-check. With a daemon
//! running it shows what the daemon found for its loop thread at start-up;
//! without one it checks this host alone. Exit 1 when a line says FAIL.

use std::process::ExitCode;

use anyhow::Result;
use usm_doctor::{SysRoot, host_checks};
use usm_shm_schema::{Check, DoctorReport, InstanceName, Verdict};

use usm_client::{Axis, ConnectError, DoctorError, TransportError};

/// Where the daemon's configuration is when it runs as a service.
const SERVICE_CONFIG: &str = "/etc/usmd/usmd.toml";

/// usm-gateway.service's configuration; `USM_GATEWAY_CONFIG` names another.
const GATEWAY_CONFIG: &str = "/etc/usm/gateway.json5";

#[derive(Debug, clap::Args)]
pub struct Args {
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(instance: &InstanceName, args: Args) -> Result<ExitCode> {
    let (report, source) = match from_daemon(instance) {
        Ok((report, pid)) => (
            report,
            format!("usmd (pid {pid}) on instance '{instance}', checked when its loop started"),
        ),
        Err(DoctorError::Transport(TransportError::Connect(
            error @ (ConnectError::NoDaemon(_) | ConnectError::DaemonDied { .. }),
        ))) => (host_only(instance), error.to_string()),
        Err(error) => return Err(error.into()),
    };
    let mut report = report;
    report.checks.extend(gateway_check());
    if args.json {
        let value = serde_json::json!({
            "instance": instance.as_str(),
            "source": source,
            "verdict": report.verdict(),
            "checks": report.checks,
        });
        println!("{value}");
    } else {
        println!("{source}:");
        print!("{}", report.to_text());
    }
    Ok(match report.verdict() {
        Verdict::Fail => ExitCode::FAILURE,
        Verdict::Ok | Verdict::Warn => ExitCode::SUCCESS,
    })
}

fn from_daemon(instance: &InstanceName) -> Result<(DoctorReport, u32), DoctorError> {
    let mut axis = Axis::open_instance(instance).map_err(TransportError::from)?;
    axis.doctor()
}

/// The loop's CPU as the service's configuration pins it (`[loop] cpu`);
/// the rest of the file is the daemon's to check.
fn service_cpu() -> Option<usize> {
    #[derive(serde::Deserialize)]
    struct File {
        #[serde(rename = "loop", default)]
        loop_: LoopKeys,
    }
    #[derive(serde::Deserialize, Default)]
    struct LoopKeys {
        cpu: Option<usize>,
    }
    let text = std::fs::read_to_string(SERVICE_CONFIG).ok()?;
    toml::from_str::<File>(&text).ok()?.loop_.cpu
}

/// The host's half of the self-check, for the CPU the service would pin.
fn host_only(instance: &InstanceName) -> DoctorReport {
    let cpu = service_cpu();
    let mut checks = host_checks(&SysRoot::default(), cpu, std::process::id());
    checks.insert(
        1,
        Check {
            name: "loop thread".to_string(),
            verdict: Verdict::Warn,
            finding: format!(
                "not checked: no usmd runs on instance '{instance}' (scheduling and memory lock are checked by a running daemon)"
            ),
            advice: format!("start usmd --instance {instance}, then run usmctl doctor again"),
        },
    );
    DoctorReport { checks }
}

/// Whether this host's gateway (if it has one configured) lets other hosts
/// in without checking who they are and what they may do (docs/remote.md).
fn gateway_check() -> Option<Check> {
    let path = std::env::var_os("USM_GATEWAY_CONFIG")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| GATEWAY_CONFIG.into());
    if !path.exists() {
        return None;
    }
    let (verdict, finding, advice) = match usm_client::remote::exposure::file_openness(&path) {
        Ok(None) => (
            Verdict::Ok,
            format!("{}: localhost only, or users and roles checked", path.display()),
            String::new(),
        ),
        Ok(Some(warning)) => (
            Verdict::Warn,
            format!("{}: {warning}", path.display()),
            "start from gateway-secure.json5 (users, watch and operate roles), or listen on 127.0.0.1".to_string(),
        ),
        Err(words) => (
            Verdict::Warn,
            words,
            "fix the file: usm-gateway.service will not start with it".to_string(),
        ),
    };
    Some(Check {
        name: "gateway".to_string(),
        verdict,
        finding,
        advice,
    })
}

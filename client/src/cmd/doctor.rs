//! `usmctl doctor [--json]`: the real-time self-check. With a daemon
//! running it shows what the daemon found for its loop thread at start-up;
//! without one it checks this host alone. Exit 1 when a line says FAIL.

use std::path::Path;
use std::process::ExitCode;

use anyhow::Result;
use usm_shm_schema::{Check, DoctorReport, DoctorSample, InstanceName, Verdict};
use usmd::config::Config;
use usmd::doctor::{SysRoot, host_checks};

use crate::connection::{ConnectError, Connection, RESPONSE_TIMEOUT};

/// Where the daemon's configuration is when it runs as a service.
const SERVICE_CONFIG: &str = "/etc/usmd/usmd.toml";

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
        Err(error @ ConnectError::NoDaemon(_)) => (host_only(instance), error.to_string()),
        Err(error) => return Err(error.into()),
    };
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

fn from_daemon(instance: &InstanceName) -> Result<(DoctorReport, u32), ConnectError> {
    let connection = Connection::open(instance)?;
    let subscriber = connection.subscriber::<DoctorSample>(&instance.services().doctor, 1)?;
    let sample = connection
        .newest(&subscriber, RESPONSE_TIMEOUT)
        .map_err(|error| ConnectError::Other {
            instance: instance.to_string(),
            cause: error.to_string(),
        })?;
    let report = sample.report().ok_or_else(|| ConnectError::Other {
        instance: instance.to_string(),
        cause: "the daemon's self-check is not readable JSON".to_string(),
    })?;
    Ok((report, sample.daemon_pid))
}

/// The host's half of the self-check, for the CPU the service would pin.
fn host_only(instance: &InstanceName) -> DoctorReport {
    let cpu = Path::new(SERVICE_CONFIG)
        .exists()
        .then(|| Config::load(Path::new(SERVICE_CONFIG)).ok())
        .flatten()
        .and_then(|config| config.loop_.cpu);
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

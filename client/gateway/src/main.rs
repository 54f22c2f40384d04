//! `usm-gateway`: every usmd instance of this host on zenoh, one process
//! beside the daemons (never inside the real-time one). It finds instances
//! as they start and stop, publishes `usm/<host>/<instance>/{state,events,
//! stats,doctor,info,gateway}` and takes commands on `…/command`
//! (docs/remote.md).

mod bridge;
mod commands;
mod kept_events;
mod session;

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context as _, Result};
use clap::Parser;
use usm_client::ConnectError;
use usm_client::remote::keys;
use usm_shm_schema::InstanceName;
use zenoh::Wait;

use bridge::Bridge;

/// How often the gateway looks for instances that started.
const SCAN_EVERY: Duration = Duration::from_secs(1);

#[derive(Debug, Parser)]
#[command(
    name = "usm-gateway",
    version,
    about = "Every usmd instance of this host on zenoh: states, events, statistics, self-check and info out, commands in"
)]
struct Args {
    /// Where to listen, a zenoh endpoint (repeatable); default
    /// tcp/127.0.0.1:7447, or the config file's listen/endpoints.
    #[arg(long, value_parser = session::parse_endpoint, value_name = "ENDPOINT")]
    listen: Vec<String>,

    /// A zenoh configuration (json5): endpoints, TLS, users and passwords,
    /// access control (docs/remote.md).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,

    /// The host's name in the keys [default: the kernel's host name].
    #[arg(long, value_parser = keys::parse_host, value_name = "NAME")]
    host: Option<String>,

    /// Serve only this instance (repeatable) [default: every instance of
    /// this user, as they start and stop].
    #[arg(long = "instance", value_parser = parse_instance, value_name = "NAME")]
    instances: Vec<InstanceName>,
}

fn parse_instance(text: &str) -> Result<InstanceName, String> {
    InstanceName::new(text).map_err(|error| error.to_string())
}

fn main() -> ExitCode {
    let args = match Args::try_parse() {
        Ok(args) => args,
        Err(error) if error.use_stderr() => {
            eprintln!(
                "usm-gateway: {}",
                usm_shm_schema::cli::one_line_error(&error.render().to_string())
            );
            return ExitCode::from(2);
        }
        Err(error) => {
            let _ = error.print();
            return ExitCode::SUCCESS;
        }
    };
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Fatal);
    match run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!(
                "usm-gateway: {}",
                usm_shm_schema::cli::error_line(error.as_ref())
            );
            ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> Result<()> {
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&stop))
            .context("cannot install signal handlers")?;
    }
    let host = args.host.clone().unwrap_or_else(keys::this_host);
    let config = session::gateway_config(args.config.as_deref(), &args.listen)?;
    let endpoints = usm_client::remote::exposure::listen_endpoints(&config);
    let warning = usm_client::remote::exposure::openness_warning(&config);
    let session = zenoh::open(config).wait().map_err(|error| {
        anyhow::anyhow!(
            "cannot listen on {}: {}",
            endpoints.join(", "),
            usm_client::remote::zenoh_words(&error)
        )
    })?;
    let _host_token = session
        .liveliness()
        .declare_token(keys::host_token(&host))
        .wait()
        .map_err(|error| anyhow::anyhow!("cannot declare the gateway's token: {error}"))?;
    println!(
        "usm-gateway: host '{host}' on {}; instances as usm/{host}/<instance>/…",
        endpoints.join(", ")
    );
    std::io::stdout().flush()?;
    if let Some(warning) = warning {
        eprintln!("usm-gateway: warning: {warning}");
    }

    let mut bridges: BTreeMap<InstanceName, Bridge> = BTreeMap::new();
    // What could not be served, said once until it changes.
    let mut said: BTreeMap<InstanceName, String> = BTreeMap::new();
    let mut last_scan: Option<Instant> = None;
    while !stop.load(Ordering::Relaxed) {
        let ended: Vec<InstanceName> = bridges
            .iter()
            .filter(|(_, bridge)| bridge.ended())
            .map(|(name, _)| name.clone())
            .collect();
        for name in ended {
            if let Some(bridge) = bridges.remove(&name) {
                let summary = bridge.summary();
                let why = bridge.stop().unwrap_or_else(|| "it stopped".to_string());
                eprintln!("usm-gateway: no longer serving instance '{name}': {why} ({summary})");
            }
        }
        if last_scan.is_none_or(|scan| scan.elapsed() >= SCAN_EVERY) {
            last_scan = Some(Instant::now());
            scan(&session, &host, &args.instances, &mut bridges, &mut said);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    for (name, bridge) in std::mem::take(&mut bridges) {
        let summary = bridge.summary();
        bridge.stop();
        eprintln!("usm-gateway: stopped serving instance '{name}' ({summary})");
    }
    let _ = session.close().wait();
    Ok(())
}

/// Starts a bridge for every instance that runs and has none (of `only`,
/// when it names any).
fn scan(
    session: &zenoh::Session,
    host: &str,
    only: &[InstanceName],
    bridges: &mut BTreeMap<InstanceName, Bridge>,
    said: &mut BTreeMap<InstanceName, String>,
) {
    let candidates: BTreeSet<InstanceName> = usm_client::connection::local_instances()
        .into_iter()
        .filter(|name| only.is_empty() || only.contains(name))
        .collect();
    said.retain(|name, _| candidates.contains(name));
    for name in candidates {
        if bridges.contains_key(&name) {
            continue;
        }
        match Bridge::start(session, host, &name) {
            Ok(bridge) => {
                said.remove(&name);
                eprintln!(
                    "usm-gateway: serving instance '{}' as usm/{host}/{}/…",
                    bridge.instance(),
                    bridge.instance()
                );
                bridges.insert(name, bridge);
            }
            Err(error) => {
                // A directory without a daemon (yet, or any more) is normal.
                let quiet = error
                    .downcast_ref::<ConnectError>()
                    .is_some_and(|error| matches!(error, ConnectError::NoDaemon(_)));
                let words = usm_shm_schema::cli::error_line(error.as_ref());
                if !quiet && said.get(&name) != Some(&words) {
                    eprintln!("usm-gateway: cannot serve instance '{name}': {words}");
                    said.insert(name, words);
                }
            }
        }
    }
}

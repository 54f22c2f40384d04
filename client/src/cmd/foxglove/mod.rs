//! `usmctl foxglove [--bind ADDR] [--rate HZ] [--allow-commands]`: the live
//! view in Foxglove. A client of the instance like any other, serving the
//! Foxglove WebSocket protocol, so no viewer can slow the loop.

mod channels;
mod commands;
mod decimate;
mod feeds;

use std::io::Write;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context as _, Result};
use foxglove::websocket::Capability;
use usm_client::connection::{Connection, RESPONSE_TIMEOUT};
use usm_client::wall_clock::{WallClock, realtime_ns};
use usm_shm_schema::{InfoSample, InstanceName, StateSample};

use channels::Channels;
use commands::{Gate, Listener};
use decimate::Decimator;
use feeds::Feeds;

/// Messages a viewer may fall behind by before its oldest are dropped:
/// about a second of states.
const BACKLOG: usize = 1024;

/// Between two reads of the instance: a few ticks' worth, well inside the
/// state subscriber's buffer of a second.
const READ_INTERVAL: Duration = Duration::from_millis(2);

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Address and port to serve on; 0.0.0.0:8765 opens it to every host
    /// that reaches this one, port 0 takes a free port.
    #[arg(long, default_value = "127.0.0.1:8765", value_parser = parse_bind, value_name = "IP:PORT")]
    bind: SocketAddr,

    /// States per second to send (default: every tick, 976.6 per second).
    #[arg(long = "rate", value_parser = decimate::parse_rate_hz, allow_hyphen_values = true, value_name = "HZ")]
    rate_hz: Option<f64>,

    /// Accept setpoint, move, stop, enable, disable, reset and snapshot from
    /// viewers (refused otherwise). Anyone who reaches the port can then move
    /// the axis.
    #[arg(long)]
    allow_commands: bool,
}

fn parse_bind(text: &str) -> Result<SocketAddr, String> {
    let localhost = text
        .strip_prefix("localhost:")
        .and_then(|port| port.parse::<u16>().ok())
        .map(|port| SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), port));
    localhost.or_else(|| text.parse().ok()).ok_or_else(|| {
        format!(
            "'{text}' is not an address to serve on: use IP:PORT such as 127.0.0.1:8765 \
             (0.0.0.0:8765 for every interface, port 0 for a free one)"
        )
    })
}

pub fn run(instance: &InstanceName, args: Args) -> Result<ExitCode> {
    let stop = super::stop_flag()?;
    let mut connection = Connection::open(instance)?;
    connection.subscribe_state()?;
    let clock = wall_clock(&mut connection)?;
    let mut feeds = Feeds::open(&connection)?;
    let gate = Gate::start(instance, args.allow_commands)?;
    let context = foxglove::Context::new();
    let mut channels = Channels::create(&context)?;
    let server = context
        .websocket_server()
        .name(format!("usmd {instance}"))
        .bind(args.bind.ip().to_string(), args.bind.port())
        .message_backlog_size(BACKLOG)
        .capabilities([Capability::ClientPublish, Capability::Services])
        .supported_encodings(["json"])
        .listener(Arc::new(Listener {
            gate: Arc::clone(&gate),
        }))
        .services(gate.services())
        .start_blocking()
        .with_context(|| format!("cannot serve Foxglove on {}", args.bind))?;
    let address = SocketAddr::new(args.bind.ip(), server.port());
    let commands = if args.allow_commands {
        "accepted"
    } else {
        "off"
    };
    println!(
        "usmctl foxglove: serving instance '{instance}' on ws://{address}; commands {commands}"
    );
    std::io::stdout().flush()?;
    if !address.ip().is_loopback() {
        eprintln!(
            "usmctl foxglove: warning: ws://{address} is open to every host that reaches it{}",
            if args.allow_commands {
                ", and so are the commands"
            } else {
                ""
            }
        );
    }
    let served = serve(
        &mut connection,
        &mut feeds,
        &mut channels,
        clock,
        &stop,
        args.rate_hz,
    );
    gate.shut_down();
    close_connections(server.stop());
    served.map(|()| ExitCode::SUCCESS)
}

/// How long viewers get to be sent their close frames at the end; one that
/// does not read is dropped after it.
const CLOSE_LIMIT: Duration = Duration::from_secs(1);

fn close_connections(shutdown: foxglove::websocket::ShutdownHandle) {
    let (closed, all_closed) = std::sync::mpsc::channel();
    let closing = std::thread::Builder::new()
        .name("foxglove-close".into())
        .spawn(move || {
            shutdown.wait_blocking();
            let _ = closed.send(());
        });
    if closing.is_ok() {
        // Past the limit, returning drops the rest with the process.
        let _ = all_closed.recv_timeout(CLOSE_LIMIT);
    }
}

/// The daemon's own clock offset, from its info sample; without one, from
/// its newest state.
fn wall_clock(connection: &mut Connection) -> Result<WallClock> {
    let info = connection.subscriber::<InfoSample>(&connection.instance().services().info, 1)?;
    Ok(match connection.newest(&info, RESPONSE_TIMEOUT) {
        Ok(info) => WallClock::of_daemon(&info),
        Err(_) => WallClock::from_newest_tick(connection.latest_state()?.timestamp_ns),
    })
}

/// Passes states, events, statistics and the self-check on until stopped,
/// or until the instance stops publishing.
fn serve(
    connection: &mut Connection,
    feeds: &mut Feeds,
    channels: &mut Channels,
    clock: WallClock,
    stop: &AtomicBool,
    rate_hz: Option<f64>,
) -> Result<()> {
    let instance = connection.instance().clone();
    let mut decimator = Decimator::new(rate_hz);
    let mut samples: Vec<StateSample> = Vec::with_capacity(4096);
    let mut last_received = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        samples.clear();
        connection.drain_state_or_silence(&mut samples, &mut last_received)?;
        for sample in &samples {
            // Serialised only if a viewer is subscribed (Channels::state).
            if decimator.keep(sample.timestamp_ns) {
                channels.state(sample, clock.unix_ns(sample.timestamp_ns));
            }
        }
        feeds.forward(channels, &instance, clock, realtime_ns())?;
        std::thread::sleep(READ_INTERVAL);
    }
    Ok(())
}

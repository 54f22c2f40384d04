//! `usmctl setpoint POS [--relative] [--wait]`: move the axis.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use usm_shm_schema::cli::parse_duration;
use usm_shm_schema::{CommandKind, CommandRequest, InstanceName, Mode, Position, StateSample};

use crate::connection::{Connection, ExchangeError, POLL_INTERVAL, RESPONSE_TIMEOUT};
use crate::format;

/// Within this many counts of the setpoint counts as "there".
const TOLERANCE_COUNTS: i64 = 1;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Target with a unit: 36deg, 36°, 0.628rad, 0.1rev, 1000counts, 1000cnt.
    #[arg(value_parser = parse_position, allow_hyphen_values = true, value_name = "POS")]
    position: Position,

    /// Move by POS from the present setpoint instead of to POS.
    #[arg(long)]
    relative: bool,

    /// Block until the position has held within ±1 count of the setpoint
    /// for the hold time, then print how long it took and the final error.
    #[arg(long)]
    wait: bool,

    /// Give up waiting after this long (e.g. 10s, 500ms).
    #[arg(long, default_value = "10s", value_parser = parse_duration, value_name = "TIME")]
    timeout: Duration,

    /// How long the position must stay within ±1 count (e.g. 100ms).
    #[arg(long, default_value = "100ms", value_parser = parse_duration, value_name = "TIME")]
    hold: Duration,
}

fn parse_position(text: &str) -> Result<Position, String> {
    Position::parse(text).map_err(|error| error.to_string())
}

pub fn run(instance: &InstanceName, args: Args) -> Result<ExitCode> {
    let kind = if args.relative {
        CommandKind::SetpointRelative
    } else {
        CommandKind::SetpointAbsolute
    };
    let request = CommandRequest::new(kind, args.position.value, args.position.unit);
    let mut connection = Connection::open(instance)?;
    if args.wait {
        // Subscribe before sending, so the move's first ticks are seen.
        connection.subscribe_state()?;
    }
    connection.open_commands()?;
    let reply = connection.command(request)?;
    if !reply.is_accepted() {
        bail!(
            "setpoint {} rejected by usmd on instance '{instance}': {}",
            args.position,
            reply.reason_words()
        );
    }
    if !args.wait {
        let what = if args.relative {
            "relative move"
        } else {
            "setpoint"
        };
        println!(
            "{what} {} accepted (command {}, target {} counts)",
            args.position, reply.command_id, reply.target_counts
        );
        return Ok(ExitCode::SUCCESS);
    }
    let settled = wait_until_settled(&mut connection, reply.command_id, &args)?;
    println!(
        "reached {} counts ({:.3}°) in {:.3} s; final error {} counts",
        settled.sample.setpoint_counts,
        format::deg(settled.sample.setpoint_counts, &settled.sample),
        settled.seconds,
        settled.sample.error_counts,
    );
    Ok(ExitCode::SUCCESS)
}

struct Settled {
    /// From the tick that applied the command to the first tick of the hold.
    seconds: f64,
    sample: StateSample,
}

/// Follows the state until the position holds near the setpoint.
fn wait_until_settled(
    connection: &mut Connection,
    command_id: u64,
    args: &Args,
) -> Result<Settled> {
    let instance = connection.instance().to_string();
    let deadline = Instant::now() + args.timeout;
    let hold_ns = args.hold.as_nanos() as u64;
    let mut applied_ns: Option<u64> = None;
    let mut hold_start_ns: Option<u64> = None;
    let mut last: Option<StateSample> = None;
    let mut last_received = Instant::now();
    let mut samples = Vec::with_capacity(1024);
    loop {
        samples.clear();
        if connection.drain_state(&mut samples)? > 0 {
            last_received = Instant::now();
        }
        for sample in &samples {
            last = Some(*sample);
            if applied_ns.is_none() {
                if sample.last_command_id < command_id {
                    continue;
                }
                applied_ns = Some(sample.timestamp_ns);
            }
            if sample.mode() != Some(Mode::Enabled) {
                bail!(
                    "the axis left closed-loop control during the move: mode {}, fault: {}",
                    format::mode_name(sample),
                    format::fault_words(sample)
                );
            }
            if sample.error_counts.abs() <= TOLERANCE_COUNTS {
                let start = *hold_start_ns.get_or_insert(sample.timestamp_ns);
                if sample.timestamp_ns.saturating_sub(start) >= hold_ns {
                    let applied = applied_ns.unwrap_or(start);
                    return Ok(Settled {
                        seconds: start.saturating_sub(applied) as f64 * 1e-9,
                        sample: *sample,
                    });
                }
            } else {
                hold_start_ns = None;
            }
        }
        if last_received.elapsed() > RESPONSE_TIMEOUT {
            return Err(ExchangeError::Timeout(instance).into());
        }
        if Instant::now() >= deadline {
            let detail = match last {
                Some(s) => format!(
                    "position {} counts, setpoint {} counts, error {} counts",
                    s.position_counts, s.setpoint_counts, s.error_counts
                ),
                None => "no state received".to_string(),
            };
            bail!(
                "did not settle within ±{TOLERANCE_COUNTS} count in {:.1} s: {detail}",
                args.timeout.as_secs_f64()
            );
        }
        std::thread::sleep(POLL_INTERVAL);
    }
}

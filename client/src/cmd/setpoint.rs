//! `usmctl setpoint POS [--relative] [--wait]`: move the axis.

use std::process::ExitCode;
use std::time::Duration;

use anyhow::Result;
use usm_client::{WaitOptions, format};
use usm_shm_schema::Position;
use usm_shm_schema::cli::parse_duration;

use super::Target;

/// Within this many counts of the setpoint counts as "there".
const TOLERANCE_COUNTS: i64 = 1;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Target with a unit: 36deg, 36°, 0.628rad, 0.1rev, 1000counts, 1000cnt.
    #[arg(value_parser = usm_shm_schema::cli::parse_position, allow_hyphen_values = true, value_name = "POS")]
    position: Position,

    /// Move by POS from the present setpoint instead of to POS.
    #[arg(long)]
    relative: bool,

    /// Block until the position has held within ±1 count of the setpoint
    /// for the hold time, then print how long it took and the final error.
    #[arg(long)]
    wait: bool,

    /// Give up waiting after this long (e.g. 10s, 500ms).
    #[arg(long, default_value = "10s", value_parser = parse_duration, allow_hyphen_values = true, value_name = "TIME")]
    timeout: Duration,

    /// How long the position must stay within ±1 count (e.g. 100ms).
    #[arg(long, default_value = "100ms", value_parser = parse_duration, allow_hyphen_values = true, value_name = "TIME")]
    hold: Duration,
}

pub fn run(target: &Target, args: Args) -> Result<ExitCode> {
    let mut axis = target.axis()?;
    if args.wait {
        // Subscribe before sending, so the move's first ticks are seen.
        axis.follow_state()?;
    }
    let ticket = if args.relative {
        axis.move_by(args.position)?
    } else {
        axis.move_to(args.position)?
    };
    if !args.wait {
        let what = if args.relative {
            "relative move"
        } else {
            "setpoint"
        };
        println!(
            "{what} {} accepted (command {}, target {} counts)",
            args.position, ticket.command_id, ticket.target_counts
        );
        return Ok(ExitCode::SUCCESS);
    }
    let options = WaitOptions {
        tolerance_counts: TOLERANCE_COUNTS,
        hold: args.hold,
        timeout: args.timeout,
    };
    let settled = axis.wait_settled(ticket, &options)?;
    println!(
        "reached {} counts ({:.3}°) in {:.3} s; final error {} counts",
        settled.sample.setpoint_counts,
        format::deg(settled.sample.setpoint_counts, &settled.sample),
        settled.seconds,
        settled.sample.error_counts,
    );
    Ok(ExitCode::SUCCESS)
}

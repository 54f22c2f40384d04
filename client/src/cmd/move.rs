//! `usmctl move POS [--relative] [--velocity V] [--acceleration A] [--jerk J]
//! [--wait]`: a profiled move; the loop plans the reference, the
//! controller tracks it, and `--wait` returns once the daemon reports the
//! axis on target.

use std::process::ExitCode;
use std::time::Duration;

use anyhow::Result;
use usm_client::{MoveProfile, format};
use usm_shm_schema::cli::parse_duration;
use usm_shm_schema::{Position, Rate};

use super::Target;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Target with a unit: 36deg, 36°, 0.628rad, 0.1rev, 1000counts, 1000cnt.
    #[arg(value_parser = usm_shm_schema::cli::parse_position, allow_hyphen_values = true, value_name = "POS")]
    position: Position,

    /// Move by POS from the present target instead of to POS.
    #[arg(long)]
    relative: bool,

    /// Speed limit, e.g. 50deg/s (default: [motion] velocity_deg_per_s).
    #[arg(long, value_parser = usm_shm_schema::cli::parse_velocity, allow_hyphen_values = true, value_name = "RATE")]
    velocity: Option<Rate>,

    /// Acceleration limit, e.g. 500deg/s2 (default: [motion] acceleration_deg_per_s2).
    #[arg(long, value_parser = usm_shm_schema::cli::parse_acceleration, allow_hyphen_values = true, value_name = "RATE")]
    acceleration: Option<Rate>,

    /// Jerk limit, e.g. 20000deg/s3; an S-curve (default: [motion], whose
    /// shape may be a trapezoid).
    #[arg(long, value_parser = usm_shm_schema::cli::parse_jerk, allow_hyphen_values = true, value_name = "RATE")]
    jerk: Option<Rate>,

    /// Block until the daemon reports the axis on target, then print the
    /// move time and the final error.
    #[arg(long)]
    wait: bool,

    /// Give up waiting after this long (e.g. 10s, 500ms).
    #[arg(long, default_value = "10s", value_parser = parse_duration, allow_hyphen_values = true, value_name = "TIME")]
    timeout: Duration,
}

pub fn run(target: &Target, args: Args) -> Result<ExitCode> {
    let mut axis = target.axis()?;
    if args.wait {
        // Subscribe before sending, so the move's first ticks are seen.
        axis.follow_state()?;
    }
    let profile = MoveProfile {
        velocity: args.velocity,
        acceleration: args.acceleration,
        jerk: args.jerk,
    };
    let ticket = axis.profiled_move(args.position, args.relative, &profile)?;
    if !args.wait {
        println!(
            "move {} accepted (command {}, target {} counts)",
            args.position, ticket.command_id, ticket.target_counts
        );
        return Ok(ExitCode::SUCCESS);
    }
    let arrived = axis.wait_on_target(ticket, args.timeout)?;
    let sample = arrived.sample;
    println!(
        "on target at {} counts ({:.3}°) in {:.3} s; final error {} counts",
        sample.position_counts,
        format::deg(sample.position_counts, &sample),
        arrived.seconds,
        sample.error_counts,
    );
    Ok(ExitCode::SUCCESS)
}

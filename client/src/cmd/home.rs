//! `usmctl home [--method M] [--velocity V] [--wait]`: find the reference
//! mark and set the position from it; `--wait` returns once the axis is
//! referenced, or fails with the reason it is not.

use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Result, bail};
use usm_client::{Axis, ExchangeError, HomingMethod, WaitError, format};
use usm_shm_schema::cli::parse_duration;
use usm_shm_schema::{InstanceName, Rate};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// index, home-switch, limit-negative, limit-positive or here (default: [homing] method).
    #[arg(long, value_parser = usm_shm_schema::cli::parse_homing_method, value_name = "METHOD")]
    method: Option<HomingMethod>,

    /// Search speed, e.g. 20deg/s (default: [homing] search_velocity_deg_per_s).
    #[arg(long, value_parser = usm_shm_schema::cli::parse_velocity, allow_hyphen_values = true, value_name = "RATE")]
    velocity: Option<Rate>,

    /// Block until homing has ended; fail with its reason if it did not reference the axis.
    #[arg(long)]
    wait: bool,

    /// Give up waiting after this long (e.g. 60s).
    #[arg(long, default_value = "60s", value_parser = parse_duration, allow_hyphen_values = true, value_name = "TIME")]
    timeout: Duration,
}

pub fn run(instance: &InstanceName, args: Args) -> Result<ExitCode> {
    let mut axis = Axis::open_instance(instance)?;
    // Subscribe before sending, so the homing's first ticks are seen.
    axis.follow_state()?;
    let ticket = axis.home(args.method, args.velocity)?;
    if !args.wait {
        println!("homing accepted (command {})", ticket.command_id);
        return Ok(ExitCode::SUCCESS);
    }
    let homed = match axis.wait_homed(ticket, args.timeout) {
        Ok(homed) => homed,
        Err(WaitError::Exchange(ExchangeError::Timeout(_))) => bail!(
            "usmd on instance '{instance}' stopped answering during homing (stopped or restarted?): \
             a daemon that starts again starts unreferenced; run `usmctl home` again"
        ),
        Err(error @ WaitError::NotSettled { .. }) => {
            bail!("{error}; homing goes on in the daemon (`usmctl stop` ends it)")
        }
        Err(error) => return Err(error.into()),
    };
    let sample = homed.sample;
    let offset = sample.position_offset_counts;
    println!(
        "referenced in {:.3} s: position {} counts ({:.3}°); position = encoder count {} {}",
        homed.seconds,
        sample.position_counts,
        format::deg(sample.position_counts, &sample),
        if offset < 0 { '-' } else { '+' },
        offset.unsigned_abs(),
    );
    Ok(ExitCode::SUCCESS)
}

//! `usmctl set KEY=VALUE…`: change gains, the law, the move defaults or
//! the on-target window while the axis runs. The daemon checks every key
//! with the config file's words and applies them all between two ticks;
//! this returns once the loop has.

use std::process::ExitCode;
use std::time::Duration;

use anyhow::Result;
use usm_client::Axis;
use usm_shm_schema::InstanceName;
use usm_shm_schema::cli::parse_duration;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// kp=4 lambda=0.5 rho=0.995 phase_bias_deg=… phase_limit_deg=…
    /// law=eq3|strict dead_zone_learning=true feedforward=false
    /// velocity=80deg/s acceleration=500deg/s2 jerk=20000deg/s3
    /// shape=s-curve|trapezoid on_target_window_counts=1 on_target_settle_ms=20
    #[arg(required = true, value_name = "KEY=VALUE", allow_hyphen_values = true)]
    assignments: Vec<String>,

    /// Give up waiting for the loop to apply the change after this long.
    #[arg(long, default_value = "2s", value_parser = parse_duration, allow_hyphen_values = true, value_name = "TIME")]
    timeout: Duration,
}

pub fn run(instance: &InstanceName, args: Args) -> Result<ExitCode> {
    let mut axis = Axis::open_instance(instance)?;
    let applied = axis.set_parameters(&args.assignments.join(" "), args.timeout)?;
    println!(
        "instance {instance}: {} applied at tick {} (command {})",
        args.assignments.join(" "),
        applied.tick,
        applied.command_id
    );
    Ok(ExitCode::SUCCESS)
}

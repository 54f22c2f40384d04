//! `usmctl status [--json]`: the newest state, once.

use std::process::ExitCode;

use anyhow::Result;
use usm_shm_schema::InstanceName;

use usm_client::{Axis, format};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(instance: &InstanceName, args: Args) -> Result<ExitCode> {
    let sample = Axis::open_instance(instance)?.state()?;
    if args.json {
        println!("{}", format::to_json(instance.as_str(), &sample));
    } else {
        println!("{}", format::to_text(instance.as_str(), &sample));
    }
    Ok(ExitCode::SUCCESS)
}

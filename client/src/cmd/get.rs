//! `usmctl get [--json]`: the values in force of what `usmctl set` may
//! change, as the daemon holds them.

use std::process::ExitCode;

use anyhow::Result;
use usm_client::Axis;
use usm_shm_schema::InstanceName;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print one JSON object ({"controller": {…}, "motion": {…}}).
    #[arg(long)]
    json: bool,
}

pub fn run(instance: &InstanceName, args: Args) -> Result<ExitCode> {
    let values = Axis::open_instance(instance)?.parameters()?;
    if args.json {
        println!("{values}");
        return Ok(ExitCode::SUCCESS);
    }
    for section in ["controller", "motion"] {
        println!("[{section}]");
        if let Some(keys) = values[section].as_object() {
            for (key, value) in keys {
                println!("{key} = {value}");
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

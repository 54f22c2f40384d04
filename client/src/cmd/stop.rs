//! `usmctl stop`: slow to rest within the `[motion]` limits, then hold
//! (the drive stays on; `disable` turns it off).

use std::process::ExitCode;

use anyhow::Result;
use usm_client::Axis;
use usm_shm_schema::InstanceName;

pub fn run(instance: &InstanceName) -> Result<ExitCode> {
    Axis::open_instance(instance)?.stop()?;
    println!("instance {instance}: stopping, then holding where the axis comes to rest");
    Ok(ExitCode::SUCCESS)
}

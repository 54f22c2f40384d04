//! `usmctl enable`: drive on, holding the present position.

use std::process::ExitCode;

use anyhow::Result;
use usm_client::Axis;
use usm_shm_schema::InstanceName;

pub fn run(instance: &InstanceName) -> Result<ExitCode> {
    Axis::open_instance(instance)?.enable()?;
    println!("instance {instance}: drive enabled, holding the present position");
    Ok(ExitCode::SUCCESS)
}

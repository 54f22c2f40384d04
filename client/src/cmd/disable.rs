//! `usmctl disable`: drive off, phase 0.

use std::process::ExitCode;

use anyhow::Result;
use usm_client::Axis;
use usm_shm_schema::InstanceName;

pub fn run(instance: &InstanceName) -> Result<ExitCode> {
    Axis::open_instance(instance)?.disable()?;
    println!("instance {instance}: drive disabled");
    Ok(ExitCode::SUCCESS)
}

//! `usmctl disable`: drive off, phase 0.

use std::process::ExitCode;

use anyhow::Result;
use usm_shm_schema::{CommandRequest, InstanceName};

pub fn run(instance: &InstanceName) -> Result<ExitCode> {
    super::send(instance, CommandRequest::disable())?;
    println!("instance {instance}: drive disabled");
    Ok(ExitCode::SUCCESS)
}

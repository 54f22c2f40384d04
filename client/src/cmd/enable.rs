//! `usmctl enable`: drive on, holding the present position.

use std::process::ExitCode;

use anyhow::Result;
use usm_shm_schema::{CommandRequest, InstanceName};

pub fn run(instance: &InstanceName) -> Result<ExitCode> {
    super::send(instance, CommandRequest::enable())?;
    println!("instance {instance}: drive enabled, holding the present position");
    Ok(ExitCode::SUCCESS)
}

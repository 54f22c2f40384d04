//! `usmctl enable`: drive on, holding the present position.

use std::process::ExitCode;

use anyhow::Result;

use super::Target;

pub fn run(target: &Target) -> Result<ExitCode> {
    let instance = &target.instance;
    target.axis()?.enable()?;
    println!("instance {instance}: drive enabled, holding the present position");
    Ok(ExitCode::SUCCESS)
}

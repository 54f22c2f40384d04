//! `usmctl disable`: drive off, phase 0.

use std::process::ExitCode;

use anyhow::Result;

use super::Target;

pub fn run(target: &Target) -> Result<ExitCode> {
    let instance = &target.instance;
    target.axis()?.disable()?;
    println!("instance {instance}: drive disabled");
    Ok(ExitCode::SUCCESS)
}

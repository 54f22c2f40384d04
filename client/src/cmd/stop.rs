//! `usmctl stop`: slow to rest within the `[motion]` limits, then hold
//! (the drive stays on; `disable` turns it off).

use std::process::ExitCode;

use anyhow::Result;

use super::Target;

pub fn run(target: &Target) -> Result<ExitCode> {
    let instance = &target.instance;
    target.axis()?.stop()?;
    println!("instance {instance}: stopping, then holding where the axis comes to rest");
    Ok(ExitCode::SUCCESS)
}

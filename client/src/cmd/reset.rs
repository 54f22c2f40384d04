//! `usmctl reset`: leave a latched fault for Disabled, after saying what the
//! fault was. The drive stays off; `usmctl enable` turns it on again.

use std::process::ExitCode;

use anyhow::{Result, bail};
use usm_client::format;
use usm_shm_schema::Mode;

use super::Target;

pub fn run(target: &Target) -> Result<ExitCode> {
    let instance = &target.instance;
    let mut axis = target.axis()?;
    let sample = axis.state()?;
    if sample.mode() != Some(Mode::Fault) {
        bail!(
            "instance {instance} is not in fault (mode {}): there is nothing to reset",
            format::mode_name(&sample)
        );
    }
    println!(
        "instance {instance}: fault at position {} counts: {}",
        sample.position_counts,
        format::fault_words(&sample)
    );
    axis.reset()?;
    println!(
        "instance {instance}: fault reset; drive off (disabled), run `usmctl enable` to hold the present position"
    );
    Ok(ExitCode::SUCCESS)
}

//! `usmctl status [--json]`: the newest state, once.

use std::process::ExitCode;

use anyhow::Result;

use usm_client::format;

use super::Target;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(target: &Target, args: Args) -> Result<ExitCode> {
    let instance = &target.instance;
    let sample = target.axis()?.state()?;
    if args.json {
        println!("{}", format::to_json(instance.as_str(), &sample));
    } else {
        println!("{}", format::to_text(instance.as_str(), &sample));
    }
    Ok(ExitCode::SUCCESS)
}

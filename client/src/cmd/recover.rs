//! `usmctl recover BROKEN.mcap -o FIXED.mcap`: rewrites what an unfinished
//! recording holds into a complete file.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use usm_recording::recover;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The damaged recording.
    #[arg(value_name = "BROKEN.mcap")]
    input: PathBuf,
    /// Where to write the complete one.
    #[arg(short = 'o', long = "output", value_name = "FIXED.mcap")]
    output: PathBuf,
}

pub fn run(args: Args) -> Result<ExitCode> {
    let report = recover(&args.input, &args.output)?;
    println!(
        "{}: recovered {} state samples, {} controller snapshots, {} commands into {}; samples missing between them: {}",
        if report.was_complete {
            "the input was complete"
        } else {
            "the input was cut off"
        },
        report.state_samples,
        report.snapshots,
        report.commands,
        args.output.display(),
        report.samples_lost
    );
    Ok(ExitCode::SUCCESS)
}

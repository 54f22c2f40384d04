//! `usmctl plot FILE.mcap -o OUT.png|OUT.svg`: a figure of a recorded run.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, bail};
use usm_plot::{draw, run_figure};
use usm_recording::Recording;
use usm_shm_schema::StateSample;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The recording.
    #[arg(value_name = "FILE.mcap")]
    file: PathBuf,
    /// The figure to write: .png or .svg.
    #[arg(short = 'o', long = "output", value_name = "OUT.png|OUT.svg")]
    output: PathBuf,
}

pub fn run(args: Args) -> Result<ExitCode> {
    let recording = Recording::open(&args.file)?;
    let samples: Vec<StateSample> = recording.states.iter().map(|(_, _, s)| *s).collect();
    if samples.is_empty() {
        bail!("{} holds no state samples to plot", args.file.display());
    }
    let instance = recording.start.get("instance").cloned().unwrap_or_default();
    let title = format!(
        "{} — instance {instance}, {} ticks ({:.2} s)",
        args.file
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into_owned()),
        samples.len(),
        samples.len() as f64 * f64::from(samples[0].period_ns) * 1e-9
    );
    draw(&run_figure(&title, &samples), &args.output)?;
    println!("wrote {}", args.output.display());
    Ok(ExitCode::SUCCESS)
}

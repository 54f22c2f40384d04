//! `usmctl completions SHELL`: the shell's completion script on stdout. The
//! .deb installs the bash, zsh and fish ones from dist/completions/, which a
//! test keeps equal to what this prints.

use std::io::Write;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::CommandFactory;
pub use clap_complete::Shell;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The shell to complete for.
    #[arg(value_enum)]
    pub shell: Shell,
}

/// The completion script for `shell`, as generated from usmctl's clap definition.
pub fn script(shell: Shell) -> Vec<u8> {
    let mut command = crate::Cli::command();
    let mut script = Vec::new();
    clap_complete::generate(shell, &mut command, "usmctl", &mut script);
    script
}

pub fn run(args: &Args) -> Result<ExitCode> {
    std::io::stdout()
        .write_all(&script(args.shell))
        .context("cannot write the completion script")?;
    Ok(ExitCode::SUCCESS)
}

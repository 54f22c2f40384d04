//! The command line of `usmd`: with no subcommand it runs the daemon; the
//! subcommands run the same loop offline. Flags override the config file,
//! which overrides the built-in defaults.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use usm_shm_schema::services::{DEFAULT_INSTANCE, INSTANCE_ENV};

#[derive(Debug, Parser)]
#[command(
    name = "usmd",
    version,
    about = "Real-time position control of an ultrasonic motor with the self-tuning controller",
    long_about = "Runs the self-tuning position loop every 1.024 ms against the chosen backend \
                  (the simulated motor by default) and publishes its state over iceoryx2 under \
                  usm/<instance>/. Stop it with SIGINT or SIGTERM: the drive is switched off first. \
                  The subcommands run the same loop offline on a virtual clock.",
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,

    #[command(flatten)]
    pub run: RunArgs,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// One step on the simulated motor, offline, as fast as the CPU allows.
    Simulate(Box<crate::simulate::Args>),
    /// The paper's results, side by side with ours, and where we go past it.
    Reproduce(crate::reproduce::Args),
}

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Instance (axis) name; services live under usm/<instance>/.
    #[arg(long, env = INSTANCE_ENV, default_value = DEFAULT_INSTANCE, value_name = "NAME")]
    pub instance: String,

    /// Motor backend.
    #[arg(long, value_enum, value_name = "KIND")]
    pub backend: Option<BackendArg>,

    /// SCHED_FIFO priority of the loop thread, 1–99 [default: 80].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=99), allow_negative_numbers = true)]
    pub priority: Option<u8>,

    /// Pin the loop thread to this CPU.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub cpu: Option<usize>,

    /// Refuse to run without SCHED_FIFO and locked memory.
    #[arg(long)]
    pub require_rt: bool,

    /// TOML configuration file; every key has a default [default: /etc/usmd/usmd.toml if it exists].
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,

    /// Start with the drive disabled (usmctl enable turns it on).
    #[arg(long)]
    pub start_disabled: bool,

    /// The FPGA register block for --backend mmap: /dev/uioN, /dev/mem or a register file.
    #[arg(long, value_name = "PATH")]
    pub device: Option<PathBuf>,

    /// Physical address of the block, for --device /dev/mem (e.g. 0x43c00000).
    #[arg(long, value_name = "ADDRESS", value_parser = parse_address)]
    pub address: Option<u64>,
}

fn parse_address(text: &str) -> Result<u64, String> {
    let digits = text.strip_prefix("0x").or_else(|| text.strip_prefix("0X"));
    let parsed = match digits {
        Some(hex) => u64::from_str_radix(&hex.replace('_', ""), 16),
        None => text.parse(),
    };
    parsed.map_err(|_| {
        format!("'{text}' is not an address: use hexadecimal such as 0x43c00000, or decimal")
    })
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendArg {
    /// The simulated ultrasonic motor.
    Sim,
    /// The FPGA encoder/drive block, memory-mapped (--device).
    Mmap,
}

/// Parses the command line; a bad one gets one line on stderr and exit 2.
pub fn parse() -> Result<Cli, ExitCode> {
    Cli::try_parse().map_err(|error| {
        if error.use_stderr() {
            eprintln!(
                "usmd: {}",
                usm_shm_schema::cli::one_line_error(&error.render().to_string())
            );
            ExitCode::from(2)
        } else {
            // --help and --version.
            let _ = error.print();
            ExitCode::SUCCESS
        }
    })
}

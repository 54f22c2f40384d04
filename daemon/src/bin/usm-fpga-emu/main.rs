//! `usm-fpga-emu`: plays the FPGA encoder/drive core behind a register file,
//! so `usmd --backend mmap --device FILE` can be run and tested without a
//! board. `--status` prints what the registers say.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Parser;
use usm_control::motor::MotorParams;
use usmd::backend::fpga::RegisterMap;
use usmd::backend::fpga::emulator::{FpgaEmulator, RegisterState};

#[derive(Debug, Parser)]
#[command(
    name = "usm-fpga-emu",
    version,
    about = "Emulates the usm FPGA encoder/drive core behind a register file (docs/fpga-registers.md)"
)]
struct Cli {
    /// The register file to create (or, with --status, to read).
    #[arg(long, value_name = "PATH")]
    file: PathBuf,
    /// Print the registers of a running emulator (or a board's mapping) and exit.
    #[arg(long)]
    status: bool,
    /// With --status: one JSON object.
    #[arg(long, requires = "status")]
    json: bool,
    /// ENCODER_COUNT at start (e.g. 4294966296 to cross the 2³² wrap soon).
    #[arg(long, default_value_t = 0, value_name = "COUNT")]
    initial_count: u32,
    /// How often the core is stepped, µs.
    #[arg(long, default_value_t = 100, value_name = "US", value_parser = clap::value_parser!(u64).range(10..=10_000))]
    step_us: u64,
    /// TOML file whose [motor] section is the emulated motor.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
}

fn main() -> ExitCode {
    // Only `--status | …` prints; a stopped emulator leaves its file as is.
    usm_shm_schema::closed_pipe::end_quietly_on_closed_pipe();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(error) if error.use_stderr() => {
            eprintln!(
                "usm-fpga-emu: {}",
                usm_shm_schema::cli::one_line_error(&error.render().to_string())
            );
            return ExitCode::from(2);
        }
        Err(error) => {
            let _ = error.print();
            return ExitCode::SUCCESS;
        }
    };
    let result = if cli.status { status(&cli) } else { run(&cli) };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!(
                "usm-fpga-emu: {}",
                usm_shm_schema::cli::error_line(error.as_ref())
            );
            ExitCode::FAILURE
        }
    }
}

fn status(cli: &Cli) -> Result<()> {
    let map = RegisterMap::open(&cli.file, None)?;
    let state = RegisterState::read(&map.registers());
    if cli.json {
        println!("{}", serde_json::to_string(&state)?);
    } else {
        println!(
            "{}: version {}.{}, drive {} (requested {}), watchdog {}{} ({} µs, kick {}), encoder {}{}, phase {:.3}°, {} Hz",
            cli.file.display(),
            state.version_major,
            state.version_minor,
            if state.drive_enabled { "on" } else { "off" },
            if state.drive_enable_requested {
                "on"
            } else {
                "off"
            },
            if state.watchdog_enabled {
                "armed"
            } else {
                "disarmed"
            },
            if state.watchdog_tripped {
                ", TRIPPED"
            } else {
                ""
            },
            state.watchdog_timeout_us,
            state.watchdog_kick,
            state.encoder_count,
            if state.encoder_fault { " FAULT" } else { "" },
            state.phase_deg,
            state.drive_frequency_hz
        );
    }
    Ok(())
}

fn run(cli: &Cli) -> Result<()> {
    let motor = match &cli.config {
        Some(path) => usmd::config::Config::load(path)?.motor,
        None => MotorParams::default(),
    };
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&stop))
            .context("cannot install signal handlers")?;
    }
    let mut emulator = FpgaEmulator::create(&cli.file, motor, cli.initial_count)?;
    eprintln!(
        "emulating the FPGA core at {} (Ctrl-C to stop)",
        cli.file.display()
    );
    let step = Duration::from_micros(cli.step_us);
    let mut last = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        std::thread::sleep(step);
        let now = Instant::now();
        // A descheduled emulator catches up, but never by more than 100 ms at once.
        let dt = now.duration_since(last).min(Duration::from_millis(100));
        last = now;
        emulator.step(dt.as_secs_f64());
    }
    eprintln!("emulator stopped; {} left in place", cli.file.display());
    Ok(())
}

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
use usmd::backend::fpga::emulator::{EmulatorOptions, FpgaEmulator, RegisterState, index_at_raw};

/// The longest step the emulator takes at once. A core is never
/// descheduled; a descheduled emulator's motor pauses instead of catching
/// up, which would show the daemon an encoder jump no motor makes: the
/// default motor at full speed passes the supervisor's 200 counts a period
/// in 42 ms, and a loaded machine stalls an emulator that long (10 ms is
/// 47 counts of it).
const MAX_CATCH_UP: Duration = Duration::from_millis(10);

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
    /// TOML file whose [motor] section is the emulated motor (its index,
    /// limits and home switch in the emulator's unwrapped raw counts:
    /// --initial-count plus the travel).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// The index pulse, once per revolution: at this raw ENCODER_COUNT near
    /// the start, and every counts_per_rev from there. Overrides [motor] index_at.
    #[arg(long, value_name = "COUNT")]
    index_at: Option<u32>,
    /// Limit switches at NEG,POS (unwrapped raw counts: --initial-count plus
    /// the travel): pressed at or below NEG, at or above POS. Overrides [motor] limits.
    #[arg(long, value_name = "NEG,POS", value_parser = parse_limits, allow_hyphen_values = true)]
    limits: Option<[i64; 2]>,
    /// Home switch, pressed at or above this unwrapped raw count. Overrides
    /// [motor] home_switch.
    #[arg(long, value_name = "COUNT", allow_hyphen_values = true)]
    home_switch: Option<i64>,
    /// Contact bounce after a switch changes, ms (0 to 1000), sampled every
    /// step. Overrides [motor] bounce_ms.
    #[arg(long, value_name = "MS", value_parser = parse_bounce)]
    bounce: Option<f64>,
    /// The register map to play: 1.1 (index and switches) or 1.0 (an older
    /// core: VERSION 1.0, INDEX_* and INPUTS stay 0).
    #[arg(long, default_value = "1.1", value_name = "VERSION", value_parser = ["1.0", "1.1"])]
    register_version: String,
}

/// `NEG,POS`, NEG < POS.
fn parse_limits(text: &str) -> Result<[i64; 2], String> {
    let refuse =
        || format!("'{text}' is not accepted: use NEG,POS with NEG < POS, e.g. -5000,5000");
    let (negative, positive) = text.split_once(',').ok_or_else(refuse)?;
    let negative: i64 = negative.trim().parse().map_err(|_| refuse())?;
    let positive: i64 = positive.trim().parse().map_err(|_| refuse())?;
    if negative >= positive {
        return Err(refuse());
    }
    Ok([negative, positive])
}

/// Milliseconds, 0 to 1000.
fn parse_bounce(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(ms) if (0.0..=1000.0).contains(&ms) => Ok(ms),
        _ => Err(format!("'{text}' is not accepted: use 0 to 1000 (ms)")),
    }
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
            "{}: version {}.{}, drive {} (requested {}), watchdog {}{} ({} µs, kick {}), encoder {}{}, phase {:.3}°, {} Hz, index {} ({} pulses), limits {}/{}, home {}",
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
            state.drive_frequency_hz,
            state.index_count,
            state.index_events,
            pressed(state.limit_negative),
            pressed(state.limit_positive),
            pressed(state.home_switch)
        );
    }
    Ok(())
}

fn pressed(level: bool) -> &'static str {
    if level { "pressed" } else { "free" }
}

fn run(cli: &Cli) -> Result<()> {
    let mut motor = match &cli.config {
        Some(path) => usmd::config::Config::load(path)?.motor,
        None => MotorParams::default(),
    };
    if let Some(index_raw) = cli.index_at {
        motor.index_at = Some(index_at_raw(index_raw, cli.initial_count));
    }
    if let Some(limits) = cli.limits {
        motor.limits = Some(limits);
    }
    if let Some(home) = cli.home_switch {
        motor.home_switch = Some(home);
    }
    if let Some(bounce_ms) = cli.bounce {
        motor.bounce_ms = bounce_ms;
    }
    let options = EmulatorOptions {
        initial_count: cli.initial_count,
        version_minor: if cli.register_version == "1.0" { 0 } else { 1 },
    };
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&stop))
            .context("cannot install signal handlers")?;
    }
    let mut emulator = FpgaEmulator::create_with(&cli.file, motor, options)?;
    eprintln!(
        "emulating the FPGA core at {} (Ctrl-C to stop)",
        cli.file.display()
    );
    let step = Duration::from_micros(cli.step_us);
    let mut last = Instant::now();
    while !stop.load(Ordering::Relaxed) {
        std::thread::sleep(step);
        let now = Instant::now();
        let dt = now.duration_since(last).min(MAX_CATCH_UP);
        last = now;
        emulator.step(dt.as_secs_f64());
    }
    eprintln!("emulator stopped; {} left in place", cli.file.display());
    Ok(())
}

//! `usm-fpga-cosim`: the FPGA core's RTL (fpga/rtl), Verilated, between
//! `usmd --backend mmap` and the simulated motor.
//!
//! - It makes the register file usmd maps (the same page `usm-fpga-emu`
//!   makes, docs/fpga-registers.md), filled from the RTL's own registers.
//! - Every chunk (100 µs of core time by default) the bridge turns each
//!   register usmd changed in the file into an AXI4-Lite write on the model,
//!   runs the core's clock, reads the core's registers back with AXI4-Lite
//!   reads and stores them in the file.
//! - The motor model (usm-control's `SimulatedMotor`) is driven by the phase
//!   difference measured between the RTL's phase_a and phase_b outputs over
//!   the chunk, and its encoder count is played back into the RTL's enc_a /
//!   enc_b (and enc_z) pins as quadrature edges.
//! - The core's time follows the wall clock (real time at the reduced core
//!   clock); time it cannot catch up is dropped and reported ("slipped").
//!
//! docs/fpga-core.md, "Co-simulation with usmd".

mod regfile;
mod rtl;

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use clap::Parser;
use serde::Serialize;
use usm_control::DriveCommand;
use usm_control::motor::{MarkSensor, MotorParams, SimulatedMotor};

use regfile::*;
use rtl::{CLK_HZ, ENC_FILTER_CLKS, Rtl};

#[derive(Debug, Parser)]
#[command(
    name = "usm-fpga-cosim",
    version,
    about = "Runs the usm FPGA core's RTL (Verilator) behind a register file for usmd --backend mmap, driving the simulated motor"
)]
struct Cli {
    /// The register file to create (usmd --backend mmap --device PATH).
    #[arg(long, value_name = "PATH")]
    file: PathBuf,
    /// Core time per bridge step, µs: writes forwarded, clocks run, registers
    /// read back, the motor advanced, once per chunk.
    #[arg(long, default_value_t = 100, value_name = "US", value_parser = clap::value_parser!(u64).range(5..=10_000))]
    chunk_us: u64,
    /// TOML file whose [motor] section is the simulated motor (other sections
    /// are ignored, so usmd's config file will do).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// The index pulse at this encoder count, once per revolution. Overrides
    /// [motor] index_at.
    #[arg(long, value_name = "COUNT", allow_hyphen_values = true)]
    index_at: Option<i64>,
    /// Write the measurements (JSON) here every 100 ms and at exit.
    #[arg(long, value_name = "PATH")]
    report: Option<PathBuf>,
    /// Run at SCHED_FIFO with this priority (1-99; below usmd's 80), as an
    /// FPGA is never descheduled. Without it, or if refused, an ordinary process.
    #[arg(long, value_name = "PRIO", value_parser = clap::value_parser!(i32).range(1..=99))]
    fifo: Option<i32>,
    /// Core time that may lag the wall clock before it is dropped, ms.
    #[arg(long, default_value_t = 20, value_name = "MS", value_parser = clap::value_parser!(u64).range(1..=10_000))]
    max_lag_ms: u64,
    /// Stop after this many seconds of core time (default: until SIGINT/SIGTERM).
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(error) if error.use_stderr() => {
            let text = error.render().to_string();
            let line = text
                .lines()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("bad arguments");
            eprintln!("usm-fpga-cosim: {}", line.trim_start_matches("error: "));
            return ExitCode::from(2);
        }
        Err(error) => {
            let _ = error.print();
            return ExitCode::SUCCESS;
        }
    };
    match run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("usm-fpga-cosim: {message}");
            ExitCode::FAILURE
        }
    }
}

#[derive(Debug, Default, serde::Deserialize)]
struct ConfigFile {
    #[serde(default)]
    motor: Option<MotorParams>,
}

fn motor_params(cli: &Cli) -> Result<MotorParams, String> {
    let mut params = match &cli.config {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
            let file: ConfigFile = toml::from_str(&text).map_err(|e| {
                format!(
                    "{}: {}",
                    path.display(),
                    e.message().lines().next().unwrap_or("not valid TOML")
                )
            })?;
            file.motor.unwrap_or_default()
        }
        None => MotorParams::default(),
    };
    if let Some(at) = cli.index_at {
        params.index_at = Some(at);
    }
    // The RTL's ENCODER_COUNT starts at 0: so does the motor.
    params.initial_position_counts = 0;
    params.validate().map_err(|e| e.to_string())?;
    Ok(params)
}

/// A watchdog trip as the RTL did it.
#[derive(Debug, Clone, Copy, Serialize)]
struct Trip {
    /// The edge at which the outputs went off (drive_active fell), core
    /// clocks from the start of the co-simulation.
    clock: u64,
    /// `clock` is the trip edge (the drive was on); false: the drive was
    /// off, and `clock` is the end of the chunk in which STATUS showed it.
    exact: bool,
    /// The edge at which the last kick write took effect (BVALID).
    last_kick_clock: u64,
    clocks_after_kick: u64,
    /// WATCHDOG_TIMEOUT_US · CLK_HZ / 10⁶ + 4 (docs/fpga-core.md, "Latencies").
    expected_clocks_after_kick: u64,
    ms_after_kick: f64,
    timeout_us: u32,
    /// When the bridge saw STATUS.WATCHDOG_TRIPPED, wall clock (Unix seconds),
    /// and the core's clock then (the end of that chunk).
    seen_unix_s: f64,
    seen_clock: u64,
    /// The wall time (Unix seconds) that core clock 0 stands for when the
    /// trip was seen: core clock c is due at this + c / CLK_HZ (slips
    /// included), so a wall time maps to the core clock due then.
    core_epoch_unix_s: f64,
    /// Output edges in the chunks after the one that tripped (should stay 0).
    output_edges_since: u64,
}

#[derive(Debug, Default, Serialize)]
struct Report {
    clk_hz: u64,
    /// The build's F_MAX_HZ (the core limits DRIVE_FREQUENCY_HZ to it).
    f_max_hz: u64,
    chunk_us: u64,
    drive_frequency_hz: u32,
    /// 360° · f / CLK_HZ: one clock of A→B time, at the frequency usmd set.
    phase_resolution_deg: f64,
    fifo: bool,
    rtl_clocks: u64,
    rtl_seconds: f64,
    wall_seconds: f64,
    /// CPU time spent simulating (not sleeping).
    busy_seconds: f64,
    /// Core time simulated per second of simulating: > 1 is faster than real time.
    speed_vs_real_time: f64,
    /// busy / wall: the share of a core the co-simulation takes.
    load: f64,
    max_lag_ms: f64,
    /// Core time at which the largest lag was seen, s.
    max_lag_at_s: f64,
    /// Chunks that ended more than 1 ms behind the wall clock.
    chunks_late_1ms: u64,
    /// Core time dropped because it lagged more than --max-lag-ms.
    slipped_ms: f64,
    slips: u64,
    chunks: u64,
    axi_writes: u64,
    axi_reads: u64,
    kicks: u64,
    status: u32,
    encoder_count_register: u32,
    motor_counts: i64,
    encoder_edges: u64,
    /// phase_a, phase_a_n, phase_b, phase_b_n, drive_active now.
    outputs: [bool; 5],
    output_edges_last_chunk: u64,
    last_output_edge_clock: u64,
    last_phase_deg: Option<f64>,
    watchdog_trips: Vec<Trip>,
    unix_s: f64,
}

fn unix_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

fn write_report(path: &std::path::Path, text: &str) -> Result<(), String> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text)
        .and_then(|()| std::fs::rename(&tmp, path))
        .map_err(|e| format!("cannot write the report {}: {e}", path.display()))
}

/// Writes the reports on a thread of its own, an ordinary one (made before
/// the loop goes SCHED_FIFO): a file write can block for milliseconds on a
/// busy disk, which the core's clock must not wait for. A report that comes
/// while the last one is still being written replaces nothing: it is dropped.
struct ReportWriter {
    sender: Option<std::sync::mpsc::SyncSender<String>>,
    thread: Option<std::thread::JoinHandle<Result<(), String>>>,
}

impl ReportWriter {
    fn start(path: Option<PathBuf>) -> ReportWriter {
        let Some(path) = path else {
            return ReportWriter {
                sender: None,
                thread: None,
            };
        };
        let (sender, receiver) = std::sync::mpsc::sync_channel::<String>(1);
        let thread = std::thread::spawn(move || {
            for text in receiver {
                write_report(&path, &text)?;
            }
            Ok(())
        });
        ReportWriter {
            sender: Some(sender),
            thread: Some(thread),
        }
    }

    fn send(&self, report: &Report) {
        if let Some(sender) = &self.sender
            && let Ok(text) = serde_json::to_string_pretty(report)
        {
            let _ = sender.try_send(text + "\n");
        }
    }

    /// Writes `report` as the last one and waits until it is written.
    fn finish(mut self, report: &Report) -> Result<(), String> {
        if let Some(sender) = self.sender.take() {
            let text = serde_json::to_string_pretty(report).map_err(|e| e.to_string())?;
            sender
                .send(text + "\n")
                .map_err(|_| "the report writer stopped".to_string())?;
        }
        match self.thread.take() {
            Some(thread) => thread
                .join()
                .map_err(|_| "the report writer panicked".to_string())?,
            None => Ok(()),
        }
    }
}

fn set_fifo(priority: i32) -> Result<(), String> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: plain syscall on this thread with a valid parameter block.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } != 0 {
        return Err(std::io::Error::last_os_error().to_string());
    }
    Ok(())
}

/// The bridge between the file and the RTL: what it last wrote to the core
/// for each register usmd writes.
struct Bridge {
    last: [u32; WRITABLE.len()],
    last_kick_clock: u64,
    timeout_us: u32,
    frequency_hz: u32,
    axi_writes: u64,
    axi_reads: u64,
    kicks: u64,
}

impl Bridge {
    /// Forwards every register usmd changed since the last call, as one AXI
    /// write each, in usmd's order. A usmd write of the value already there
    /// is not seen (as on the emulator); usmd's kick changes every tick.
    fn forward_writes(&mut self, file: &RegisterFile, rtl: &mut Rtl) -> Result<(), String> {
        for (i, &offset) in WRITABLE.iter().enumerate() {
            let value = file.load(offset);
            if value == self.last[i] {
                continue;
            }
            let done = rtl.write(offset, value)?;
            self.axi_writes += 1;
            let previous = self.last[i];
            self.last[i] = value;
            if offset == CONTROL
                && value & CONTROL_WATCHDOG_ENABLE != 0
                && previous & CONTROL_WATCHDOG_ENABLE == 0
            {
                // Arming restarts the watchdog's count, like a kick.
                self.last_kick_clock = done;
            }
            match offset {
                WATCHDOG_KICK => {
                    self.kicks += 1;
                    self.last_kick_clock = done;
                }
                WATCHDOG_TIMEOUT_US => self.timeout_us = value,
                DRIVE_FREQUENCY_HZ => self.frequency_hz = value,
                CONTROL if value & CONTROL_FAULT_CLEAR != 0 => {
                    // The core acts on the bit and never stores it; the file
                    // must drop it too, or the next FAULT_CLEAR would not be
                    // a change. Only if usmd has not written since.
                    let cleared = value & !CONTROL_FAULT_CLEAR;
                    file.replace(CONTROL, value, cleared);
                    self.last[i] = cleared;
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// Reads the core's registers and stores them in the file.
    fn refresh_reads(&mut self, file: &RegisterFile, rtl: &mut Rtl) -> Result<u32, String> {
        let mut values = [0u32; READ_ORDER.len()];
        for (value, &offset) in values.iter_mut().zip(READ_ORDER.iter()) {
            *value = rtl.read(offset)?;
            self.axi_reads += 1;
        }
        for &offset in STORE_ORDER.iter() {
            let at = READ_ORDER
                .iter()
                .position(|&o| o == offset)
                .ok_or("register order tables disagree")?;
            file.store(offset, values[at]);
        }
        Ok(values[0])
    }
}

fn run(cli: &Cli) -> Result<(), String> {
    let params = motor_params(cli)?;
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, Arc::clone(&stop))
            .map_err(|e| format!("cannot install signal handlers: {e}"))?;
    }
    let writer = ReportWriter::start(cli.report.clone());
    let fifo = match cli.fifo {
        Some(priority) => match set_fifo(priority) {
            Ok(()) => true,
            Err(cause) => {
                eprintln!(
                    "usm-fpga-cosim: SCHED_FIFO {priority} refused ({cause}); running as an ordinary process"
                );
                false
            }
        },
        None => false,
    };
    let mut motor = SimulatedMotor::new(params).map_err(|e| e.to_string())?;
    let mut marks = MarkSensor::new(motor.params(), motor.rotor_counts());
    let mut rtl = Rtl::new(ENC_FILTER_CLKS as u32)?;
    rtl.set_index(params.index_at, i64::from(params.counts_per_rev));

    // The file starts as the core's registers after reset, read over AXI.
    let file = RegisterFile::create(&cli.file)?;
    let id = rtl.read(ID)?;
    let version = rtl.read(VERSION)?;
    if id != ID_VALUE {
        return Err(format!("the RTL's ID reads {id:#010x}, not \"USM1\""));
    }
    let mut bridge = Bridge {
        last: [0; WRITABLE.len()],
        last_kick_clock: 0,
        timeout_us: 0,
        frequency_hz: 0,
        axi_writes: 0,
        axi_reads: 2,
        kicks: 0,
    };
    for (i, &offset) in WRITABLE.iter().enumerate() {
        let value = rtl.read(offset)?;
        bridge.axi_reads += 1;
        bridge.last[i] = value;
        file.store(offset, value);
        match offset {
            WATCHDOG_TIMEOUT_US => bridge.timeout_us = value,
            DRIVE_FREQUENCY_HZ => bridge.frequency_hz = value,
            _ => {}
        }
    }
    let mut status = bridge.refresh_reads(&file, &mut rtl)?;
    file.store(VERSION, version);
    // ID last: a reader that sees it sees a complete block.
    file.store(ID, id);
    eprintln!(
        "co-simulating usm_core {}.{} (Verilator, CLK_HZ {} MHz, chunk {} µs{}) at {} (Ctrl-C to stop)",
        version >> 16,
        version & 0xFFFF,
        CLK_HZ / 1_000_000,
        cli.chunk_us,
        if fifo { ", SCHED_FIFO" } else { "" },
        file.path().display()
    );

    let chunk_clocks = (cli.chunk_us * CLK_HZ / 1_000_000).max(1);
    let max_lag = Duration::from_millis(cli.max_lag_ms);
    let mut report = Report {
        clk_hz: CLK_HZ,
        f_max_hz: rtl::F_MAX_HZ,
        chunk_us: cli.chunk_us,
        fifo,
        ..Report::default()
    };
    let start = Instant::now();
    let start_unix = unix_now();
    let clock0 = rtl.take().clock;
    // Wall time that core time has been shifted by (slips).
    let mut slipped = Duration::ZERO;
    let mut busy = Duration::ZERO;
    let mut last_report = Instant::now();
    let mut trip_pending = false;
    let mut last_stats = rtl.take();
    while !stop.load(Ordering::Relaxed) {
        let began = Instant::now();
        let chunk_start = last_stats.clock;
        bridge.forward_writes(&file, &mut rtl)?;
        // The chunk ends with the reads (3 clocks each): run up to them.
        let used = rtl.clock() - chunk_start + 3 * READ_ORDER.len() as u64;
        rtl.run(chunk_clocks.saturating_sub(used));
        let new_status = bridge.refresh_reads(&file, &mut rtl)?;
        let stats = rtl.take();
        let dt = (stats.clock - chunk_start) as f64 / CLK_HZ as f64;
        // The motor sees the chunk's mean phase: the stator's resonance
        // averages the drive over many periods, and one period's A→B time is
        // quantised to one core clock.
        let drive = if stats.b_rises > 0 {
            let phase = stats.phase_sum_deg / stats.b_rises as f64;
            report.last_phase_deg = Some(phase);
            DriveCommand {
                enabled: true,
                phase_deg: phase,
            }
        } else {
            report.last_phase_deg = None;
            DriveCommand::OFF
        };
        motor.advance(dt, drive);
        rtl.set_encoder_target(motor.encoder_counts());
        let inputs = marks.sense(motor.rotor_counts(), dt);
        rtl.set_pins(
            u32::from(inputs.switches.limit_negative)
                | u32::from(inputs.switches.limit_positive) << 1
                | u32::from(inputs.switches.home) << 2,
        );

        if trip_pending && let Some(trip) = report.watchdog_trips.last_mut() {
            trip.output_edges_since += stats.output_edges;
        }
        if new_status & STATUS_WATCHDOG_TRIPPED != 0 && status & STATUS_WATCHDOG_TRIPPED == 0 {
            // The edge drive_active fell on is the trip edge when the drive
            // was on; with the drive off only the chunk's end bounds it.
            let exact = stats.drive_active_fell_clock > bridge.last_kick_clock;
            let clock = if exact {
                stats.drive_active_fell_clock
            } else {
                stats.clock
            };
            let after = clock.saturating_sub(bridge.last_kick_clock);
            let trip = Trip {
                clock: clock.saturating_sub(clock0),
                exact,
                last_kick_clock: bridge.last_kick_clock.saturating_sub(clock0),
                clocks_after_kick: after,
                expected_clocks_after_kick: u64::from(bridge.timeout_us) * CLK_HZ / 1_000_000 + 4,
                ms_after_kick: after as f64 * 1e3 / CLK_HZ as f64,
                timeout_us: bridge.timeout_us,
                seen_unix_s: unix_now(),
                seen_clock: stats.clock.saturating_sub(clock0),
                core_epoch_unix_s: start_unix + slipped.as_secs_f64(),
                output_edges_since: 0,
            };
            eprintln!(
                "usm-fpga-cosim: watchdog tripped at core clock {}: {} clocks ({:.3} ms) after the last kick write (timeout {} µs: {} expected); outputs {}",
                trip.clock,
                trip.clocks_after_kick,
                trip.ms_after_kick,
                trip.timeout_us,
                trip.expected_clocks_after_kick,
                if stats.outputs & 0x1F == 0 {
                    "off"
                } else {
                    "STILL ON"
                }
            );
            report.watchdog_trips.push(trip);
            trip_pending = true;
        }
        if new_status & STATUS_WATCHDOG_TRIPPED == 0 {
            trip_pending = false;
        }
        if new_status & (STATUS_ENCODER_FAULT | STATUS_DRIVE_FAULT) != 0
            && status & (STATUS_ENCODER_FAULT | STATUS_DRIVE_FAULT) == 0
        {
            eprintln!("usm-fpga-cosim: the core latched STATUS {new_status:#x}");
        }
        status = new_status;
        busy += began.elapsed();
        report.chunks += 1;

        // Pace core time to the wall clock.
        let core_time = Duration::from_secs_f64((stats.clock - clock0) as f64 / CLK_HZ as f64);
        let wall = start.elapsed();
        let core_at = core_time + slipped;
        if core_at > wall {
            std::thread::sleep(core_at - wall);
        } else {
            let lag = wall - core_at;
            if lag.as_secs_f64() * 1e3 > report.max_lag_ms {
                report.max_lag_ms = lag.as_secs_f64() * 1e3;
                report.max_lag_at_s = core_time.as_secs_f64();
            }
            if lag > Duration::from_millis(1) {
                report.chunks_late_1ms += 1;
            }
            if lag > max_lag {
                slipped += lag;
                report.slips += 1;
            }
        }

        let finished = cli
            .duration
            .is_some_and(|limit| core_time.as_secs_f64() >= limit);
        if last_report.elapsed() >= Duration::from_millis(100) || finished {
            last_report = Instant::now();
            fill_report(
                &mut report,
                &stats,
                &bridge,
                &motor,
                status,
                clock0,
                start,
                busy,
                slipped,
                &file,
            );
            writer.send(&report);
        }
        last_stats = stats;
        if finished {
            break;
        }
    }
    fill_report(
        &mut report,
        &last_stats,
        &bridge,
        &motor,
        status,
        clock0,
        start,
        busy,
        slipped,
        &file,
    );
    writer.finish(&report)?;
    eprintln!(
        "co-simulation stopped after {:.1} s of core time: {:.2}× real time while running, {:.0} % of a core, max lag {:.2} ms, {} slips; {} left in place",
        report.rtl_seconds,
        report.speed_vs_real_time,
        report.load * 100.0,
        report.max_lag_ms,
        report.slips,
        file.path().display()
    );
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn fill_report(
    report: &mut Report,
    stats: &rtl::Stats,
    bridge: &Bridge,
    motor: &SimulatedMotor,
    status: u32,
    clock0: u64,
    start: Instant,
    busy: Duration,
    slipped: Duration,
    file: &RegisterFile,
) {
    report.rtl_clocks = stats.clock - clock0;
    report.rtl_seconds = report.rtl_clocks as f64 / CLK_HZ as f64;
    report.wall_seconds = start.elapsed().as_secs_f64();
    report.busy_seconds = busy.as_secs_f64();
    report.speed_vs_real_time = if busy.is_zero() {
        0.0
    } else {
        report.rtl_seconds / report.busy_seconds
    };
    report.load = report.busy_seconds / report.wall_seconds.max(1e-9);
    report.slipped_ms = slipped.as_secs_f64() * 1e3;
    report.drive_frequency_hz = bridge.frequency_hz;
    report.phase_resolution_deg = 360.0 * f64::from(bridge.frequency_hz) / CLK_HZ as f64;
    report.axi_writes = bridge.axi_writes;
    report.axi_reads = bridge.axi_reads;
    report.kicks = bridge.kicks;
    report.status = status;
    report.encoder_count_register = file.load(ENCODER_COUNT);
    report.motor_counts = motor.rotor_counts();
    report.encoder_edges = stats.encoder_edges;
    report.outputs = std::array::from_fn(|bit| stats.outputs & (1 << bit) != 0);
    report.output_edges_last_chunk = stats.output_edges;
    report.last_output_edge_clock = stats.last_output_edge_clock.saturating_sub(clock0);
    report.unix_s = unix_now();
}

//! `usmd simulate`: one step on the simulated motor, on the virtual clock;
//! or, with `--move` or `--track`, a profiled move or a wave (`motion.rs`).

mod motion;

use std::io::Write;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, Result};
use serde_json::json;
use usm_control::SelfTuningController;
use usm_recording::{RecordingSink, RecordingStart, RecordingWriter};
use usm_shm_schema::{Position, Rate, StateSample};
use usmd::config::{Config, DEFAULT_PERIOD_NS};
use usmd::offline::{SETTLE_BAND_COUNTS, run_step, run_step_into};

use crate::flags::{ControllerFlags, PlantFlags, describe, resolve};

#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Where the motor starts (held there by the loop), with a unit.
    #[arg(long, default_value = "0.72deg", value_parser = usm_shm_schema::cli::parse_position, allow_hyphen_values = true, value_name = "POS")]
    pub from: Position,
    /// Step (or move) target, with a unit.
    #[arg(long, default_value = "36deg", value_parser = usm_shm_schema::cli::parse_position, allow_hyphen_values = true, value_name = "POS")]
    pub to: Position,
    /// Length of the run (the command is applied at the second tick)
    /// [default: 1.5 s; a move: its profile and 0.5 s]; with --track, how
    /// long the wave runs [default: 5 s].
    #[arg(long, value_parser = usm_shm_schema::cli::parse_duration, allow_hyphen_values = true, value_name = "TIME")]
    pub duration: Option<Duration>,
    /// A profiled move from --from to --to within the [motion] limits or
    /// the ones given, instead of the paper's step.
    #[arg(long = "move", conflicts_with = "track")]
    pub profiled_move: bool,
    /// Speed limit of the move, e.g. 50deg/s.
    #[arg(long, requires = "profiled_move", value_parser = usm_shm_schema::cli::parse_velocity, allow_hyphen_values = true, value_name = "RATE")]
    pub velocity: Option<Rate>,
    /// Acceleration limit of the move, e.g. 500deg/s2.
    #[arg(long, requires = "profiled_move", value_parser = usm_shm_schema::cli::parse_acceleration, allow_hyphen_values = true, value_name = "RATE")]
    pub acceleration: Option<Rate>,
    /// Jerk limit of the move, e.g. 20000deg/s3 (an S-curve).
    #[arg(long, requires = "profiled_move", value_parser = usm_shm_schema::cli::parse_jerk, allow_hyphen_values = true, value_name = "RATE")]
    pub jerk: Option<Rate>,
    /// Follow a wave about --from instead of a step.
    #[arg(long, value_enum, value_name = "SHAPE")]
    pub track: Option<motion::ShapeArg>,
    /// The wave's amplitude, with a unit.
    #[arg(long, requires = "track", default_value = "10deg", value_parser = usm_shm_schema::cli::parse_position, allow_hyphen_values = true, value_name = "POS")]
    pub amplitude: Position,
    /// The wave's frequency, e.g. 1hz.
    #[arg(long, requires = "track", default_value = "1Hz", value_parser = usm_shm_schema::cli::parse_frequency, value_name = "FREQ")]
    pub frequency: f64,
    #[command(flatten)]
    pub controller: ControllerFlags,
    #[command(flatten)]
    pub plant: PlantFlags,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write every tick to this CSV file.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Record the run to this MCAP file (the format of `usmctl record`).
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
}

pub fn run(args: Args) -> Result<()> {
    if args.profiled_move || args.track.is_some() {
        return motion::run(&args);
    }
    let (motor, config) = resolve(&args.plant, &args.controller)?;
    let from = args.from.to_counts(motor.counts_per_rev)?;
    let to = args.to.to_counts(motor.counts_per_rev)?;
    let period_ns = DEFAULT_PERIOD_NS as u32;
    let duration = args.duration.unwrap_or(Duration::from_millis(1500));
    let ticks = (duration.as_nanos() / u128::from(period_ns)).max(2) as u64;
    let controller = SelfTuningController::new(config)?;
    let keep = args.csv.is_some();
    let (run, recorded) = match &args.record {
        Some(path) => {
            let start = RecordingStart::simulation(
                Config {
                    motor,
                    controller: config,
                    ..Config::default()
                }
                .to_json(),
            );
            let sink = RecordingSink::new(RecordingWriter::create(path, &start)?);
            let (run, sink) =
                run_step_into(motor, controller, period_ns, (from, to), ticks, keep, sink)?;
            (run, Some(sink.finish()?))
        }
        None => (
            run_step(motor, controller, period_ns, from, to, ticks, keep)?,
            None,
        ),
    };
    if let Some(path) = &args.csv {
        write_csv(path, &run.samples)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    let m = run.metrics;
    if let (Some(path), Some(end)) = (&args.record, recorded)
        && !args.json
    {
        println!(
            "recorded {} ticks and {} snapshots to {}",
            end.state_samples,
            end.snapshots,
            path.display()
        );
    }
    if args.json {
        let value = json!({
            "response_time_s": m.response_time_s,
            "rise_time_s": m.rise_time_s,
            "overshoot_counts": m.overshoot_counts,
            "final_error_counts": m.final_error_counts,
            "final_position_counts": m.final_position_counts,
            "from_counts": m.from_counts,
            "to_counts": m.to_counts,
            "ticks": m.ticks,
            "period_s": f64::from(period_ns) * 1e-9,
            "settle_band_counts": SETTLE_BAND_COUNTS,
            "controller": describe(&config),
            "plant": motor,
        });
        println!("{value}");
        return Ok(());
    }
    let seconds = |value: Option<f64>| value.map_or("never".to_string(), |s| format!("{s:.4} s"));
    println!(
        "step {from} → {to} counts, {} ticks ({:.3} s), {}",
        m.ticks,
        m.ticks as f64 * f64::from(period_ns) * 1e-9,
        describe(&config)
    );
    println!(
        "response time {} (within ±{SETTLE_BAND_COUNTS} count from then to the end)   rise time 10→90 % {}",
        seconds(m.response_time_s),
        seconds(m.rise_time_s)
    );
    println!(
        "overshoot {} counts   final error {} counts (final position {})",
        m.overshoot_counts, m.final_error_counts, m.final_position_counts
    );
    Ok(())
}

/// Every tick as CSV (also the runs of `--move` and `--track`).
pub(crate) fn write_csv(path: &PathBuf, samples: &[StateSample]) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    let theta_len = samples.first().map_or(0, |s| s.theta().len());
    let theta_header: Vec<String> = (0..theta_len).map(|i| format!("theta{i}")).collect();
    writeln!(
        out,
        "tick,time_s,setpoint_counts,position_counts,error_counts,reference_counts,reference_velocity_counts_per_s,motion,on_target,u0,phase_deg,{},p_trace,innovation,dead_zone_estimate_deg",
        theta_header.join(",")
    )?;
    for s in samples {
        let theta: Vec<String> = s.theta().iter().map(|v| v.to_string()).collect();
        writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            s.tick,
            s.timestamp_ns as f64 * 1e-9,
            s.setpoint_counts,
            s.position_counts,
            s.error_counts,
            s.reference_counts,
            s.reference_velocity_counts_per_s,
            s.motion,
            s.on_target,
            s.u0,
            s.phase_deg,
            theta.join(","),
            s.p_trace,
            s.innovation,
            s.dead_zone_estimate_deg
        )?;
    }
    out.flush()
}

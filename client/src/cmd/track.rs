//! `usmctl track sine|triangle --amplitude A --frequency F [--offset POS]
//! [--cycles N | --duration T] [--wait]`: the loop's wave generator. The
//! reference moves to the wave's lowest point within the `[motion]`
//! defaults, follows the wave, and comes to rest at its end (or at
//! `usmctl stop`); `--wait` prints how well it was followed.
//!
//! `usmctl track file POINTS.csv [--wait]`: a streamed trajectory, lines
//! of `TIME,POSITION` (seconds, a position with a unit) that the loop
//! interpolates; if the points stop coming it holds the last one.

use std::process::ExitCode;
use std::time::Duration;

use anyhow::{Result, bail};
use usm_client::{Axis, Wave, WaveformCode};
use usm_shm_schema::cli::{parse_duration, parse_frequency};
use usm_shm_schema::{InstanceName, Position};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Shape {
    Sine,
    Triangle,
    /// A streamed trajectory from a CSV file of TIME,POSITION lines.
    File,
}

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The wave's shape, or `file` for a streamed trajectory.
    #[arg(value_enum)]
    shape: Shape,

    /// With `file`: the points, TIME,POSITION per line (0.010,1.5deg).
    #[arg(required_if_eq("shape", "file"), value_name = "POINTS.csv")]
    points: Option<std::path::PathBuf>,

    /// Half the peak-to-peak swing, with a unit: 10deg, 0.1rev, 200counts.
    #[arg(long, value_parser = usm_shm_schema::cli::parse_position, allow_hyphen_values = true, value_name = "POS",
          required_if_eq_any([("shape", "sine"), ("shape", "triangle")]))]
    amplitude: Option<Position>,

    /// Frequency, e.g. 1Hz or 0.5hz (0.01 to 50 Hz).
    #[arg(long, value_parser = parse_frequency, allow_hyphen_values = true, value_name = "FREQ",
          required_if_eq_any([("shape", "sine"), ("shape", "triangle")]))]
    frequency: Option<f64>,

    /// The wave's centre (default: the present target).
    #[arg(long, value_parser = usm_shm_schema::cli::parse_position, allow_hyphen_values = true, value_name = "POS")]
    offset: Option<Position>,

    /// Run this many whole cycles, ending at the wave's lowest point.
    #[arg(
        long,
        conflicts_with = "duration",
        allow_negative_numbers = true,
        value_name = "N"
    )]
    cycles: Option<u32>,

    /// Run this long (default: until `usmctl stop`).
    #[arg(long, value_parser = parse_duration, allow_hyphen_values = true, value_name = "TIME")]
    duration: Option<Duration>,

    /// Block until the wave is over and print the tracking error (needs
    /// --cycles or --duration).
    #[arg(long)]
    wait: bool,

    /// Give up waiting this long after the wave should have ended.
    #[arg(long, default_value = "10s", value_parser = parse_duration, allow_hyphen_values = true, value_name = "TIME")]
    timeout: Duration,
}

/// A wave on the reference this much less than its length was ended by
/// something else, seconds.
const CUT_SHORT_S: f64 = 0.02;

pub fn run(instance: &InstanceName, args: Args) -> Result<ExitCode> {
    let (Some(amplitude), Some(frequency)) = (args.amplitude, args.frequency) else {
        return stream(instance, &args);
    };
    let duration_s = match (args.cycles, args.duration) {
        (Some(0), _) => bail!("--cycles 0 is not accepted: give at least 1 cycle"),
        (Some(cycles), _) => Some(f64::from(cycles) / frequency),
        (None, Some(duration)) if duration.is_zero() => {
            bail!(
                "--duration 0s is not accepted: give a time above 0, or leave it out to run until stopped"
            )
        }
        (None, Some(duration)) => Some(duration.as_secs_f64()),
        (None, None) => None,
    };
    if !args.wait {
        return send(instance, &args, (amplitude, frequency), duration_s);
    }
    let Some(wave_s) = duration_s else {
        bail!("--wait needs --cycles or --duration: a wave without an end runs until `usmctl stop`")
    };
    let wave = wave_of(&args, (amplitude, frequency), Some(wave_s));
    let mut axis = Axis::open_instance(instance)?;
    // Subscribe before sending, so the wave's first ticks are seen.
    axis.follow_state()?;
    let ticket = axis.track(&wave)?;
    let timeout = args.timeout + Duration::from_secs_f64(wave_s);
    let (done, tracking) = axis.wait_wave_done(ticket, frequency, timeout)?;
    let sample = done.sample;
    let on_wave_s = tracking.seconds_on_wave();
    if on_wave_s + CUT_SHORT_S < wave_s {
        bail!(
            "the wave was ended at {on_wave_s:.3} s of its {wave_s:.3} s (a stop, or another command); at rest at {} counts",
            sample.position_counts
        );
    }
    match tracking.rms_counts() {
        Some(rms) => println!(
            "wave over in {:.3} s, at rest at {} counts; tracking error rms {rms:.2} counts, max {:.2} counts over {} ticks (from the second period on)",
            done.seconds,
            sample.position_counts,
            tracking.max_counts(),
            tracking.counted_ticks(),
        ),
        None => println!(
            "wave over in {:.3} s, at rest at {} counts; it was shorter than a period, so no tracking error is counted",
            done.seconds, sample.position_counts,
        ),
    }
    Ok(ExitCode::SUCCESS)
}

fn wave_of(args: &Args, (amplitude, frequency): (Position, f64), duration_s: Option<f64>) -> Wave {
    Wave {
        shape: match args.shape {
            Shape::Triangle => WaveformCode::Triangle,
            _ => WaveformCode::Sine,
        },
        amplitude,
        frequency_hz: frequency,
        offset: args.offset,
        duration_s,
    }
}

fn send(
    instance: &InstanceName,
    args: &Args,
    wave: (Position, f64),
    duration_s: Option<f64>,
) -> Result<ExitCode> {
    let ticket = Axis::open_instance(instance)?.track(&wave_of(args, wave, duration_s))?;
    let how_long = match duration_s {
        Some(seconds) => format!("for {seconds:.3} s"),
        None => "until `usmctl stop`".to_string(),
    };
    println!(
        "track {} {} at {} Hz accepted (command {}, centre {} counts), {how_long}",
        if args.shape == Shape::Triangle {
            "triangle"
        } else {
            "sine"
        },
        wave.0,
        wave.1,
        ticket.command_id,
        ticket.target_counts
    );
    Ok(ExitCode::SUCCESS)
}

/// `track file POINTS.csv`: streams the points, and with `--wait` follows
/// the stream to its end.
fn stream(instance: &InstanceName, args: &Args) -> Result<ExitCode> {
    let Some(path) = &args.points else {
        bail!("track file needs the points: usmctl track file POINTS.csv");
    };
    if args.offset.is_some() || args.cycles.is_some() || args.duration.is_some() {
        bail!(
            "--offset, --cycles and --duration are for waves; a file's points give the trajectory"
        );
    }
    let text = std::fs::read_to_string(path)
        .map_err(|error| anyhow::anyhow!("cannot read {}: {error}", path.display()))?;
    let points = usm_client::parse_points(&text)
        .map_err(|error| anyhow::anyhow!("{}: {error}", path.display()))?;
    let length_s = points.last().map_or(0.0, |p| p.time_s);
    let mut axis = Axis::open_instance(instance)?;
    let report = axis.stream_trajectory(&points, args.wait, args.timeout)?;
    if !args.wait {
        println!(
            "streamed {} points ({length_s:.3} s) from {}",
            report.points_sent,
            path.display()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let error = match report.rms_counts {
        Some(rms) => format!(
            "tracking error rms {rms:.2} counts, max {:.2} counts",
            report.max_counts
        ),
        None => "no tick was counted on the stream".to_string(),
    };
    if report.ran_dry {
        println!(
            "the stream ran dry: holding its last point at {} counts after {} of {} points; {error}",
            report.final_position_counts,
            report.points_sent,
            points.len()
        );
        return Ok(ExitCode::FAILURE);
    }
    if report.cut_short {
        bail!(
            "the stream was ended at {:.3} s of its {length_s:.3} s (a stop, or another command), after {} of {} points; at rest at {} counts; {error}",
            report.ended_at_s.unwrap_or(0.0),
            report.points_sent,
            points.len(),
            report.final_position_counts
        );
    }
    println!(
        "stream over: {} points ({length_s:.3} s), at rest at {} counts; {error}",
        report.points_sent, report.final_position_counts
    );
    Ok(ExitCode::SUCCESS)
}

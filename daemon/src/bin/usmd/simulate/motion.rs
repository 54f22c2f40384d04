//! `usmd simulate --move` and `--track`: a profiled move or a wave on the
//! simulated motor, on the virtual clock. The request goes through the
//! daemon's own validation (`CommandRules`), so its limits and its words
//! are the daemon's.

use std::time::Duration;

use anyhow::{Result, bail};
use serde_json::json;
use usm_control::SelfTuningController;
use usm_recording::{RecordingSink, RecordingStart, RecordingWriter};
use usm_shm_schema::{CommandKind, CommandRequest, Mode, WaveformCode};
use usmd::commands::CommandRules;
use usmd::config::DEFAULT_PERIOD_NS;
use usmd::loop_body::LoopCommand;
use usmd::offline::{MoveRun, SPEED_WINDOW_S, TrackRun, run_move_into, run_track_into};

use super::{Args, write_csv};
use crate::flags::{describe, resolve_config};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ShapeArg {
    Sine,
    Triangle,
}

pub fn run(args: &Args) -> Result<()> {
    let config = resolve_config(&args.plant, &args.controller)?;
    let (motor, controller_config) = (config.motor, config.controller);
    let from = args.from.to_counts(motor.counts_per_rev)?;
    let motor = usm_control::motor::MotorParams {
        initial_position_counts: from,
        ..motor
    };
    let rules = CommandRules::new(motor.counts_per_rev, &config.supervisor, &config.motion);
    let request = match args.track {
        Some(shape) => CommandRequest::track(
            match shape {
                ShapeArg::Sine => WaveformCode::Sine,
                ShapeArg::Triangle => WaveformCode::Triangle,
            },
            args.amplitude,
            args.frequency,
            None,
            args.duration
                .unwrap_or(Duration::from_secs(5))
                .as_secs_f64(),
        ),
        None => CommandRequest::profiled_move(
            CommandKind::MoveAbsolute,
            args.to,
            args.velocity,
            args.acceleration,
            args.jerk,
        ),
    };
    let command = match rules.validate(&request, Mode::Enabled, from, 1) {
        Ok(command) => command,
        Err(refusal) => bail!("usmd would refuse this: {}", refusal.reply().reason_words()),
    };
    let controller = SelfTuningController::new(controller_config)?;
    let period_ns = DEFAULT_PERIOD_NS as u32;
    let keep = args.csv.is_some();
    let sink = match &args.record {
        Some(path) => {
            let start = RecordingStart::simulation(config.to_json());
            Some(RecordingSink::new(RecordingWriter::create(path, &start)?))
        }
        None => None,
    };
    let (summary, samples, sink) = match command {
        LoopCommand::Move {
            target_counts,
            limits,
            ..
        } => {
            let ticks = |profile_s: f64| {
                let run_s = args.duration.map_or(profile_s + 0.5, |d| d.as_secs_f64());
                (run_s / (f64::from(period_ns) * 1e-9)).ceil().max(2.0) as u64
            };
            let profile_s = usm_control::motion::Profile::to_target(
                usm_control::motion::Kinematic::at_rest(from as f64),
                target_counts as f64,
                &limits,
            )
            .duration_s();
            let (moved, sink) = run_move_into(
                motor,
                controller,
                period_ns,
                (from, target_counts, limits),
                (ticks(profile_s), keep),
                sink,
            )?;
            (
                move_summary(&moved, motor.counts_per_rev),
                moved.samples,
                sink,
            )
        }
        LoopCommand::Track { wave, limits, .. } => {
            let (tracked, sink) =
                run_track_into(motor, controller, period_ns, (wave, limits), keep, sink)?;
            let shape = match wave.shape {
                usm_control::motion::WaveShape::Sine => "sine",
                usm_control::motion::WaveShape::Triangle => "triangle",
            };
            let mut summary = track_summary(&tracked);
            summary["wave"] = json!({
                "shape": shape,
                "center_counts": wave.center_counts,
                "amplitude_counts": wave.amplitude_counts,
                "frequency_hz": wave.frequency_hz,
                "duration_s": wave.duration_s,
            });
            (summary, tracked.samples, sink)
        }
        _ => bail!("usmd simulate runs moves and waves only"),
    };
    if let (Some(path), Some(sink)) = (&args.record, sink) {
        let end = sink.finish()?;
        if !args.json {
            println!(
                "recorded {} ticks and {} snapshots to {}",
                end.state_samples,
                end.snapshots,
                path.display()
            );
        }
    }
    if let Some(path) = &args.csv {
        write_csv(path, &samples)
            .map_err(|error| anyhow::anyhow!("cannot write {}: {error}", path.display()))?;
    }
    let mut summary = summary;
    summary["period_s"] = json!(f64::from(period_ns) * 1e-9);
    summary["controller"] = json!(describe(&controller_config));
    summary["plant"] = json!(motor);
    if args.json {
        println!("{summary}");
    } else {
        print_text(&summary);
    }
    Ok(())
}

fn move_summary(run: &MoveRun, counts_per_rev: u32) -> serde_json::Value {
    let m = run.metrics;
    let deg_per_count = 360.0 / f64::from(counts_per_rev);
    json!({
        "profile_duration_s": m.profile_duration_s,
        "move_time_s": m.move_time_s,
        "on_target_s": m.on_target_s,
        "on_target_after_profile_s": m.on_target_after_profile_s,
        "peak_speed_counts_per_s": m.peak_speed_counts_per_s,
        "peak_speed_deg_per_s": m.peak_speed_counts_per_s * deg_per_count,
        "speed_window_s": SPEED_WINDOW_S,
        "overshoot_counts": m.overshoot_counts,
        "final_error_counts": m.final_error_counts,
        "final_position_counts": m.final_position_counts,
        "from_counts": m.from_counts,
        "to_counts": m.to_counts,
        "ticks": m.ticks,
    })
}

fn track_summary(run: &TrackRun) -> serde_json::Value {
    let m = run.metrics;
    json!({
        "tracking_rms_counts": m.tracking_rms_counts.is_finite().then_some(m.tracking_rms_counts),
        "tracking_max_counts": m.tracking_max_counts,
        "counted_ticks": m.counted_ticks,
        "ticks": m.ticks,
    })
}

fn print_text(summary: &serde_json::Value) {
    let number = |key: &str| summary[key].as_f64();
    let seconds = |key: &str| number(key).map_or("never".to_string(), |s| format!("{s:.4} s"));
    if summary.get("tracking_max_counts").is_some() {
        let wave = &summary["wave"];
        println!(
            "{} of {:.1} counts at {} Hz for {} s",
            wave["shape"].as_str().unwrap_or("wave"),
            wave["amplitude_counts"].as_f64().unwrap_or(0.0),
            wave["frequency_hz"],
            wave["duration_s"],
        );
        match number("tracking_rms_counts") {
            Some(rms) => println!(
                "tracking error rms {rms:.3} counts, max {:.3} counts over {} ticks (from the second period on)",
                number("tracking_max_counts").unwrap_or(0.0),
                summary["counted_ticks"]
            ),
            None => println!("the wave is shorter than a period: no tracking error is counted"),
        }
        return;
    }
    println!(
        "move {} → {} counts: profile {}, arrived in {}, reported on target after {} ({} after the profile's end)",
        summary["from_counts"],
        summary["to_counts"],
        seconds("profile_duration_s"),
        seconds("move_time_s"),
        seconds("on_target_s"),
        seconds("on_target_after_profile_s"),
    );
    println!(
        "peak speed {:.2}°/s over {} ms of encoder counts   overshoot {} counts   final error {} counts",
        number("peak_speed_deg_per_s").unwrap_or(0.0),
        SPEED_WINDOW_S * 1e3,
        summary["overshoot_counts"],
        summary["final_error_counts"],
    );
}

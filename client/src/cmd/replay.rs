//! `usmctl replay FILE.mcap`: publishes a recording's state on an instance
//! at the recorded pace (a bag player for `watch` and any subscriber), or,
//! with `--verify`, re-executes it through the controller and says whether
//! every output comes out as recorded; `--set KEY=VALUE` re-runs it with a
//! changed configuration, open-loop.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use usm_client::replay::ReplayPublisher;
use usm_recording::{Recording, verify, what_if};
use usm_shm_schema::{InfoSample, InstanceName, StateSample};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The recording.
    #[arg(value_name = "FILE.mcap")]
    file: PathBuf,
    /// Playback speed: 2 plays twice as fast.
    #[arg(
        long,
        default_value_t = 1.0,
        allow_negative_numbers = true,
        value_name = "R"
    )]
    rate: f64,
    /// Start over at the end (sequence numbers keep counting up).
    #[arg(long = "loop")]
    repeat: bool,
    /// Re-execute the recording through the controller instead of publishing it.
    #[arg(long, conflicts_with_all = ["rate", "repeat"])]
    verify: bool,
    /// With --verify: re-run with a changed controller setting (e.g. kp=4); repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE", requires = "verify")]
    set: Vec<String>,
    /// With --verify: print one JSON object.
    #[arg(long, requires = "verify")]
    json: bool,
}

pub fn run(instance: &InstanceName, args: Args) -> Result<ExitCode> {
    if !(args.rate.is_finite() && (0.001..=1000.0).contains(&args.rate)) {
        bail!(
            "--rate {} is not accepted: use a speed factor from 0.001 to 1000",
            args.rate
        );
    }
    let recording = Recording::open(&args.file)?;
    if recording.states.is_empty() {
        bail!("{} holds no state samples", args.file.display());
    }
    if args.verify {
        return if args.set.is_empty() {
            check(&recording, args.json)
        } else {
            try_changes(&recording, &args.set, args.json)
        };
    }
    publish(instance, &recording, args.rate, args.repeat)
}

fn check(recording: &Recording, json: bool) -> Result<ExitCode> {
    let report = verify(recording)?;
    if json {
        println!("{}", serde_json::to_string(&report)?);
    } else if let Some(d) = &report.first_difference {
        println!(
            "NOT reproduced: tick {} (seq {}) differs in {}: recorded {:e}, recomputed {:e} (difference {:e}); {} ticks matched before it",
            d.tick,
            d.seq,
            d.field,
            d.recorded,
            d.recomputed,
            d.recomputed - d.recorded,
            report.ticks_checked.saturating_sub(1)
        );
    } else {
        println!(
            "reproduced: {} ticks re-executed from the snapshot at seq {}, every output identical; {} later snapshots identical ({} ticks before the first snapshot not re-executed)",
            report.ticks_checked,
            report.start_seq,
            report.snapshots_checked,
            report.ticks_before_start
        );
    }
    Ok(if report.reproduced() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

fn try_changes(recording: &Recording, set: &[String], json: bool) -> Result<ExitCode> {
    let result = what_if(recording, set)?;
    if json {
        println!("{}", serde_json::to_string(&result)?);
        return Ok(ExitCode::SUCCESS);
    }
    println!(
        "what-if {} (open-loop: the recorded motor positions are replayed unchanged, so this shows how the controller's outputs would differ, not how the motor would have moved)",
        set.join(" ")
    );
    println!(
        "{} ticks{}: phase differs by {:.3}° at most, {:.4}° on average, by more than 1° on {} ticks; u0 by {:.4} at most",
        result.ticks,
        if result.started_fresh {
            " (model orders changed: started from θ0, not the recorded state)"
        } else {
            ""
        },
        result.max_abs_phase_difference_deg,
        result.mean_abs_phase_difference_deg,
        result.ticks_phase_differs_over_1deg,
        result.max_abs_u0_difference
    );
    println!(
        "θ at the end: recorded {:?}, what-if {:?}",
        result.theta_recorded_end, result.theta_what_if_end
    );
    Ok(ExitCode::SUCCESS)
}

fn publish(
    instance: &InstanceName,
    recording: &Recording,
    rate: f64,
    repeat: bool,
) -> Result<ExitCode> {
    let stop = super::stop_flag()?;
    let publisher = ReplayPublisher::create(instance)
        .with_context(|| format!("cannot replay onto instance '{instance}'"))?;
    let version = recording
        .start
        .get("daemon_version")
        .cloned()
        .unwrap_or_default();
    if let Some(info) = InfoSample::new(
        &format!("{version} (replay)"),
        recording.config_json().unwrap_or(""),
        0,
    ) {
        publisher.publish_info(info);
    }
    let samples: Vec<StateSample> = recording.states.iter().map(|(_, _, s)| *s).collect();
    let (first, last) = (samples[0], samples[samples.len() - 1]);
    // A damaged or edited file may hold times and numbers out of order:
    // those samples are published at once rather than overflowing.
    let span_ns = last
        .timestamp_ns
        .saturating_sub(first.timestamp_ns)
        .saturating_add(u64::from(first.period_ns.max(1)));
    eprintln!(
        "replaying {} samples ({:.1} s) onto instance '{instance}' at {rate}× (Ctrl-C to stop)",
        samples.len(),
        span_ns as f64 * 1e-9
    );
    let begun = Instant::now();
    let mut published = 0u64;
    let mut round = 0u64;
    'rounds: loop {
        for sample in &samples {
            if stop.load(Ordering::Relaxed) {
                break 'rounds;
            }
            // Each round continues the sequence, ticks and times of the last.
            let shifted = StateSample {
                seq: sample.seq.wrapping_add(
                    round.wrapping_mul(last.seq.wrapping_sub(first.seq).wrapping_add(1)),
                ),
                tick: sample.tick.wrapping_add(
                    round.wrapping_mul(last.tick.wrapping_sub(first.tick).wrapping_add(1)),
                ),
                timestamp_ns: sample
                    .timestamp_ns
                    .saturating_add(round.saturating_mul(span_ns)),
                ..*sample
            };
            let due = Duration::try_from_secs_f64(
                shifted.timestamp_ns.saturating_sub(first.timestamp_ns) as f64 * 1e-9 / rate,
            )
            .unwrap_or(Duration::ZERO);
            if let Some(wait) = due.checked_sub(begun.elapsed())
                && wait > Duration::from_micros(200)
            {
                std::thread::sleep(wait);
            }
            publisher.publish(&shifted);
            published += 1;
        }
        if !repeat {
            break;
        }
        round += 1;
    }
    eprintln!(
        "replayed {published} samples in {:.1} s",
        begun.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

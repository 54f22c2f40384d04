//! `usmctl watch`: a live view to leave open beside a motor. On a terminal
//! it redraws in place; piped, it prints one line per refresh.

use std::io::{IsTerminal, Write};
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use anyhow::Result;
use usm_shm_schema::StateSample;

use usm_client::connection::{POLL_INTERVAL, RESPONSE_TIMEOUT};
use usm_client::format;
use usm_shm_schema::cli::parse_duration;

use super::Target;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Time between refreshes (e.g. 100ms, 1s).
    #[arg(long, default_value = "200ms", value_parser = parse_duration, allow_hyphen_values = true, value_name = "TIME")]
    interval: Duration,

    /// Stop after this many refreshes (default: until Ctrl-C).
    #[arg(long, allow_negative_numbers = true, value_name = "N")]
    count: Option<u64>,
}

/// What happened between two refreshes.
#[derive(Debug, Default)]
struct Window {
    samples: u64,
    missed: u64,
    max_wakeup_ns: u32,
    max_exec_ns: u32,
}

pub fn run(target: &Target, args: Args) -> Result<ExitCode> {
    let instance = &target.instance;
    let stop = super::stop_flag()?;
    let mut axis = target.axis()?;
    axis.follow_state()?;
    let terminal = std::io::stdout().is_terminal();
    let interval = args.interval.max(Duration::from_millis(20));
    let mut refreshes = 0u64;
    let mut last_seq: Option<u64> = None;
    let mut last_received = Instant::now();
    let mut samples = Vec::with_capacity(2048);
    let mut stdout = std::io::stdout();
    while !stop.load(Ordering::Relaxed) && args.count.is_none_or(|count| refreshes < count) {
        let window_end = Instant::now() + interval;
        let mut window = Window::default();
        let mut newest: Option<StateSample> = None;
        while Instant::now() < window_end && !stop.load(Ordering::Relaxed) {
            samples.clear();
            if axis.drain_state(&mut samples)? > 0 {
                last_received = Instant::now();
            }
            for sample in &samples {
                if let Some(previous) = last_seq {
                    window.missed += sample.seq.saturating_sub(previous + 1);
                }
                last_seq = Some(sample.seq);
                window.samples += 1;
                window.max_wakeup_ns = window.max_wakeup_ns.max(sample.wakeup_latency_ns);
                window.max_exec_ns = window.max_exec_ns.max(sample.exec_time_ns);
                newest = Some(*sample);
            }
            if last_received.elapsed() > RESPONSE_TIMEOUT {
                return Err(axis.silence().into());
            }
            std::thread::sleep(POLL_INTERVAL.max(Duration::from_millis(5)));
        }
        let Some(sample) = newest else { continue };
        refreshes += 1;
        if terminal {
            // Home the cursor and clear, then redraw the whole view.
            write!(
                stdout,
                "\x1b[H\x1b[2J{}\n{}\n\n(Ctrl-C to leave)\n",
                format::to_text(instance.as_str(), &sample),
                window_line(&window)
            )?;
        } else {
            writeln!(
                stdout,
                "seq {} mode {} position {} setpoint {} error {} phase {:.2} wake_max_us {:.1} exec_max_us {:.1} missed {}",
                sample.seq,
                format::mode_name(&sample),
                sample.position_counts,
                sample.setpoint_counts,
                sample.error_counts,
                sample.phase_deg,
                f64::from(window.max_wakeup_ns) / 1e3,
                f64::from(window.max_exec_ns) / 1e3,
                window.missed,
            )?;
        }
        stdout.flush()?;
    }
    Ok(ExitCode::SUCCESS)
}

fn window_line(window: &Window) -> String {
    format!(
        "last refresh: {} samples, {} missed, wake-up max {:.1} µs, exec max {:.1} µs",
        window.samples,
        window.missed,
        f64::from(window.max_wakeup_ns) / 1e3,
        f64::from(window.max_exec_ns) / 1e3,
    )
}

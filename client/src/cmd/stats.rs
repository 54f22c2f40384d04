//! `usmctl stats [--json] [--window DURATION]`: the loop's wake-up latency
//! and execution time as percentiles and a text histogram, since the daemon
//! started or over a window measured now.

use std::process::ExitCode;
use std::time::Duration;

use anyhow::Result;
use usm_shm_schema::stats::bucket_bounds;
use usm_shm_schema::{InstanceName, LatencyHistogram, StatsSample};

use usm_client::report::{percentiles, stats_json};

use super::Target;

/// Width of the longest histogram bar, characters.
const BAR_WIDTH: u64 = 40;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// One JSON object instead of text.
    #[arg(long)]
    json: bool,

    /// Statistics over the next DURATION (e.g. 10s, 1min) instead of since start.
    #[arg(long, value_name = "DURATION", value_parser = usm_shm_schema::cli::parse_duration, allow_hyphen_values = true)]
    window: Option<Duration>,
}

/// Statistics over some span of ticks, whole or a window.
struct Span {
    stats: StatsSample,
    /// Seconds the window lasted; `None` for "since start".
    window_s: Option<f64>,
}

pub fn run(target: &Target, args: Args) -> Result<ExitCode> {
    let instance = &target.instance;
    let mut axis = target.axis()?;
    let first = axis.stats()?;
    let span = match args.window {
        None => Span {
            stats: first,
            window_s: None,
        },
        Some(window) => {
            std::thread::sleep(window);
            // Statistics come once a second: the next one closes the window.
            let last = axis.stats()?;
            window_between(&first, &last)
        }
    };
    if args.json {
        println!(
            "{}",
            stats_json(instance.as_str(), &span.stats, span.window_s)
        );
    } else {
        print!("{}", to_text(instance, &span));
    }
    Ok(ExitCode::SUCCESS)
}

/// The ticks between two readings. Maxima of a window are only known to
/// the bucket: the upper bound of the highest bucket that gained counts.
fn window_between(first: &StatsSample, last: &StatsSample) -> Span {
    let wakeup_latency = last.wakeup_latency.since(&first.wakeup_latency);
    let exec_time = last.exec_time.since(&first.exec_time);
    let stats = StatsSample {
        tick: last.tick,
        ticks: last.ticks.saturating_sub(first.ticks),
        overruns: last.overruns.saturating_sub(first.overruns),
        samples_dropped: last.samples_dropped.saturating_sub(first.samples_dropped),
        wakeup_max_ns: wakeup_latency
            .highest_ns()
            .unwrap_or(0)
            .min(last.wakeup_max_ns),
        wakeup_max_tick: 0,
        exec_max_ns: exec_time.highest_ns().unwrap_or(0).min(last.exec_max_ns),
        exec_max_tick: 0,
        wakeup_latency,
        exec_time,
        commands_accepted: last
            .commands_accepted
            .saturating_sub(first.commands_accepted),
        commands_rejected: last
            .commands_rejected
            .saturating_sub(first.commands_rejected),
        commands_superseded: last
            .commands_superseded
            .saturating_sub(first.commands_superseded),
        commands_abandoned: last
            .commands_abandoned
            .saturating_sub(first.commands_abandoned),
        period_ns: last.period_ns,
        schema_version: last.schema_version,
    };
    let window_s = (last.tick.saturating_sub(first.tick)) as f64 * f64::from(last.period_ns) * 1e-9;
    Span {
        stats,
        window_s: Some(window_s),
    }
}

fn to_text(instance: &InstanceName, span: &Span) -> String {
    let stats = &span.stats;
    let mut text = match span.window_s {
        Some(seconds) => format!("instance '{instance}', over the last {seconds:.1} s: "),
        None => format!("instance '{instance}', since start: "),
    };
    text.push_str(&format!(
        "{} ticks, {} overruns, {} samples dropped; commands {} accepted, {} rejected, {} superseded, {} abandoned\n\n",
        stats.ticks,
        stats.overruns,
        stats.samples_dropped,
        stats.commands_accepted,
        stats.commands_rejected,
        stats.commands_superseded,
        stats.commands_abandoned
    ));
    text.push_str(&format!(
        "{:<12}{:>11}{:>11}{:>11}{:>11}\n",
        "", "p50", "p99", "p99.9", "max"
    ));
    for (name, histogram, max_ns, max_tick) in [
        (
            "wake-up",
            &stats.wakeup_latency,
            stats.wakeup_max_ns,
            stats.wakeup_max_tick,
        ),
        (
            "execution",
            &stats.exec_time,
            stats.exec_max_ns,
            stats.exec_max_tick,
        ),
    ] {
        text.push_str(&format!("{name:<12}"));
        for value in percentiles(histogram, max_ns) {
            match value {
                Some(value) => text.push_str(&format!("{:>8.1} µs", value)),
                None => text.push_str(&format!("{:>11}", "—")),
            }
        }
        if max_tick > 0 {
            text.push_str(&format!("  (max at tick {max_tick})"));
        }
        text.push('\n');
    }
    for (name, histogram) in [
        ("wake-up latency", &stats.wakeup_latency),
        ("execution time", &stats.exec_time),
    ] {
        text.push_str(&format!("\n{name}\n"));
        text.push_str(&text_histogram(histogram));
    }
    text
}

/// One row per power of two in µs, from the lowest to the highest non-empty.
fn text_histogram(histogram: &LatencyHistogram) -> String {
    // rows[k] counts values in [2^(k-1), 2^k) µs; row 0 is below 1 µs.
    let mut rows = [0u64; 20];
    for (index, &count) in histogram.counts.iter().enumerate() {
        let low_us = bucket_bounds(index).0 / 1000;
        let row = (64 - low_us.leading_zeros()) as usize;
        rows[row.min(rows.len() - 1)] += count;
    }
    let Some(first) = rows.iter().position(|&count| count > 0) else {
        return "  (no ticks yet)\n".to_string();
    };
    let last = rows.iter().rposition(|&count| count > 0).unwrap_or(first);
    let peak = rows.iter().copied().max().unwrap_or(1).max(1);
    let mut text = String::new();
    for (row, &count) in rows.iter().enumerate().take(last + 1).skip(first) {
        let label = match row {
            0 => "< 1 µs".to_string(),
            row if row == rows.len() - 1 => format!("≥ {} µs", 1u64 << (row - 1)),
            row => format!("{}–{} µs", 1u64 << (row - 1), 1u64 << row),
        };
        let label = format!("{label:>16}");
        // At least one mark for any non-empty row, so rare tails stay visible.
        let bar = if count == 0 {
            0
        } else {
            (count * BAR_WIDTH / peak).max(1)
        };
        text.push_str(&format!(
            "  {label} {:<width$} {count}\n",
            "#".repeat(bar as usize),
            width = BAR_WIDTH as usize
        ));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> StatsSample {
        let mut stats = StatsSample {
            period_ns: 1_024_000,
            ..StatsSample::default()
        };
        for tick in 1..=1000 {
            let wakeup = if tick == 500 { 2_000_000 } else { 30_000 };
            stats.record_tick(tick, wakeup, 1_100);
        }
        stats
    }

    #[test]
    fn json_has_the_promised_fields() {
        let instance = InstanceName::new("t").unwrap();
        let value = stats_json(instance.as_str(), &sample(), None);
        assert_eq!(value["ticks"], 1000);
        for part in ["wakeup_latency_us", "exec_time_us"] {
            for key in ["p50", "p99", "p999", "max"] {
                assert!(value[part][key].is_number(), "{part}.{key}: {value}");
            }
        }
        let p50 = value["wakeup_latency_us"]["p50"].as_f64().unwrap();
        assert!((30.0..=31.0).contains(&p50), "{p50}");
        assert_eq!(value["wakeup_latency_us"]["max"], 2000.0);
        assert_eq!(value["wakeup_latency_us"]["max_tick"], 500);
    }

    #[test]
    fn a_window_counts_only_its_ticks() {
        let first = sample();
        let mut last = first;
        for tick in 1001..=1100 {
            last.record_tick(tick, 50_000, 900);
        }
        let span = window_between(&first, &last);
        assert_eq!(span.stats.ticks, 100);
        let max = span.stats.wakeup_max_ns;
        assert!((50_000..52_000).contains(&max), "{max}");
        assert!(span.window_s.unwrap() > 0.1);
    }

    #[test]
    fn text_shows_every_row_between_the_extremes() {
        let text = text_histogram(&sample().wakeup_latency);
        assert!(text.contains("16–32 µs"), "{text}");
        assert!(text.contains("1024–2048 µs"), "{text}");
        assert_eq!(text.lines().count(), 7, "{text}");
    }
}

//! The JSON forms of the loop's statistics and of the supervisor's events,
//! as `usmctl stats --json` and `usmctl events --json` print them and the
//! Python package returns them.

use serde_json::{Value, json};
use usm_shm_schema::stats::bucket_bounds;
use usm_shm_schema::{FaultCode, LatencyHistogram, Mode, ModeEvent, StatsSample};

fn us(ns: u64) -> f64 {
    ns as f64 / 1000.0
}

/// p50, p99, p99.9 in µs (the upper bound of their buckets), and the maximum.
pub fn percentiles(histogram: &LatencyHistogram, max_ns: u64) -> [Option<f64>; 4] {
    let quantile = |q| {
        histogram
            .quantile_ns(q)
            .map(|ns: u64| us(ns.min(max_ns.max(1))))
    };
    let max = (histogram.total() > 0).then(|| us(max_ns));
    [quantile(0.5), quantile(0.99), quantile(0.999), max]
}

fn histogram_json(histogram: &LatencyHistogram) -> Value {
    let buckets: Vec<Value> = histogram
        .counts
        .iter()
        .enumerate()
        .filter(|(_, count)| **count > 0)
        .map(|(index, count)| {
            let (low, high) = bucket_bounds(index);
            json!([us(low), us(high + 1), count])
        })
        .collect();
    Value::Array(buckets)
}

/// Statistics since start (`window_s` None) or over a window of that many seconds.
pub fn stats_json(instance: &str, stats: &StatsSample, window_s: Option<f64>) -> Value {
    let part = |histogram: &LatencyHistogram, max_ns: u64, max_tick: u64| {
        let [p50, p99, p999, max] = percentiles(histogram, max_ns);
        json!({
            "p50": p50, "p99": p99, "p999": p999, "max": max,
            "max_tick": (max_tick > 0).then_some(max_tick),
        })
    };
    json!({
        "instance": instance,
        "ticks": stats.ticks,
        "overruns": stats.overruns,
        "samples_dropped": stats.samples_dropped,
        "period_us": f64::from(stats.period_ns) / 1000.0,
        "window_s": window_s,
        "last_tick": stats.tick,
        "commands": {
            "accepted": stats.commands_accepted,
            "rejected": stats.commands_rejected,
            "superseded": stats.commands_superseded,
        },
        "wakeup_latency_us": part(&stats.wakeup_latency, stats.wakeup_max_ns, stats.wakeup_max_tick),
        "exec_time_us": part(&stats.exec_time, stats.exec_max_ns, stats.exec_max_tick),
        "histogram_us": {
            "wakeup_latency": histogram_json(&stats.wakeup_latency),
            "exec_time": histogram_json(&stats.exec_time),
        },
    })
}

/// One event: the modes by name, the fault in words (null for none).
pub fn event_json(event: &ModeEvent) -> Value {
    let name = |code| Mode::from_code(code).map_or("unknown", Mode::name);
    let fault = match FaultCode::from_code(event.fault_code) {
        Some(FaultCode::None) => None,
        Some(fault) => Some(fault.describe().to_string()),
        None => Some(format!("unknown fault code {}", event.fault_code)),
    };
    json!({
        "tick": event.tick,
        "timestamp_ns": event.timestamp_ns,
        "from": name(event.from_mode),
        "to": name(event.to_mode),
        "fault_code": event.fault_code,
        "fault": fault,
        "position_counts": event.position_counts,
        "setpoint_counts": event.setpoint_counts,
        "last_command_id": event.last_command_id,
    })
}

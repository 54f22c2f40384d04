//! The JSON forms of the loop's statistics and of the supervisor's events,
//! as `usmctl stats --json` and `usmctl events --json` print them and the
//! Python package returns them, with their JSON schemas (for the live
//! Foxglove view's channels). The events' form is the recordings'.

use serde_json::{Value, json};
pub use usm_shm_schema::event_json::{event_json, event_schema};
use usm_shm_schema::stats::{bucket_bounds, bucket_of};
use usm_shm_schema::{LatencyHistogram, StatsSample};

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
            "abandoned": stats.commands_abandoned,
        },
        "wakeup_latency_us": part(&stats.wakeup_latency, stats.wakeup_max_ns, stats.wakeup_max_tick),
        "exec_time_us": part(&stats.exec_time, stats.exec_max_ns, stats.exec_max_tick),
        "histogram_us": {
            "wakeup_latency": histogram_json(&stats.wakeup_latency),
            "exec_time": histogram_json(&stats.exec_time),
        },
    })
}

/// A [`stats_json`] object read back into the sample it was made from (a
/// remote client's statistics); None when a field is missing or mistyped.
/// Exact to the nanosecond and the bucket for the maxima and histograms.
pub fn stats_from_json(value: &Value) -> Option<StatsSample> {
    let integer = |value: &Value| value.as_u64();
    let ns = |value: &Value| value.as_f64().map(|us| (us * 1000.0).round() as u64);
    let histogram = |value: &Value| -> Option<LatencyHistogram> {
        let mut histogram = LatencyHistogram::default();
        for bucket in value.as_array()? {
            let low_ns = ns(bucket.get(0)?)?;
            let slot = histogram.counts.get_mut(bucket_of(low_ns))?;
            *slot = integer(bucket.get(2)?)?;
        }
        Some(histogram)
    };
    // A null maximum: before the first tick.
    let max_ns = |part: &Value| match &part["max"] {
        Value::Null => Some(0),
        max => ns(max),
    };
    let max_tick = |part: &Value| match &part["max_tick"] {
        Value::Null => Some(0),
        tick => integer(tick),
    };
    let wakeup = &value["wakeup_latency_us"];
    let exec = &value["exec_time_us"];
    Some(StatsSample {
        tick: integer(&value["last_tick"])?,
        ticks: integer(&value["ticks"])?,
        overruns: integer(&value["overruns"])?,
        samples_dropped: integer(&value["samples_dropped"])?,
        wakeup_max_ns: max_ns(wakeup)?,
        wakeup_max_tick: max_tick(wakeup)?,
        exec_max_ns: max_ns(exec)?,
        exec_max_tick: max_tick(exec)?,
        wakeup_latency: histogram(&value["histogram_us"]["wakeup_latency"])?,
        exec_time: histogram(&value["histogram_us"]["exec_time"])?,
        commands_accepted: integer(&value["commands"]["accepted"])?,
        commands_rejected: integer(&value["commands"]["rejected"])?,
        commands_superseded: integer(&value["commands"]["superseded"])?,
        // Not counted before schema 5: a gateway of schema 4 says nothing.
        commands_abandoned: integer(&value["commands"]["abandoned"]).unwrap_or(0),
        period_ns: u32::try_from(ns(&value["period_us"])?).ok()?,
        ..StatsSample::default()
    })
}

/// The schema name of [`stats_json`]'s objects.
pub const STATS_SCHEMA: &str = "usm.v6.Stats";

/// The JSON schema of [`stats_json`]'s objects.
pub fn stats_schema() -> Value {
    let number = json!({"type": ["number", "null"]});
    let percentiles = json!({
        "type": "object",
        "description": "µs; null before the first tick",
        "properties": {
            "p50": number, "p99": number, "p999": number, "max": number,
            "max_tick": {"type": ["integer", "null"], "description": "the tick of the maximum"},
        },
    });
    let buckets = json!({
        "type": "array",
        "description": "[low µs, high µs, count] of each non-empty bucket",
        "items": {"type": "array", "items": {"type": "number"}},
    });
    json!({
        "title": STATS_SCHEMA,
        "description": "The loop's timing since start, sent once a second",
        "type": "object",
        "properties": {
            "instance": {"type": "string"},
            "ticks": {"type": "integer"},
            "overruns": {"type": "integer"},
            "samples_dropped": {"type": "integer"},
            "period_us": {"type": "number"},
            "window_s": {"type": ["number", "null"], "description": "null: since start"},
            "last_tick": {"type": "integer"},
            "commands": {
                "type": "object",
                "properties": {
                    "accepted": {"type": "integer"},
                    "rejected": {"type": "integer"},
                    "superseded": {"type": "integer"},
                    "abandoned": {"type": "integer", "description": "not run: the client had gone or given up waiting"},
                },
            },
            "wakeup_latency_us": percentiles,
            "exec_time_us": percentiles,
            "histogram_us": {
                "type": "object",
                "properties": {"wakeup_latency": buckets, "exec_time": buckets},
            },
        },
        "required": ["instance", "ticks", "overruns", "period_us", "wakeup_latency_us", "exec_time_us"],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_read_back_from_their_json_are_the_same() {
        let mut stats = StatsSample {
            tick: 90_001,
            ticks: 90_000,
            overruns: 2,
            samples_dropped: 1,
            commands_accepted: 7,
            commands_rejected: 3,
            commands_superseded: 1,
            commands_abandoned: 4,
            period_ns: 1_024_000,
            ..StatsSample::default()
        };
        assert_eq!(stats_from_json(&stats_json("x", &stats, None)), Some(stats));
        for (tick, wakeup_ns, exec_ns) in [(1, 3, 20_000), (2, 41_234, 2_500), (3, 180_000_000, 9)]
        {
            stats.wakeup_latency.record(wakeup_ns);
            stats.exec_time.record(exec_ns);
            stats.wakeup_max_ns = stats.wakeup_max_ns.max(wakeup_ns);
            stats.exec_max_ns = stats.exec_max_ns.max(exec_ns);
            stats.wakeup_max_tick = tick;
            stats.exec_max_tick = 1;
        }
        assert_eq!(
            stats_from_json(&stats_json("x", &stats, Some(2.0))),
            Some(stats)
        );
        assert_eq!(stats_from_json(&serde_json::json!({"ticks": 1})), None);
        // From a gateway of schema 4, which did not count them.
        let mut older = stats_json("x", &stats, None);
        older["commands"]
            .as_object_mut()
            .map(|commands| commands.remove("abandoned"));
        let read = stats_from_json(&older).expect("schema 4 statistics");
        assert_eq!(read.commands_abandoned, 0);
    }

    #[test]
    fn the_stats_schema_lists_what_the_object_carries() {
        let value = stats_json("x", &StatsSample::default(), None);
        let schema = stats_schema();
        let keys: Vec<&String> = value.as_object().unwrap().keys().collect();
        let listed: Vec<&String> = schema["properties"].as_object().unwrap().keys().collect();
        assert_eq!(keys, listed);
        for required in schema["required"].as_array().unwrap() {
            assert!(
                value.get(required.as_str().unwrap()).is_some(),
                "{required}"
            );
        }
    }
}

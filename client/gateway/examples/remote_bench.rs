//! The remote benchmarks' two probes (bench/remote.sh, docs/benchmarks.md):
//!
//! - `subscribe ENDPOINT SECONDS`: one zenoh client subscribed to the state
//!   of every axis the gateways serve (`usm/*/*/state`) for SECONDS; prints
//!   one JSON line per axis: states received, the span of `seq` they cover,
//!   the gaps, and the fraction delivered.
//! - `round-trip ENDPOINT INSTANCE COUNT`: COUNT `enable` commands (a no-op
//!   on an enabled axis, answered by the daemon all the same) alternately
//!   through this host's shared memory and through the gateway; prints the
//!   p50 and p99 of each, in microseconds, measured in the same run.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context as _, Result, bail};
use serde_json::json;
use usm_client::Axis;
use usm_client::remote::{Remote, RemoteTarget};
use usm_shm_schema::InstanceName;
use zenoh::Wait;
use zenoh::sample::Sample;

/// What one axis delivered.
#[derive(Default)]
struct Delivered {
    received: u64,
    first_seq: Option<u64>,
    last_seq: u64,
    /// States missing between two received ones.
    missing: u64,
    out_of_order: u64,
}

#[derive(serde::Deserialize)]
struct SeqOnly {
    seq: u64,
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args
        .iter()
        .map(String::as_str)
        .collect::<Vec<_>>()
        .as_slice()
    {
        ["subscribe", endpoint, seconds] => subscribe(endpoint, seconds.parse()?),
        ["round-trip", endpoint, instance, count] => round_trip(endpoint, instance, count.parse()?),
        _ => bail!(
            "usage: remote_bench subscribe tcp/HOST:PORT SECONDS | round-trip tcp/HOST:PORT INSTANCE COUNT"
        ),
    }
}

fn subscribe(endpoint: &str, seconds: f64) -> Result<()> {
    let mut config = zenoh::Config::default();
    let set = |config: &mut zenoh::Config, key: &str, value: &str| {
        config
            .insert_json5(key, value)
            .map_err(|error| anyhow::anyhow!("{key}: {error}"))
    };
    set(&mut config, "mode", "\"client\"")?;
    set(
        &mut config,
        "connect/endpoints",
        &json!([endpoint]).to_string(),
    )?;
    set(&mut config, "scouting/multicast/enabled", "false")?;
    let session = zenoh::open(config)
        .wait()
        .map_err(|error| anyhow::anyhow!("cannot reach {endpoint}: {error}"))?;
    let axes: Arc<Mutex<BTreeMap<String, Delivered>>> = Arc::default();
    let counted = Arc::clone(&axes);
    let subscriber = session
        .declare_subscriber("usm/*/*/state")
        .callback(move |sample: Sample| {
            let Ok(state) = serde_json::from_slice::<SeqOnly>(&sample.payload().to_bytes()) else {
                return;
            };
            let Ok(mut axes) = counted.lock() else { return };
            let axis = axes
                .entry(sample.key_expr().as_str().to_string())
                .or_default();
            axis.received += 1;
            match axis.first_seq {
                None => axis.first_seq = Some(state.seq),
                Some(_) if state.seq > axis.last_seq => {
                    axis.missing += state.seq - axis.last_seq - 1;
                }
                Some(_) => axis.out_of_order += 1,
            }
            axis.last_seq = axis.last_seq.max(state.seq);
        })
        .wait()
        .map_err(|error| anyhow::anyhow!("cannot subscribe: {error}"))?;
    std::thread::sleep(Duration::from_secs_f64(seconds));
    drop(subscriber);
    let axes = axes.lock().map_err(|_| anyhow::anyhow!("poisoned"))?;
    if axes.is_empty() {
        bail!("no state came through {endpoint} in {seconds} s");
    }
    for (key, axis) in axes.iter() {
        let span = axis.last_seq - axis.first_seq.unwrap_or(axis.last_seq) + 1;
        println!(
            "{}",
            json!({
                "key": key,
                "seconds": seconds,
                "received": axis.received,
                "seq_span": span,
                "missing": axis.missing,
                "out_of_order": axis.out_of_order,
                "delivered_fraction": axis.received as f64 / span as f64,
                "rate_hz": axis.received as f64 / seconds,
            })
        );
    }
    Ok(())
}

fn round_trip(endpoint: &str, instance: &str, count: usize) -> Result<()> {
    let instance = InstanceName::new(instance)?;
    let mut local = Axis::open_instance(&instance).context("the local axis")?;
    let remote = Remote::connect(&RemoteTarget {
        endpoint: Some(endpoint.to_string()),
        config_file: None,
    })?;
    let mut far = Axis::open_remote(&remote, None, &instance).context("the remote axis")?;
    let mut times = [Vec::with_capacity(count), Vec::with_capacity(count)];
    // One of each first, unmeasured: ports and routes are set up.
    local.enable()?;
    far.enable()?;
    for _ in 0..count {
        for (axis, times) in [&mut local, &mut far].into_iter().zip(times.iter_mut()) {
            let sent = Instant::now();
            axis.enable()?;
            times.push(sent.elapsed().as_secs_f64() * 1e6);
        }
    }
    for (name, times) in ["local", "remote"].iter().zip(times.iter_mut()) {
        times.sort_by(f64::total_cmp);
        let at = |q: f64| times[((times.len() - 1) as f64 * q).round() as usize];
        println!(
            "{}",
            json!({"path": name, "count": count, "p50_us": at(0.5), "p99_us": at(0.99), "max_us": at(1.0)})
        );
    }
    Ok(())
}

//! The machine's own noise floor for per-tick execution time: the same
//! real-time set-up and absolute-deadline clock as usmd's loop, but each
//! tick only spins for a fixed time (default 1000 ns, about usmd's tick
//! median). The spread of the measured spin is what the machine adds to any
//! tick (interrupts, a hypervisor taking the vCPU, cold caches), so it is
//! the floor under usmd's execution-time percentiles in the same run.
//!
//! `cargo run --release --example noise_floor -- SECONDS [SPIN_NS]`, as root.

use usm_shm_schema::StatsSample;
use usmd::rt::{MonotonicClock, RtOptions, prepare_current_thread};
use usmd::runner::TickClock;

const PERIOD_NS: u64 = 1_024_000;

fn main() {
    let mut args = std::env::args().skip(1);
    let seconds: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(10);
    let spin_ns: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(1000);
    match prepare_current_thread(&RtOptions::default()) {
        Ok(report) if report.problems.is_empty() => {}
        Ok(report) => eprintln!("noise_floor: not real-time: {}", report.problems.join("; ")),
        Err(error) => {
            eprintln!("noise_floor: {error}");
            std::process::exit(1);
        }
    }
    let mut clock = MonotonicClock::new(PERIOD_NS);
    let mut stats = StatsSample::default();
    let ticks = seconds * 1_000_000_000 / PERIOD_NS;
    for _ in 0..ticks {
        let timing = clock.wait_next();
        let start = clock.now_ns();
        while clock.now_ns() - start < spin_ns {
            std::hint::spin_loop();
        }
        let spun = clock.now_ns() - start;
        stats.record_tick(timing.tick, u64::from(timing.wakeup_latency_ns), spun);
    }
    let us = |q: f64, h: &usm_shm_schema::LatencyHistogram| {
        h.quantile_ns(q).unwrap_or(0) as f64 / 1000.0
    };
    println!(
        "{{\"ticks\":{},\"spin_ns\":{spin_ns},\"spin_us\":{{\"p50\":{:.3},\"p99\":{:.3},\"p999\":{:.3},\"max\":{:.3}}},\"wakeup_latency_us\":{{\"p50\":{:.3},\"p99\":{:.3},\"p999\":{:.3},\"max\":{:.3}}}}}",
        stats.ticks,
        us(0.5, &stats.exec_time),
        us(0.99, &stats.exec_time),
        us(0.999, &stats.exec_time),
        stats.exec_max_ns as f64 / 1000.0,
        us(0.5, &stats.wakeup_latency),
        us(0.99, &stats.wakeup_latency),
        us(0.999, &stats.wakeup_latency),
        stats.wakeup_max_ns as f64 / 1000.0,
    );
}

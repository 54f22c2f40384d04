//! The machine's own noise floor for per-tick execution time: the same
//! real-time set-up and absolute-deadline clock as usmd's loop, but each
//! tick does a fixed amount of synthetic work (floating-point updates over
//! a 16 KiB table, calibrated at start to take WORK_NS, default 700 ns,
//! about usmd's tick median, when warm). The spread of how long that same
//! work takes per tick is what the machine adds to any tick (interrupts, a
//! hypervisor taking or slowing the vCPU, caches emptied by others), so it
//! is the floor under usmd's execution-time percentiles in the same run.
//!
//! `cargo run --release --example noise_floor -- SECONDS [WORK_NS [TABLE_KIB]]`,
//! as root. TABLE_KIB (default 16) spreads the same work over a larger
//! table: more cache lines and pages touched per tick, as a tick with a
//! larger working set touches (docs/benchmarks.md, the tail).

use usm_shm_schema::StatsSample;
use usmd::rt::{MonotonicClock, RtOptions, prepare_current_thread};
use usmd::runner::TickClock;

const PERIOD_NS: u64 = 1_024_000;

fn main() {
    let mut args = std::env::args().skip(1);
    let seconds: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(10);
    let work_ns: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(700);
    let table_kib: usize = args
        .next()
        .and_then(|a| a.parse().ok())
        .filter(|kib| (1..=65_536).contains(kib))
        .unwrap_or(16);
    match prepare_current_thread(&RtOptions::default()) {
        Ok(report) if report.problems.is_empty() => {}
        Ok(report) => eprintln!("noise_floor: not real-time: {}", report.problems.join("; ")),
        Err(error) => {
            eprintln!("noise_floor: {error}");
            std::process::exit(1);
        }
    }
    let mut clock = MonotonicClock::new(PERIOD_NS);
    let mut work = Work::new(table_kib);
    let units = work.calibrate(&clock, work_ns);
    let mut stats = StatsSample::default();
    let ticks = seconds * 1_000_000_000 / PERIOD_NS;
    for _ in 0..ticks {
        let timing = clock.wait_next();
        let start = clock.now_ns();
        work.run(units);
        let took = clock.now_ns() - start;
        stats.record_tick(timing.tick, u64::from(timing.wakeup_latency_ns), took);
    }
    std::hint::black_box(&work);
    let us = |q: f64, h: &usm_shm_schema::LatencyHistogram| {
        h.quantile_ns(q).unwrap_or(0) as f64 / 1000.0
    };
    println!(
        "{{\"ticks\":{},\"work_ns\":{work_ns},\"table_kib\":{table_kib},\"work_units\":{units},\"work_us\":{{\"p50\":{:.3},\"p99\":{:.3},\"p999\":{:.3},\"max\":{:.3}}},\"wakeup_latency_us\":{{\"p50\":{:.3},\"p99\":{:.3},\"p999\":{:.3},\"max\":{:.3}}}}}",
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

/// Synthetic tick work: a chain of floating-point updates striding through
/// a table, so that it needs both the FPU and the caches, as a tick does.
struct Work {
    table: Vec<f64>,
    acc: f64,
}

impl Work {
    fn new(table_kib: usize) -> Work {
        Work {
            table: vec![1.0; table_kib * 1024 / 8],
            acc: 0.5,
        }
    }

    fn run(&mut self, units: u64) {
        let len = self.table.len();
        for unit in 0..units as usize {
            let slot = (unit * 67) % len;
            self.acc = self.acc * 0.999_999 + self.table[slot];
            self.table[slot] = self.acc * 1e-9;
        }
    }

    /// Units of work that take `target_ns` warm (median of 201 runs).
    fn calibrate(&mut self, clock: &MonotonicClock, target_ns: u64) -> u64 {
        let mut units = 64u64;
        loop {
            let mut times: Vec<u64> = (0..201)
                .map(|_| {
                    let start = clock.now_ns();
                    self.run(units);
                    clock.now_ns() - start
                })
                .collect();
            times.sort_unstable();
            let median = times[100].max(1);
            if median >= target_ns || units > 1 << 24 {
                return units * target_ns / median;
            }
            units *= 2;
        }
    }
}

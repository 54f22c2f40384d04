//! Clocks for offline runs: one that never sleeps, and one that replays the
//! timing of a recorded run.

use usm_shm_schema::StateSample;

use super::TickClock;
use crate::loop_body::TickTiming;

/// A clock that never sleeps: tick k is at k·period. Deterministic.
#[derive(Debug, Clone)]
pub struct VirtualClock {
    period_ns: u64,
    tick: u64,
    started: bool,
}

impl VirtualClock {
    pub fn new(period_ns: u64) -> VirtualClock {
        VirtualClock {
            period_ns,
            tick: 0,
            started: false,
        }
    }
}

impl TickClock for VirtualClock {
    fn wait_next(&mut self) -> TickTiming {
        let elapsed_periods = if self.started {
            self.tick += 1;
            1
        } else {
            self.started = true;
            0
        };
        TickTiming {
            tick: self.tick,
            timestamp_ns: self.tick * self.period_ns,
            elapsed_periods,
            wakeup_latency_ns: 0,
            overruns: 0,
        }
    }

    fn now_ns(&self) -> u64 {
        self.tick * self.period_ns
    }
}

/// Replays the timing of another run, tick by tick: with the same commands
/// and the same motor, the loop body then computes exactly what it computed
/// in that run (how offline runs are checked against the real-time path).
#[derive(Debug, Clone)]
pub struct ReplayClock {
    timings: Vec<TickTiming>,
    next: usize,
    now_ns: u64,
}

impl ReplayClock {
    pub fn new(timings: Vec<TickTiming>) -> ReplayClock {
        ReplayClock {
            timings,
            next: 0,
            now_ns: 0,
        }
    }

    /// The timing of each published sample (the period counts of skipped
    /// deadlines are the gaps in `tick`).
    pub fn timings_of(samples: &[StateSample]) -> Vec<TickTiming> {
        let mut previous: Option<u64> = None;
        samples
            .iter()
            .map(|s| {
                let elapsed = previous.map_or(0, |p| s.tick.saturating_sub(p));
                previous = Some(s.tick);
                TickTiming {
                    tick: s.tick,
                    timestamp_ns: s.timestamp_ns,
                    elapsed_periods: u32::try_from(elapsed).unwrap_or(u32::MAX),
                    wakeup_latency_ns: s.wakeup_latency_ns,
                    overruns: s.overruns,
                }
            })
            .collect()
    }
}

impl TickClock for ReplayClock {
    fn wait_next(&mut self) -> TickTiming {
        let timing = self.timings.get(self.next).copied().unwrap_or_default();
        self.next += 1;
        self.now_ns = timing.timestamp_ns;
        timing
    }

    fn now_ns(&self) -> u64 {
        self.now_ns
    }
}

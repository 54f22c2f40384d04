//! The loop's timing statistics: fixed-bucket histograms of wake-up latency
//! and tick execution time, filled on the loop without allocation and
//! published once a second on `usm/<instance>/stats`.
//!
//! Buckets are log-linear (HDR style): exact below 32 ns, then 32 buckets
//! per power of two, so every bucket is at most 1/32 (3.1 %) of its value
//! wide, from nanoseconds up to 268 ms. Counts are cumulative since start.

use iceoryx2::prelude::ZeroCopySend;

/// Buckets per power of two, as a power of two itself.
const SUB_BITS: u32 = 5;
const SUB_BUCKETS: usize = 1 << SUB_BITS;
/// Highest bit position with buckets of its own: values from 2^28 ns
/// (268 ms) up share the last bucket.
const TOP_BIT: u32 = 27;

/// Buckets of one histogram.
pub const HISTOGRAM_BUCKETS: usize = SUB_BUCKETS * (TOP_BIT as usize - SUB_BITS as usize + 2);

/// Counts of nanosecond durations in log-linear buckets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
pub struct LatencyHistogram {
    pub counts: [u64; HISTOGRAM_BUCKETS],
}

impl Default for LatencyHistogram {
    fn default() -> Self {
        LatencyHistogram {
            counts: [0; HISTOGRAM_BUCKETS],
        }
    }
}

/// Index of the bucket that holds `value_ns`.
#[inline]
pub fn bucket_of(value_ns: u64) -> usize {
    if value_ns < SUB_BUCKETS as u64 {
        return value_ns as usize;
    }
    let top_bit = (63 - value_ns.leading_zeros()).min(TOP_BIT);
    let value = value_ns.min((1u64 << (TOP_BIT + 1)) - 1);
    let group = (top_bit - SUB_BITS + 1) as usize;
    let sub = (value >> (top_bit - SUB_BITS)) as usize - SUB_BUCKETS;
    group * SUB_BUCKETS + sub
}

/// Smallest and largest value (ns, inclusive) of bucket `index`. The last
/// bucket also holds everything above its upper bound.
pub fn bucket_bounds(index: usize) -> (u64, u64) {
    if index < SUB_BUCKETS {
        return (index as u64, index as u64);
    }
    let group = (index / SUB_BUCKETS) as u32;
    let sub = (index % SUB_BUCKETS) as u64;
    let shift = group - 1;
    let low = (SUB_BUCKETS as u64 + sub) << shift;
    (low, low + (1u64 << shift) - 1)
}

impl LatencyHistogram {
    #[inline]
    pub fn record(&mut self, value_ns: u64) {
        // bucket_of never exceeds the last index; `get_mut` keeps the loop panic-free anyway.
        if let Some(count) = self.counts.get_mut(bucket_of(value_ns)) {
            *count += 1;
        }
    }

    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// The value at or below which a fraction `quantile` (0–1) of the
    /// samples lie: the upper bound of the bucket where that sample falls,
    /// so never an underestimate by more than nothing and an overestimate
    /// by at most one bucket width. `None` when empty.
    pub fn quantile_ns(&self, quantile: f64) -> Option<u64> {
        let total = self.total();
        if total == 0 {
            return None;
        }
        // The rank of the sample that the quantile names, 1-based.
        let rank = ((quantile.clamp(0.0, 1.0) * total as f64).ceil() as u64).clamp(1, total);
        let mut seen = 0;
        for (index, &count) in self.counts.iter().enumerate() {
            seen += count;
            if seen >= rank {
                return Some(bucket_bounds(index).1);
            }
        }
        None
    }

    /// Counts gained since `earlier` (for statistics over a window).
    pub fn since(&self, earlier: &LatencyHistogram) -> LatencyHistogram {
        let mut window = LatencyHistogram::default();
        for ((out, now), before) in window
            .counts
            .iter_mut()
            .zip(&self.counts)
            .zip(&earlier.counts)
        {
            *out = now.saturating_sub(*before);
        }
        window
    }

    /// Upper bound of the highest non-empty bucket.
    pub fn highest_ns(&self) -> Option<u64> {
        let index = self.counts.iter().rposition(|&count| count > 0)?;
        Some(bucket_bounds(index).1)
    }
}

/// The loop's timing since it started, published about once a second.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("usm.v6.StatsSample")]
pub struct StatsSample {
    /// The tick these statistics end with.
    pub tick: u64,
    /// Ticks measured (each one in both histograms).
    pub ticks: u64,
    /// Deadlines missed (each skipped period counts once).
    pub overruns: u64,
    /// Samples the loop could not hand to the publisher.
    pub samples_dropped: u64,
    /// Latest wake-up after a deadline, ns, and the tick it happened on.
    pub wakeup_max_ns: u64,
    pub wakeup_max_tick: u64,
    /// Longest tick (wake-up to sample handed over), ns, and its tick.
    pub exec_max_ns: u64,
    pub exec_max_tick: u64,
    pub wakeup_latency: LatencyHistogram,
    pub exec_time: LatencyHistogram,
    /// Requests the daemon accepted and refused, accepted setpoints a
    /// newer one replaced before the loop took them, and requests not run
    /// because their client had gone or given up waiting (filled by the
    /// daemon's command server, not the loop).
    pub commands_accepted: u64,
    pub commands_rejected: u64,
    pub commands_superseded: u64,
    pub commands_abandoned: u64,
    pub period_ns: u32,
    pub schema_version: u32,
}

impl Default for StatsSample {
    fn default() -> Self {
        StatsSample {
            tick: 0,
            ticks: 0,
            overruns: 0,
            samples_dropped: 0,
            wakeup_max_ns: 0,
            wakeup_max_tick: 0,
            exec_max_ns: 0,
            exec_max_tick: 0,
            wakeup_latency: LatencyHistogram::default(),
            exec_time: LatencyHistogram::default(),
            commands_accepted: 0,
            commands_rejected: 0,
            commands_superseded: 0,
            commands_abandoned: 0,
            period_ns: 0,
            schema_version: crate::SCHEMA_VERSION,
        }
    }
}

impl StatsSample {
    /// Adds one tick; no allocation, no branch that can panic.
    #[inline]
    pub fn record_tick(&mut self, tick: u64, wakeup_latency_ns: u64, exec_time_ns: u64) {
        self.tick = tick;
        self.ticks += 1;
        self.wakeup_latency.record(wakeup_latency_ns);
        self.exec_time.record(exec_time_ns);
        if wakeup_latency_ns > self.wakeup_max_ns {
            self.wakeup_max_ns = wakeup_latency_ns;
            self.wakeup_max_tick = tick;
        }
        if exec_time_ns > self.exec_max_ns {
            self.exec_max_ns = exec_time_ns;
            self.exec_max_tick = tick;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_cover_every_value_once_and_in_order() {
        let mut previous_high = None;
        for index in 0..HISTOGRAM_BUCKETS {
            let (low, high) = bucket_bounds(index);
            assert!(low <= high);
            if let Some(previous) = previous_high {
                assert_eq!(low, previous + 1, "gap before bucket {index}");
            }
            previous_high = Some(high);
            assert_eq!(bucket_of(low), index);
            assert_eq!(bucket_of(high), index);
        }
        assert_eq!(bucket_of(u64::MAX), HISTOGRAM_BUCKETS - 1);
        assert_eq!(bucket_of(1 << 40), HISTOGRAM_BUCKETS - 1);
        assert_eq!(bucket_bounds(HISTOGRAM_BUCKETS - 1).1, (1 << 28) - 1);
    }

    #[test]
    fn buckets_are_narrow() {
        for index in SUB_BUCKETS..HISTOGRAM_BUCKETS {
            let (low, high) = bucket_bounds(index);
            let width = (high - low + 1) as f64;
            assert!(width / low as f64 <= 1.0 / 32.0 + 1e-12, "bucket {index}");
        }
    }

    #[test]
    fn quantiles_come_from_the_right_buckets() {
        let mut histogram = LatencyHistogram::default();
        assert_eq!(histogram.quantile_ns(0.5), None);
        // 990 ticks of 1 µs, 9 of 100 µs, 1 of 5 ms.
        for _ in 0..990 {
            histogram.record(1_000);
        }
        for _ in 0..9 {
            histogram.record(100_000);
        }
        histogram.record(5_000_000);
        let near = |value: u64, expected: u64| {
            value >= expected && (value - expected) as f64 <= expected as f64 / 32.0
        };
        assert!(near(histogram.quantile_ns(0.5).unwrap(), 1_000));
        assert!(near(histogram.quantile_ns(0.99).unwrap(), 1_000));
        assert!(near(histogram.quantile_ns(0.995).unwrap(), 100_000));
        assert!(near(histogram.quantile_ns(0.999).unwrap(), 100_000));
        assert!(near(histogram.quantile_ns(1.0).unwrap(), 5_000_000));
        assert!(near(histogram.highest_ns().unwrap(), 5_000_000));
        assert_eq!(histogram.total(), 1000);
    }

    #[test]
    fn a_window_is_the_difference_of_two_readings() {
        let mut stats = StatsSample::default();
        stats.record_tick(1, 20_000, 900);
        let earlier = stats;
        stats.record_tick(2, 80_000, 1_200);
        stats.record_tick(3, 30_000, 5_000);
        let window = stats.wakeup_latency.since(&earlier.wakeup_latency);
        assert_eq!(window.total(), 2);
        assert_eq!(stats.ticks, 3);
        assert_eq!((stats.wakeup_max_ns, stats.wakeup_max_tick), (80_000, 2));
        assert_eq!((stats.exec_max_ns, stats.exec_max_tick), (5_000, 3));
    }
}

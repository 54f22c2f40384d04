//! The figure of a recorded (or simulated) run: position with command and
//! reference, the following error and on-target, phase difference, a_i,
//! b_i and tick timing, time-aligned, in the style of the reproduction
//! figures.

use usm_shm_schema::StateSample;
use usm_shm_schema::position::counts_to_deg;

use super::{Figure, Panel, Series};

/// Series longer than this are thinned to each bucket's minimum and maximum,
/// so spikes (a late tick) survive and a long recording draws quickly.
const MAX_POINTS: usize = 4000;

/// Keeps the lowest and highest point of each of `max / 2` buckets, in order.
pub fn decimate(points: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    if points.len() <= max || max < 4 {
        return points;
    }
    let bucket = points.len().div_ceil(max / 2);
    let mut kept = Vec::with_capacity(max + 2);
    for chunk in points.chunks(bucket) {
        let low = chunk.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1));
        let high = chunk.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1));
        if let (Some(low), Some(high)) = (low, high) {
            if low.0 <= high.0 {
                kept.extend([low, high]);
            } else {
                kept.extend([high, low]);
            }
        }
    }
    kept
}

pub fn run_figure(title: &str, samples: &[StateSample]) -> Figure {
    let t0 = samples.first().map_or(0, |s| s.timestamp_ns);
    let cpr = samples.first().map_or(10_000, |s| s.counts_per_rev);
    let n = samples.first().map_or(0, |s| s.model_n as usize);
    let len = samples.first().map_or(0, |s| s.theta().len());
    let time = |s: &StateSample| s.timestamp_ns.saturating_sub(t0) as f64 * 1e-9;
    let series = |f: &dyn Fn(&StateSample) -> f64| -> Vec<(f64, f64)> {
        decimate(
            samples.iter().map(|s| (time(s), f(s))).collect(),
            MAX_POINTS,
        )
    };
    let a: Vec<Series> = (0..n)
        .map(|i| Series::line(format!("a{}", i + 1), series(&|s| -s.theta[i])))
        .collect();
    let b: Vec<Series> = (n..len)
        .map(|i| Series::line(format!("b{}", i - n), series(&|s| s.theta[i])))
        .collect();
    let mut position = vec![
        Series::line(
            "rotor position",
            series(&|s| counts_to_deg(s.position_counts, cpr)),
        ),
        Series::dashed(
            "command",
            series(&|s| counts_to_deg(s.setpoint_counts, cpr)),
        ),
    ];
    let mut panels = Vec::new();
    // Schema 1 recorded no reference: its loop tracked the setpoint.
    let has_reference = samples.first().is_some_and(|s| s.schema_version >= 2);
    if has_reference {
        position.push(Series::line(
            "reference",
            series(&|s| s.reference_counts * 360.0 / f64::from(cpr)),
        ));
    }
    panels.push(Panel::new("position (°)", position));
    if has_reference {
        panels.push(Panel::new(
            "reference − position (counts)",
            vec![
                Series::line(
                    "following error",
                    series(&|s| s.reference_counts - s.position_counts as f64),
                ),
                Series::dashed("on target (1 = yes)", series(&|s| f64::from(s.on_target))),
            ],
        ));
    }
    panels.extend([
        Panel::new(
            "phase difference u (°)",
            vec![Series::line("phase", series(&|s| s.phase_deg))],
        ),
        Panel::new("a_i", a),
        Panel::new("b_i", b),
        Panel::new(
            "tick timing (µs)",
            vec![
                Series::line(
                    "wake-up latency",
                    series(&|s| f64::from(s.wakeup_latency_ns) * 1e-3),
                ),
                Series::line("execution", series(&|s| f64::from(s.exec_time_ns) * 1e-3)),
            ],
        ),
    ]);
    Figure {
        title: title.to_string(),
        x_label: "time (s)".to_string(),
        panels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_the_extremes() {
        let mut points: Vec<(f64, f64)> = (0..10_000).map(|i| (i as f64, 0.0)).collect();
        points[4321].1 = 99.0;
        let kept = decimate(points, 100);
        assert!(kept.len() <= 102);
        assert!(kept.iter().any(|p| p.1 == 99.0));
        assert!(kept.windows(2).all(|w| w[0].0 <= w[1].0));
    }
}

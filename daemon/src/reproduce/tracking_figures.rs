//! The figures of `usmd reproduce tracking`: one sine followed by the three
//! controllers, and the tracking error over the grid.

use usm_plot::{Figure, Panel, Series};
use usm_shm_schema::StateSample;

use super::tracking::{Tracked, TrackingReport, TrackingRow};
use crate::offline::TrackRun;

fn seconds(sample: &StateSample) -> f64 {
    sample.tick as f64 * f64::from(sample.period_ns) * 1e-9
}

/// reference − position of each controller over the wave, and the wave.
pub fn sine(runs: &[(&str, &TrackRun)], amplitude_deg: f64, frequency_hz: f64) -> Figure {
    let reference = runs.first().map_or_else(Vec::new, |(_, run)| {
        run.samples
            .iter()
            .map(|s| (seconds(s), s.reference_counts))
            .collect()
    });
    let errors = runs
        .iter()
        .map(|&(name, run)| {
            Series::line(
                name,
                run.samples
                    .iter()
                    .map(|s| (seconds(s), s.reference_counts - s.position_counts as f64))
                    .collect(),
            )
        })
        .collect();
    Figure {
        title: format!("Following a sine of {amplitude_deg}° at {frequency_hz} Hz"),
        x_label: "time since the command (s)".to_string(),
        panels: vec![
            Panel::new(
                "reference (counts)",
                vec![Series::line("reference", reference)],
            ),
            Panel::new("reference − position (counts)", errors).with_range(-12.0, 12.0),
        ],
    }
}

/// RMS tracking error against frequency at `amplitudes_deg`, where the
/// motor's top speed allows.
pub fn grid(report: &TrackingReport, amplitudes_deg: &[f64]) -> Figure {
    let panels = amplitudes_deg
        .iter()
        .map(|&amplitude| {
            let rows: Vec<&TrackingRow> = report
                .rows
                .iter()
                .filter(|r| {
                    r.amplitude_deg == amplitude
                        && r.peak_speed_deg_per_s <= report.motor_max_speed_deg_per_s
                })
                .collect();
            let series = |name: &str, of: fn(&TrackingRow) -> &Tracked| {
                Series::line(
                    name,
                    rows.iter()
                        .filter_map(|r| of(r).rms_counts.map(|rms| (r.frequency_hz, rms)))
                        .collect(),
                )
            };
            Panel::new(
                format!("rms error at {amplitude}° (counts)"),
                vec![
                    series("self-tuning", |r| &r.self_tuning),
                    series("PID", |r| &r.pid),
                    series("paper as printed", |r| &r.paper),
                ],
            )
        })
        .collect();
    Figure {
        title: "Sine tracking error from the second period on, within the motor's top speed"
            .to_string(),
        x_label: "frequency (Hz)".to_string(),
        panels,
    }
}

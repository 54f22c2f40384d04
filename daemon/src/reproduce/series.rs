//! Summaries of many steps, shared by the long runs past the paper.

use serde::Serialize;

use crate::offline::StepMetrics;

#[derive(Debug, Clone, Serialize)]
pub struct SeriesSummary {
    pub steps: usize,
    /// Steps that never settled within ±1 count before the next one.
    pub unsettled: usize,
    pub response_min_s: f64,
    pub response_median_s: f64,
    pub response_max_s: f64,
    /// max − min over the settled steps.
    pub response_spread_s: f64,
    pub overshoot_max_counts: i64,
    pub steps_with_overshoot: usize,
    pub final_error_max_abs_counts: i64,
    pub steps_with_final_error: usize,
}

impl SeriesSummary {
    pub fn of(steps: &[StepMetrics]) -> SeriesSummary {
        let mut times: Vec<f64> = steps.iter().filter_map(|s| s.response_time_s).collect();
        times.sort_by(f64::total_cmp);
        let pick = |q: f64| -> f64 {
            if times.is_empty() {
                f64::NAN
            } else {
                times[((times.len() - 1) as f64 * q).round() as usize]
            }
        };
        SeriesSummary {
            steps: steps.len(),
            unsettled: steps.len() - times.len(),
            response_min_s: pick(0.0),
            response_median_s: pick(0.5),
            response_max_s: pick(1.0),
            response_spread_s: pick(1.0) - pick(0.0),
            overshoot_max_counts: steps.iter().map(|s| s.overshoot_counts).max().unwrap_or(0),
            steps_with_overshoot: steps.iter().filter(|s| s.overshoot_counts > 0).count(),
            final_error_max_abs_counts: steps
                .iter()
                .map(|s| s.final_error_counts.abs())
                .max()
                .unwrap_or(0),
            steps_with_final_error: steps.iter().filter(|s| s.final_error_counts != 0).count(),
        }
    }
}

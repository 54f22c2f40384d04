//! The fixed-gain law the loop falls back to when the estimator fails: the
//! phase proportional to the error, within the limit. It needs no model, so
//! it cannot be poisoned by one.

/// phase = gain · error, limited to ±`phase_limit_deg`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedGainLaw {
    /// Degrees of phase per count of error.
    pub gain_deg_per_count: f64,
    pub phase_limit_deg: f64,
}

impl FixedGainLaw {
    /// The phase for an error of `error_counts` (setpoint − position).
    pub fn phase_deg(&self, error_counts: f64) -> f64 {
        (self.gain_deg_per_count * error_counts).clamp(-self.phase_limit_deg, self.phase_limit_deg)
    }
}

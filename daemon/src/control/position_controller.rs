//! What the loop needs from a position controller, so that the same loop
//! runs the self-tuning controller or a fixed-gain baseline.

use super::controller::ControlOutput;

/// Code of a fixed-gain PID in `StateSample::law` (0 and 1 are the eq. 3
/// and strict laws of the self-tuning controller).
pub const LAW_CODE_PID: u32 = 2;

/// Code of the loop's fixed-gain fallback after an estimator failure.
pub const LAW_CODE_FALLBACK: u32 = 3;

/// What a healthy estimator keeps to, checked by the loop every tick: its
/// own guards hold trace(P) at `p_trace_max` and project b0 (the input
/// gain, θ[`b0_index`]) up to `b0_min` > 0, the sign the law divides by.
/// Past them, the guards did not work and the estimate is not to be used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorBounds {
    pub p_trace_max: f64,
    pub b0_index: usize,
    pub b0_min: f64,
}

pub trait PositionController {
    /// One closed-loop tick: the phase command for this measurement.
    fn next_control_output(&mut self, position_counts: f64, setpoint_counts: f64) -> ControlOutput;

    /// A tick with the drive off: follow the motor, learn nothing.
    fn observe_without_drive(&mut self, position_counts: f64);

    /// Identified parameters to publish; none for a fixed-gain controller.
    fn theta(&self) -> &[f64] {
        &[]
    }

    fn p_trace(&self) -> f64 {
        0.0
    }

    fn estimator_resets(&self) -> u64 {
        0
    }

    /// The bounds its estimator keeps; none without an estimator.
    fn estimator_bounds(&self) -> Option<EstimatorBounds> {
        None
    }

    /// (n, m, d) of the identified model; zeros without one.
    fn model_orders(&self) -> (u32, u32, u32) {
        (0, 0, 0)
    }

    /// `StateSample::law` code.
    fn law_code(&self) -> u32;

    /// Learned dead-zone compensation, degrees (0 when not learning).
    fn dead_zone_estimate_deg(&self) -> f64 {
        0.0
    }

    /// The whole internal state, for recordings that must be re-executable;
    /// None for a controller without one worth saving.
    fn snapshot(&self) -> Option<usm_shm_schema::ControllerSnapshot> {
        None
    }
}

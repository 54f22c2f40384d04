//! What the loop needs from a position controller, so that the same loop
//! runs the self-tuning controller or a fixed-gain baseline: a tick with the
//! drive on, a tick with it off, whether its estimate may be trusted, and
//! what it has to show.

use crate::config::LiveSettings;
use crate::law::Law;
use crate::motion::Motion;
use crate::orders::ModelOrders;
use crate::rls::THETA_CAPACITY;
use crate::state::ControllerState;

/// What one tick decided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// u0(k) as the law computed it (before the phase limit).
    pub u0: f64,
    /// u(k) = φ* + Kp·u0(k), degrees, within ±phase_limit_deg.
    pub phase_deg: f64,
    /// y(k) − φᵀθ(k−1); 0 when the estimator did not run this tick.
    pub innovation: f64,
}

/// Whether the controller's estimate may drive the motor, judged by the
/// controller itself after each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Health {
    Healthy,
    /// The last step had to re-initialise the estimator.
    Reinitialised,
    /// θ or P is not finite.
    NotFinite,
    /// trace(P) past its bound, or b0 below `b0_min`: the estimator's own
    /// guards did not hold.
    PastBounds,
}

/// Which law produced the output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActiveLaw {
    SelfTuning(Law),
    Pid,
}

/// What a controller shows each tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Telemetry {
    /// θ = [-a1 … -an, b0 … bm], zero past `theta_len`.
    pub theta: [f64; THETA_CAPACITY],
    pub theta_len: usize,
    pub p_trace: f64,
    /// Times the estimator went non-finite and was re-initialised.
    pub estimator_resets: u64,
    /// (n, m, d) of the identified model; none without one.
    pub orders: Option<ModelOrders>,
    pub law: ActiveLaw,
    /// Learned dead-zone compensation, degrees (0 when not learning).
    pub dead_zone_estimate_deg: f64,
}

impl Telemetry {
    /// The telemetry of a controller without an estimator.
    pub fn fixed_gain(law: ActiveLaw) -> Telemetry {
        Telemetry {
            theta: [0.0; THETA_CAPACITY],
            theta_len: 0,
            p_trace: 0.0,
            estimator_resets: 0,
            orders: None,
            law,
            dead_zone_estimate_deg: 0.0,
        }
    }

    pub fn theta(&self) -> &[f64] {
        &self.theta[..self.theta_len]
    }
}

/// How the reference a tick steers to moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Along {
    /// Held still: the paper's setpoint.
    Held,
    /// A profiled move, which ends at `end_counts`.
    Move { end_counts: f64 },
    /// A wave, a stream or a stop: moving, with no target of its own.
    Course,
}

impl Along {
    /// How a reference doing `motion` is steered along: held at rest (a
    /// step's setpoint takes at once), a profiled move that ends at
    /// `end_counts`, or a course. The loop and a recording's re-execution
    /// both map through this, so that a recording replays bit for bit.
    pub fn of(motion: Motion, end_counts: f64) -> Along {
        match motion {
            Motion::Idle => Along::Held,
            Motion::Moving => Along::Move { end_counts },
            Motion::Tracking | Motion::Stopping => Along::Course,
        }
    }

    pub fn moving(self) -> bool {
        self != Along::Held
    }
}

pub trait PositionController {
    /// One closed-loop tick: the phase command for this measurement.
    fn step(&mut self, position_counts: f64, setpoint_counts: f64) -> ControlOutput;

    /// A tick on a reference that moves `along` a profile or a wave: the
    /// controller may feed its course forward. One without a model of the
    /// motor has no use for it.
    fn step_along(
        &mut self,
        position_counts: f64,
        setpoint_counts: f64,
        _along: Along,
    ) -> ControlOutput {
        self.step(position_counts, setpoint_counts)
    }

    /// New gains and law between two ticks (`usmctl set`); a controller
    /// without them ignores the change.
    fn retune(&mut self, _live: &LiveSettings) {}

    /// A tick with the drive off: follow the motor, learn nothing.
    fn observe(&mut self, position_counts: f64);

    /// Whether the estimate may drive, after the last step.
    fn health(&self) -> Health;

    fn telemetry(&self) -> Telemetry;

    /// The whole internal state, for recordings that must be re-executable;
    /// none for a controller without one worth saving.
    fn state(&self) -> Option<ControllerState> {
        None
    }
}

//! The controller's settings, their checks and the initial model they imply.

use thiserror::Error;

use crate::law::Law;
use crate::orders::{ModelOrders, ModelOrdersError};
use crate::rls::Vector;

/// What the estimator and the law remember of past inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum U0History {
    /// u0 = (u − φ*)/Kp of the phase actually applied: the estimator learns
    /// what the motor was driven with, so a move that spends seconds at the
    /// ±90° limit stays well identified. The default.
    #[default]
    Applied,
    /// u0 as computed, before the limit: the paper as printed. Reproduces
    /// Table 2 (n = 1 slower); on moves much longer than the paper's 35° it
    /// is slow to settle and overshoots.
    Commanded,
}

impl U0History {
    pub fn name(self) -> &'static str {
        match self {
            U0History::Applied => "applied",
            U0History::Commanded => "commanded",
        }
    }
}

/// The controller's settings, as the `[controller]` section of a file
/// writes them (every key has a default). Checked as they are read: a value
/// outside what is accepted is refused there, in words.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(remote = "Self", deny_unknown_fields, default)]
pub struct ControllerConfig {
    /// Model orders deg A, deg B and the delay d in ticks (see [`ModelOrders`]).
    pub n: usize,
    pub m: usize,
    pub d: usize,
    pub law: Law,
    /// Which u0 the estimator and the law's history see.
    pub u0_history: U0History,
    /// Dead-zone gain Kp of eq. (6).
    pub kp: f64,
    /// Control weight λ of J.
    pub lambda: f64,
    /// RLS forgetting factor ρ.
    #[serde(rename = "rho")]
    pub forgetting: f64,
    /// φ*, degrees.
    pub phase_bias_deg: f64,
    /// |u| ≤ this, degrees (the paper: 90).
    pub phase_limit_deg: f64,
    /// P0 = p0·I.
    pub p0: f64,
    /// Against wind-up at standstill: when trace(P) passes this, P is reset to P0.
    pub p_trace_max: f64,
    /// θ0 models an integrator with one pole at this value: A0 = (1 − q⁻¹)(1 − p·q⁻¹).
    pub theta0_pole: f64,
    /// b0 of θ0, counts per tick per unit of u0.
    pub theta0_b0: f64,
    /// b0 is kept at or above this (its sign is known to be positive).
    pub b0_min: f64,
    /// Learn the dead-zone online and add its inverse (see `dead_zone`).
    pub dead_zone_learning: bool,
    /// On a moving reference (a profiled move, a wave), weigh u0's
    /// departure from the input the identified model needs to follow it,
    /// rather than u0 itself (see `law`). No effect on the paper's step.
    pub feedforward: bool,
    /// On a held reference (a step), turn the drive off once the rotor would
    /// coast onto the target within its speed lag, measured from the motor
    /// (see `brake` and `lag`): the lag no longer carries it past. With
    /// dead-zone learning, moves of up to 40 counts from rest and the last
    /// count are planned in bursts and the drive is off on the target (see
    /// `short_move`). Set as the loop starts.
    pub braking: bool,
}

/// The settings that may change while the loop runs (`usmctl set`): the
/// gains and the law. The model orders, the u0 history, P0, θ0 and the
/// estimator's guards stay as the loop started.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveSettings {
    pub kp: f64,
    pub lambda: f64,
    pub forgetting: f64,
    pub phase_bias_deg: f64,
    pub phase_limit_deg: f64,
    pub law: Law,
    pub dead_zone_learning: bool,
    pub feedforward: bool,
}

impl ControllerConfig {
    pub fn live(&self) -> LiveSettings {
        LiveSettings {
            kp: self.kp,
            lambda: self.lambda,
            forgetting: self.forgetting,
            phase_bias_deg: self.phase_bias_deg,
            phase_limit_deg: self.phase_limit_deg,
            law: self.law,
            dead_zone_learning: self.dead_zone_learning,
            feedforward: self.feedforward,
        }
    }

    /// This configuration with `live` in force.
    pub fn with_live(&self, live: &LiveSettings) -> ControllerConfig {
        ControllerConfig {
            kp: live.kp,
            lambda: live.lambda,
            forgetting: live.forgetting,
            phase_bias_deg: live.phase_bias_deg,
            phase_limit_deg: live.phase_limit_deg,
            law: live.law,
            dead_zone_learning: live.dead_zone_learning,
            feedforward: live.feedforward,
            ..*self
        }
    }
}

// The derive (as `remote = "Self"`) reads the keys; this checks them.
impl<'de> serde::Deserialize<'de> for ControllerConfig {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let config = ControllerConfig::deserialize(deserializer)?;
        config
            .validate()
            .map_err(|error| serde::de::Error::custom(format_args!("in [controller]: {error}")))?;
        Ok(config)
    }
}

impl serde::Serialize for ControllerConfig {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        ControllerConfig::serialize(self, serializer)
    }
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig {
            // The paper's preferred orders.
            n: 2,
            m: 1,
            d: 1,
            law: Law::Eq3,
            u0_history: U0History::Applied,
            kp: 5.0,
            lambda: 1.0,
            forgetting: 0.99,
            phase_bias_deg: 0.0,
            phase_limit_deg: 90.0,
            p0: 1.0e3,
            p_trace_max: 1.0e5,
            theta0_pole: 0.5,
            theta0_b0: 0.1,
            b0_min: 1.0e-3,
            dead_zone_learning: true,
            feedforward: true,
            braking: true,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControllerConfigError {
    #[error(transparent)]
    Orders(#[from] ModelOrdersError),
    #[error("kp = {0} is not accepted: use a finite number > 0")]
    Kp(f64),
    #[error("lambda = {0} is not accepted: use a finite number ≥ 0")]
    Lambda(f64),
    #[error("rho = {0} is not accepted: use a forgetting factor in (0, 1]")]
    Forgetting(f64),
    #[error("phase_limit_deg = {0} is not accepted: use a value in (0, 90]")]
    PhaseLimit(f64),
    #[error("phase_bias_deg = {0} is not accepted: use a value within ±phase_limit_deg")]
    PhaseBias(f64),
    #[error("p0 = {0} is not accepted: use a finite number > 0")]
    P0(f64),
    #[error("p_trace_max = {0} is not accepted: use a finite number ≥ p0 × (n + m + 1)")]
    PTraceMax(f64),
    #[error("theta0_pole = {0} is not accepted: use a value in [0, 1)")]
    Pole(f64),
    #[error("theta0_b0 = {0} is not accepted: use a finite number ≥ b0_min")]
    B0(f64),
    #[error("b0_min = {0} is not accepted: use a finite number > 0")]
    B0Min(f64),
}

impl ControllerConfig {
    pub fn orders(&self) -> Result<ModelOrders, ModelOrdersError> {
        ModelOrders::new(self.n, self.m, self.d)
    }

    pub fn validate(&self) -> Result<(), ControllerConfigError> {
        use ControllerConfigError as E;
        let orders = self.orders()?;
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !positive(self.kp) {
            return Err(E::Kp(self.kp));
        }
        if !(self.lambda.is_finite() && self.lambda >= 0.0) {
            return Err(E::Lambda(self.lambda));
        }
        if !(self.forgetting > 0.0 && self.forgetting <= 1.0) {
            return Err(E::Forgetting(self.forgetting));
        }
        if !(self.phase_limit_deg > 0.0 && self.phase_limit_deg <= 90.0) {
            return Err(E::PhaseLimit(self.phase_limit_deg));
        }
        if !(self.phase_bias_deg.is_finite() && self.phase_bias_deg.abs() < self.phase_limit_deg) {
            return Err(E::PhaseBias(self.phase_bias_deg));
        }
        if !positive(self.p0) {
            return Err(E::P0(self.p0));
        }
        let min_trace = self.p0 * orders.theta_len() as f64;
        if !(self.p_trace_max.is_finite() && self.p_trace_max >= min_trace) {
            return Err(E::PTraceMax(self.p_trace_max));
        }
        if !(self.theta0_pole >= 0.0 && self.theta0_pole < 1.0) {
            return Err(E::Pole(self.theta0_pole));
        }
        if !positive(self.b0_min) {
            return Err(E::B0Min(self.b0_min));
        }
        if !(self.theta0_b0.is_finite() && self.theta0_b0 >= self.b0_min) {
            return Err(E::B0(self.theta0_b0));
        }
        Ok(())
    }

    /// θ0 = [-a1 … -an, b0, 0 …] of an integrator with one pole.
    pub(crate) fn theta_initial(&self) -> Vector {
        let n = self.n;
        let mut theta = Vector::zeros();
        let pole = self.theta0_pole;
        // −a_i of (1 − q⁻¹)(1 − p q⁻¹) = 1 − (1+p) q⁻¹ + p q⁻²; n = 1 keeps the integrator.
        if n == 1 {
            theta[0] = 1.0;
        } else {
            theta[0] = 1.0 + pole;
            theta[1] = -pole;
        }
        theta[n] = self.theta0_b0;
        theta
    }
}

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

/// The controller's settings, valid by construction: the `[controller]`
/// section of a file parses straight into it (through [`ControllerKeys`]),
/// and a value outside what is accepted is refused there, in words.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(try_from = "ControllerKeys", into = "ControllerKeys")]
pub struct ControllerConfig {
    pub orders: ModelOrders,
    pub law: Law,
    /// Which u0 the estimator and the law's history see.
    pub u0_history: U0History,
    /// Dead-zone gain Kp of eq. (6).
    pub kp: f64,
    /// Control weight λ of J.
    pub lambda: f64,
    /// RLS forgetting factor ρ.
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
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig {
            orders: ModelOrders::default(),
            law: Law::Eq3,
            u0_history: U0History::Applied,
            kp: 3.0,
            lambda: 1.0,
            forgetting: 0.99,
            phase_bias_deg: 0.0,
            phase_limit_deg: 90.0,
            p0: 1.0e3,
            p_trace_max: 1.0e5,
            theta0_pole: 0.5,
            theta0_b0: 0.1,
            b0_min: 1.0e-3,
            dead_zone_learning: false,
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

/// The `[controller]` keys as written in a file (`rho` is the forgetting
/// factor, `n`, `m`, `d` the model orders); every key has a default.
#[derive(Debug, Clone, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerKeys {
    pub n: usize,
    pub m: usize,
    pub d: usize,
    pub law: Law,
    pub u0_history: U0History,
    pub kp: f64,
    pub lambda: f64,
    pub rho: f64,
    pub phase_bias_deg: f64,
    pub phase_limit_deg: f64,
    pub p0: f64,
    pub p_trace_max: f64,
    pub theta0_pole: f64,
    pub theta0_b0: f64,
    pub b0_min: f64,
    pub dead_zone_learning: bool,
}

impl Default for ControllerKeys {
    fn default() -> Self {
        ControllerConfig::default().into()
    }
}

impl From<ControllerConfig> for ControllerKeys {
    fn from(c: ControllerConfig) -> ControllerKeys {
        ControllerKeys {
            n: c.orders.n(),
            m: c.orders.m(),
            d: c.orders.d(),
            law: c.law,
            u0_history: c.u0_history,
            kp: c.kp,
            lambda: c.lambda,
            rho: c.forgetting,
            phase_bias_deg: c.phase_bias_deg,
            phase_limit_deg: c.phase_limit_deg,
            p0: c.p0,
            p_trace_max: c.p_trace_max,
            theta0_pole: c.theta0_pole,
            theta0_b0: c.theta0_b0,
            b0_min: c.b0_min,
            dead_zone_learning: c.dead_zone_learning,
        }
    }
}

impl TryFrom<ControllerKeys> for ControllerConfig {
    type Error = ControllerConfigError;

    fn try_from(keys: ControllerKeys) -> Result<ControllerConfig, ControllerConfigError> {
        let config = ControllerConfig {
            orders: ModelOrders::new(keys.n, keys.m, keys.d)?,
            law: keys.law,
            u0_history: keys.u0_history,
            kp: keys.kp,
            lambda: keys.lambda,
            forgetting: keys.rho,
            phase_bias_deg: keys.phase_bias_deg,
            phase_limit_deg: keys.phase_limit_deg,
            p0: keys.p0,
            p_trace_max: keys.p_trace_max,
            theta0_pole: keys.theta0_pole,
            theta0_b0: keys.theta0_b0,
            b0_min: keys.b0_min,
            dead_zone_learning: keys.dead_zone_learning,
        };
        config.validate()?;
        Ok(config)
    }
}

impl ControllerConfig {
    pub fn validate(&self) -> Result<(), ControllerConfigError> {
        use ControllerConfigError as E;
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
        let min_trace = self.p0 * self.orders.theta_len() as f64;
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
        let n = self.orders.n();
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

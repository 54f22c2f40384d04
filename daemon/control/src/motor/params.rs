//! The simulated motor's parameters, their defaults and why, and the
//! steady-state speed curve. One place, so the daemon's `[motor]` section,
//! the offline simulator's `--plant-*` flags and the docs agree.

use serde::Deserialize;
use thiserror::Error;

#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotorParams {
    /// Speed at |φ| = 90° on a cold motor, degrees per second. Default 170:
    /// the paper's 35.28° in 0.2253 s averages 157 °/s at 51.5 kHz, a tenth
    /// of rated speed, and the loop spends most of that move at the limit.
    pub max_speed_deg_per_s: f64,
    /// Phase below which the rotor does not turn on a cold motor, degrees.
    /// Default 2.2: near the target the loop commands u ≈ Kp·e/(b0 + b1 + λ)
    /// ≈ 0.85·Kp degrees per count of error, so with Kp = 2 a 1-count error
    /// stays inside the dead-zone (the paper's stall) and with Kp = 3 it
    /// clears it with margin.
    pub dead_zone_deg: f64,
    /// Speed lag time constant τ, milliseconds. Default 2: a few ms is what
    /// USM step responses show (stator amplitude build-up ≈ 1 ms plus the
    /// rotor); 2 ms is where the paper's step ends on target with no
    /// overshoot and Kp = 2 stalls one count short.
    pub lag_ms: f64,
    /// An undriven rotor slower than this is held, degrees per second. Default 2.
    pub hold_speed_deg_per_s: f64,
    /// Encoder counts per revolution. Default 10 000 (2500 lines × 4).
    pub counts_per_rev: u32,
    /// Standard deviation of encoder read noise, counts. Default 0.
    pub encoder_noise_counts: f64,
    /// Encoder count at start. Default 0.
    pub initial_position_counts: i64,
    /// Where inside that count the rotor starts, a fraction of a count in
    /// [0, 1). Default [`MID_COUNT`]. The encoder does not show it, and a
    /// move's end depends on it (docs/reproduction.md §5).
    pub initial_fraction_of_count: f64,
    /// Seed of the noise generator. Default 1.
    pub seed: u64,
    /// Constant load as a fraction of the speed at 90° it takes away while
    /// driven, signed: positive opposes positive motion (a weight on an arm).
    /// Default 0. A driven rotor whose drive cannot beat it stalls and is held.
    pub load_fraction: f64,
    /// Stator heating and its effect on speed and dead-zone. Default off.
    pub thermal_drift: bool,
    /// Thermal time constant of the stator, seconds. Default 120.
    pub thermal_time_constant_s: f64,
    /// Temperature rise reached under continuous full drive, kelvin. Default 60.
    pub thermal_rise_full_drive_k: f64,
    /// Loss of max speed per kelvin of rise, fraction. Default 0.004 (−12 % at 30 K).
    pub speed_loss_per_k: f64,
    /// Growth of the dead-zone per kelvin of rise, fraction. Default 0.015 (+45 % at 30 K).
    pub dead_zone_growth_per_k: f64,
    /// Encoder count of the index mark, once per revolution at `index_at +
    /// k·counts_per_rev`. Default none (no index).
    pub index_at: Option<i64>,
    /// Limit switches `[NEG, POS]`, encoder counts: the negative one pressed
    /// at or below NEG, the positive one at or above POS. Default none.
    pub limits: Option<[i64; 2]>,
    /// Home switch, encoder counts: pressed at or above it (it tells which
    /// side of it the axis is on). Default none.
    pub home_switch: Option<i64>,
    /// Contact bounce after a switch changes, milliseconds: the level read
    /// is pseudo-random (seeded from `seed`) for this long. Default 0.
    pub bounce_ms: f64,
}

/// Where a simulated rotor starts inside its first count unless told:
/// mid-count, so that a resting rotor never flickers between two counts.
pub const MID_COUNT: f64 = 0.5;

/// Whether `fraction` places a rotor inside its count: in [0, 1).
pub fn is_fraction_of_count(fraction: f64) -> bool {
    (0.0..1.0).contains(&fraction)
}

/// The USR30's encoder: 2500 lines × 4 (the daemon publishes the same
/// default; a test of the daemon keeps the two equal).
pub const USR30_COUNTS_PER_REV: u32 = 10_000;

/// Positions stay within ±1e9 counts (the daemon's published limit).
pub const POSITION_LIMIT_COUNTS: i64 = 1_000_000_000;

impl Default for MotorParams {
    fn default() -> Self {
        MotorParams {
            max_speed_deg_per_s: 170.0,
            dead_zone_deg: 2.2,
            lag_ms: 2.0,
            hold_speed_deg_per_s: 2.0,
            counts_per_rev: USR30_COUNTS_PER_REV,
            encoder_noise_counts: 0.0,
            initial_position_counts: 0,
            initial_fraction_of_count: MID_COUNT,
            seed: 1,
            load_fraction: 0.0,
            thermal_drift: false,
            thermal_time_constant_s: 120.0,
            thermal_rise_full_drive_k: 60.0,
            speed_loss_per_k: 0.004,
            dead_zone_growth_per_k: 0.015,
            index_at: None,
            limits: None,
            home_switch: None,
            bounce_ms: 0.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum MotorParamsError {
    #[error("motor.max_speed_deg_per_s = {0} is not accepted: use a finite number > 0")]
    MaxSpeed(f64),
    #[error("motor.dead_zone_deg = {0} is not accepted: use a value in [0, 90)")]
    DeadZone(f64),
    #[error("motor.lag_ms = {0} is not accepted: use a finite number > 0")]
    Lag(f64),
    #[error("motor.hold_speed_deg_per_s = {0} is not accepted: use a finite number ≥ 0")]
    HoldSpeed(f64),
    #[error("motor.counts_per_rev = {0} is not accepted: use 4 or more")]
    CountsPerRev(u32),
    #[error("motor.encoder_noise_counts = {0} is not accepted: use a finite number ≥ 0")]
    Noise(f64),
    #[error("motor.initial_position_counts = {0} is not accepted: use a value within ±1e9")]
    InitialPosition(i64),
    #[error("motor.initial_fraction_of_count = {0} is not accepted: use a value in [0, 1)")]
    InitialFraction(f64),
    #[error("motor.load_fraction = {0} is not accepted: use a value in [-1, 1]")]
    Load(f64),
    #[error(
        "motor.limits = [{}, {}] is not accepted: use [NEG, POS] with NEG < POS",
        .0[0],
        .0[1]
    )]
    Limits([i64; 2]),
    #[error("motor.bounce_ms = {0} is not accepted: use a value in [0, 1000]")]
    Bounce(f64),
    #[error("motor.{key} = {value} is not accepted: use {accepted}")]
    Thermal {
        key: &'static str,
        value: f64,
        accepted: &'static str,
    },
}

impl MotorParams {
    pub fn validate(&self) -> Result<(), MotorParamsError> {
        use MotorParamsError as E;
        let non_negative = |v: f64| v.is_finite() && v >= 0.0;
        if !(self.max_speed_deg_per_s.is_finite() && self.max_speed_deg_per_s > 0.0) {
            return Err(E::MaxSpeed(self.max_speed_deg_per_s));
        }
        if !(self.dead_zone_deg >= 0.0 && self.dead_zone_deg < 90.0) {
            return Err(E::DeadZone(self.dead_zone_deg));
        }
        if !(self.lag_ms.is_finite() && self.lag_ms > 0.0) {
            return Err(E::Lag(self.lag_ms));
        }
        if !non_negative(self.hold_speed_deg_per_s) {
            return Err(E::HoldSpeed(self.hold_speed_deg_per_s));
        }
        if self.counts_per_rev < 4 {
            return Err(E::CountsPerRev(self.counts_per_rev));
        }
        if !non_negative(self.encoder_noise_counts) {
            return Err(E::Noise(self.encoder_noise_counts));
        }
        if self.initial_position_counts.abs() > POSITION_LIMIT_COUNTS {
            return Err(E::InitialPosition(self.initial_position_counts));
        }
        if !is_fraction_of_count(self.initial_fraction_of_count) {
            return Err(E::InitialFraction(self.initial_fraction_of_count));
        }
        if !(self.load_fraction.is_finite() && self.load_fraction.abs() <= 1.0) {
            return Err(E::Load(self.load_fraction));
        }
        if let Some([negative, positive]) = self.limits
            && negative >= positive
        {
            return Err(E::Limits([negative, positive]));
        }
        if !(0.0..=1000.0).contains(&self.bounce_ms) {
            return Err(E::Bounce(self.bounce_ms));
        }
        for (key, value, accepted, ok) in [
            (
                "thermal_time_constant_s",
                self.thermal_time_constant_s,
                "a finite number > 0",
                self.thermal_time_constant_s.is_finite() && self.thermal_time_constant_s > 0.0,
            ),
            (
                "thermal_rise_full_drive_k",
                self.thermal_rise_full_drive_k,
                "a value in [0, 200]",
                (0.0..=200.0).contains(&self.thermal_rise_full_drive_k),
            ),
            (
                "speed_loss_per_k",
                self.speed_loss_per_k,
                "a finite number ≥ 0 whose product with thermal_rise_full_drive_k is below 1",
                non_negative(self.speed_loss_per_k)
                    && self.speed_loss_per_k * self.thermal_rise_full_drive_k < 1.0,
            ),
            (
                "dead_zone_growth_per_k",
                self.dead_zone_growth_per_k,
                "a finite number ≥ 0",
                non_negative(self.dead_zone_growth_per_k),
            ),
        ] {
            if !ok {
                return Err(E::Thermal {
                    key,
                    value,
                    accepted,
                });
            }
        }
        Ok(())
    }

    /// Steady speed for a phase command on a cold, unloaded motor, degrees per second.
    pub fn steady_speed_deg_per_s(&self, phase_deg: f64) -> f64 {
        steady_speed(phase_deg, self.max_speed_deg_per_s, self.dead_zone_deg)
    }
}

/// v(φ) = sgn φ · ω_max · max(0, (sin|φ| − sin φ_dz)/(1 − sin φ_dz)), φ limited to ±90°.
pub fn steady_speed(phase_deg: f64, max_speed: f64, dead_zone_deg: f64) -> f64 {
    steady_speed_with_sin(phase_deg, max_speed, dead_zone_sin(dead_zone_deg))
}

/// sin φ_dz, the dead-zone's edge on the speed curve.
pub(crate) fn dead_zone_sin(dead_zone_deg: f64) -> f64 {
    dead_zone_deg.min(89.9).to_radians().sin()
}

/// [`steady_speed`] with sin φ_dz already known.
pub(crate) fn steady_speed_with_sin(phase_deg: f64, max_speed: f64, dead_zone_sin: f64) -> f64 {
    let phase = phase_deg.clamp(-90.0, 90.0);
    let abs_sin = phase.abs().to_radians().sin();
    if abs_sin <= dead_zone_sin {
        return 0.0;
    }
    phase.signum() * max_speed * (abs_sin - dead_zone_sin) / (1.0 - dead_zone_sin)
}

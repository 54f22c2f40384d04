//! A plausible travelling-wave ultrasonic motor (Shinsei USR30 class) for the
//! simulated backend and the offline simulator. Pure physics, deterministic
//! for a given seed. The model and where each parameter comes from is in
//! DESIGN.md §2; the defaults below are the first calibration.
//!
//! * phase saturation φ = sat±90°(u);
//! * steady speed with a dead-zone: v(φ) = sgn φ · ω_max ·
//!   max(0, (sin|φ| − sin φ_dz)/(1 − sin φ_dz)) (speed ∝ sin φ is what USM
//!   measurements show; below φ_dz the stator wave cannot overcome the
//!   rotor's preload friction);
//! * first-order speed lag τ·ω̇ = v(φ) − ω (stator amplitude build-up plus
//!   rotor inertia), integrated exactly;
//! * holding: an undriven rotor (v = 0) slower than `hold_speed` is clamped
//!   by the stator and stays put until the drive clears the dead-zone;
//! * a quadrature encoder that floors the angle to whole counts, with
//!   optional Gaussian read noise from a seeded generator.

use serde::Deserialize;
use thiserror::Error;

use crate::backend::DriveCommand;

#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotorParams {
    /// Speed at |φ| = 90°, degrees per second. Default 170: the paper's
    /// 35.28° in 0.2253 s averages 157 °/s at 51.5 kHz, a tenth of rated speed.
    pub max_speed_deg_per_s: f64,
    /// Phase below which the rotor does not turn, degrees. Default 2.2: near
    /// the target the loop commands u ≈ Kp·e/(b0 + b1 + λ) ≈ 0.85·Kp degrees
    /// per count of error, so with Kp = 2 a 1-count error stays inside the
    /// dead-zone (the paper's stall) and with Kp = 3 it clears it with margin.
    pub dead_zone_deg: f64,
    /// Speed lag time constant τ, milliseconds. Default 2: a few ms is what
    /// USM step responses show (stator amplitude build-up ≈ 1 ms plus the
    /// rotor); 2 ms is the value at which the paper's step ends on target with
    /// no overshoot and Kp = 2 stalls one count short.
    pub lag_ms: f64,
    /// An undriven rotor slower than this is held, degrees per second. Default 2.
    pub hold_speed_deg_per_s: f64,
    /// Encoder counts per revolution. Default 10 000 (2500 lines × 4).
    pub counts_per_rev: u32,
    /// Standard deviation of encoder read noise, counts. Default 0.
    pub encoder_noise_counts: f64,
    /// Encoder count at start. Default 0.
    pub initial_position_counts: i64,
    /// Seed of the noise generator. Default 1.
    pub seed: u64,
}

impl Default for MotorParams {
    fn default() -> Self {
        MotorParams {
            max_speed_deg_per_s: 170.0,
            dead_zone_deg: 2.2,
            lag_ms: 2.0,
            hold_speed_deg_per_s: 2.0,
            counts_per_rev: usm_shm_schema::DEFAULT_COUNTS_PER_REV,
            encoder_noise_counts: 0.0,
            initial_position_counts: 0,
            seed: 1,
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
        if self.initial_position_counts.abs() > usm_shm_schema::position::POSITION_LIMIT_COUNTS {
            return Err(E::InitialPosition(self.initial_position_counts));
        }
        Ok(())
    }

    /// Steady speed for a phase command, degrees per second.
    pub fn steady_speed_deg_per_s(&self, phase_deg: f64) -> f64 {
        let phase = phase_deg.clamp(-90.0, 90.0);
        let dead_zone_sin = self.dead_zone_deg.to_radians().sin();
        let drive = (phase.abs().to_radians().sin() - dead_zone_sin) / (1.0 - dead_zone_sin);
        phase.signum() * self.max_speed_deg_per_s * drive.max(0.0)
    }
}

#[derive(Debug, Clone)]
pub struct SimulatedMotor {
    params: MotorParams,
    /// Rotor angle, encoder counts (fractional).
    angle_counts: f64,
    /// Rotor speed, counts per second.
    speed_counts_per_s: f64,
    noise: NormalNoise,
    /// (t, e^(−t/τ)) of the last integration step.
    decay_cache: (f64, f64),
}

impl SimulatedMotor {
    pub fn new(params: MotorParams) -> Result<SimulatedMotor, MotorParamsError> {
        params.validate()?;
        Ok(SimulatedMotor {
            params,
            // Mid-count, so a rotor at rest never flickers between two counts.
            angle_counts: params.initial_position_counts as f64 + 0.5,
            speed_counts_per_s: 0.0,
            noise: NormalNoise::new(params.seed),
            decay_cache: (0.0, 1.0),
        })
    }

    pub fn params(&self) -> &MotorParams {
        &self.params
    }

    /// Integrates `dt_s` seconds under a constant drive command, exactly:
    /// ω(t) = v + (ω0 − v)·e^(−t/τ), and for an undriven rotor the moment its
    /// speed falls to the holding speed, after which it stays put.
    pub fn advance(&mut self, dt_s: f64, drive: DriveCommand) {
        if dt_s.is_nan() || dt_s <= 0.0 {
            return;
        }
        let counts_per_deg = f64::from(self.params.counts_per_rev) / 360.0;
        let target = if drive.enabled && drive.phase_deg.is_finite() {
            self.params.steady_speed_deg_per_s(drive.phase_deg) * counts_per_deg
        } else {
            0.0
        };
        let tau = self.params.lag_ms * 1e-3;
        let speed = self.speed_counts_per_s;
        let mut duration = dt_s;
        let mut held_at_end = false;
        if target == 0.0 {
            let hold = self.params.hold_speed_deg_per_s * counts_per_deg;
            if speed.abs() <= hold {
                self.speed_counts_per_s = 0.0;
                return;
            }
            // Decays as speed·e^(−t/τ): it reaches the holding speed after τ·ln(|speed|/hold).
            let until_held = if hold > 0.0 {
                tau * (speed.abs() / hold).ln()
            } else {
                f64::INFINITY
            };
            if until_held < duration {
                duration = until_held;
                held_at_end = true;
            }
        }
        let decay = self.decay(duration, tau);
        let excess = speed - target;
        self.angle_counts += target * duration + excess * tau * (1.0 - decay);
        self.speed_counts_per_s = if held_at_end {
            0.0
        } else {
            target + excess * decay
        };
    }

    /// e^(−t/τ), remembered for the last t (nearly always one period).
    fn decay(&mut self, duration: f64, tau: f64) -> f64 {
        if duration != self.decay_cache.0 {
            self.decay_cache = (duration, (-duration / tau).exp());
        }
        self.decay_cache.1
    }

    /// What the encoder reads now.
    pub fn encoder_counts(&mut self) -> i64 {
        let noise = if self.params.encoder_noise_counts > 0.0 {
            self.params.encoder_noise_counts * self.noise.sample()
        } else {
            0.0
        };
        (self.angle_counts + noise).floor() as i64
    }

    /// Rotor angle, degrees (not quantised).
    pub fn angle_deg(&self) -> f64 {
        self.angle_counts * 360.0 / f64::from(self.params.counts_per_rev)
    }

    pub fn speed_deg_per_s(&self) -> f64 {
        self.speed_counts_per_s * 360.0 / f64::from(self.params.counts_per_rev)
    }
}

/// SplitMix64 with Box–Muller: small, fast, and the same numbers everywhere.
#[derive(Debug, Clone)]
struct NormalNoise {
    state: u64,
}

impl NormalNoise {
    fn new(seed: u64) -> NormalNoise {
        NormalNoise { state: seed }
    }

    fn uniform(&mut self) -> f64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        // In (0, 1]: never 0, so the logarithm below is finite.
        ((z >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    fn sample(&mut self) -> f64 {
        let radius = (-2.0 * self.uniform().ln()).sqrt();
        radius * (core::f64::consts::TAU * self.uniform()).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn drive(phase_deg: f64) -> DriveCommand {
        DriveCommand {
            enabled: true,
            phase_deg,
        }
    }

    fn motor() -> SimulatedMotor {
        SimulatedMotor::new(MotorParams::default()).unwrap()
    }

    #[test]
    fn does_not_move_inside_the_dead_zone() {
        for phase in [-2.1, -1.0, 0.0, 0.5, 2.1, 2.2] {
            let mut m = motor();
            m.advance(2.0, drive(phase));
            assert_eq!(m.encoder_counts(), 0, "moved at φ = {phase}°");
            assert_eq!(m.speed_deg_per_s(), 0.0);
        }
    }

    #[test]
    fn reverses_with_the_sign_of_phase() {
        for phase in [3.0, 10.0, 45.0, 90.0] {
            let mut forward = motor();
            let mut backward = motor();
            forward.advance(0.1, drive(phase));
            backward.advance(0.1, drive(-phase));
            assert!(forward.encoder_counts() > 0, "φ = {phase}°");
            assert!(backward.encoder_counts() < 0, "φ = −{phase}°");
            let start = motor().angle_deg();
            let travel = (forward.angle_deg() - start) + (backward.angle_deg() - start);
            assert!(travel.abs() < 1e-9, "not symmetric: {travel}");
        }
    }

    #[test]
    fn reaches_the_steady_speed_with_the_lag() {
        let mut m = motor();
        m.advance(MotorParams::default().lag_ms * 1e-3, drive(90.0));
        // One time constant: 1 − 1/e of the final speed.
        let expected = 170.0 * (1.0 - (-1.0f64).exp());
        assert!((m.speed_deg_per_s() - expected).abs() < 1e-6);
        m.advance(0.1, drive(90.0));
        assert!((m.speed_deg_per_s() - 170.0).abs() < 1e-3);
        // Beyond 90° the phase saturates.
        assert_eq!(MotorParams::default().steady_speed_deg_per_s(120.0), 170.0);
    }

    #[test]
    fn an_undriven_rotor_stops_and_is_held() {
        let mut m = motor();
        m.advance(0.1, drive(90.0));
        m.advance(0.1, DriveCommand::OFF);
        let stopped_at = m.encoder_counts();
        assert_eq!(m.speed_deg_per_s(), 0.0);
        m.advance(10.0, drive(1.0));
        assert_eq!(m.encoder_counts(), stopped_at);
    }

    #[test]
    fn encoder_quantises_to_whole_counts() {
        let mut m = motor();
        // 0.036° is one count; 0.5 count of travel from mid-count crosses one edge.
        let mut advanced = 0;
        while m.encoder_counts() == 0 {
            m.advance(1.0e-4, drive(3.0));
            advanced += 1;
        }
        assert_eq!(m.encoder_counts(), 1);
        assert!(advanced > 1);
    }

    #[test]
    fn noise_is_deterministic_for_a_seed() {
        let params = MotorParams {
            encoder_noise_counts: 2.0,
            seed: 42,
            ..MotorParams::default()
        };
        let read = |params: MotorParams| {
            let mut m = SimulatedMotor::new(params).unwrap();
            (0..100).map(|_| m.encoder_counts()).collect::<Vec<_>>()
        };
        assert_eq!(read(params), read(params));
        assert_ne!(read(params), read(MotorParams { seed: 43, ..params }));
        assert!(read(params).iter().any(|&c| c != 0));
    }

    #[test]
    fn bad_parameters_are_refused() {
        let bad = MotorParams {
            dead_zone_deg: 95.0,
            ..MotorParams::default()
        };
        let error = SimulatedMotor::new(bad).unwrap_err().to_string();
        assert!(error.contains("dead_zone_deg = 95") && error.contains("[0, 90)"));
    }
}

//! A plausible travelling-wave ultrasonic motor (Shinsei USR30 class) for the
//! simulated backend and the offline simulator. Pure physics, deterministic
//! for a given seed. The model and where each parameter comes from is in
//! DESIGN.md §2 and docs/motor-model.md.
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
//! * optional constant load and stator heating (ω_max falls, φ_dz grows);
//! * a quadrature encoder that floors the angle to whole counts, with
//!   optional Gaussian read noise from a seeded generator;
//! * optional reference marks beside it ([`MarkSensor`]): an index once per
//!   revolution, limit and home switches, contact bounce.

mod marks;
mod noise;
mod params;
mod thermal;

pub use marks::{MarkSensor, index_crossings};
pub use noise::XorShift64;
pub use params::{
    MID_COUNT, MotorParams, MotorParamsError, POSITION_LIMIT_COUNTS, USR30_COUNTS_PER_REV,
    is_fraction_of_count, steady_speed,
};
use params::{dead_zone_sin, steady_speed_with_sin};
pub use thermal::ThermalState;

use crate::drive::DriveCommand;
use noise::NormalNoise;

#[derive(Debug, Clone)]
pub struct SimulatedMotor {
    params: MotorParams,
    /// Rotor angle, encoder counts (fractional).
    angle_counts: f64,
    /// Rotor speed, counts per second.
    speed_counts_per_s: f64,
    thermal: ThermalState,
    noise: NormalNoise,
    /// (t, e^(−t/τ)) of the last integration step.
    decay_cache: (f64, f64),
    /// (φ_dz, sin φ_dz) last used.
    dead_zone_sin_cache: (f64, f64),
}

impl SimulatedMotor {
    pub fn new(params: MotorParams) -> Result<SimulatedMotor, MotorParamsError> {
        params.validate()?;
        Ok(SimulatedMotor {
            params,
            angle_counts: params.initial_position_counts as f64 + params.initial_fraction_of_count,
            speed_counts_per_s: 0.0,
            thermal: ThermalState::default(),
            noise: NormalNoise::new(params.seed),
            decay_cache: (0.0, 1.0),
            dead_zone_sin_cache: (params.dead_zone_deg, dead_zone_sin(params.dead_zone_deg)),
        })
    }

    pub fn params(&self) -> &MotorParams {
        &self.params
    }

    /// Present max speed (°/s) and dead-zone (°), after heating.
    pub fn present_characteristic(&self) -> (f64, f64) {
        if self.params.thermal_drift {
            (
                self.thermal.max_speed(&self.params),
                self.thermal.dead_zone(&self.params),
            )
        } else {
            (self.params.max_speed_deg_per_s, self.params.dead_zone_deg)
        }
    }

    pub fn thermal(&self) -> ThermalState {
        self.thermal
    }

    /// Speed the drive holds the rotor at in steady state, counts per second
    /// (0 inside the dead-zone, or when the load wins).
    fn target_speed(&mut self, drive: DriveCommand) -> f64 {
        if !(drive.enabled && drive.phase_deg.is_finite()) {
            return 0.0;
        }
        let (max_speed, dead_zone) = self.present_characteristic();
        if dead_zone != self.dead_zone_sin_cache.0 {
            self.dead_zone_sin_cache = (dead_zone, dead_zone_sin(dead_zone));
        }
        let driven = steady_speed_with_sin(drive.phase_deg, max_speed, self.dead_zone_sin_cache.1);
        if driven == 0.0 {
            return 0.0;
        }
        let loaded = driven - self.params.load_fraction * max_speed;
        let counts_per_deg = f64::from(self.params.counts_per_rev) / 360.0;
        // A load stronger than the drive stalls the rotor; the stator holds it.
        if loaded.signum() == driven.signum() {
            loaded * counts_per_deg
        } else {
            0.0
        }
    }

    /// Integrates `dt_s` seconds under a constant drive command, exactly:
    /// ω(t) = v + (ω0 − v)·e^(−t/τ), and for an undriven rotor the moment its
    /// speed falls to the holding speed, after which it stays put.
    pub fn advance(&mut self, dt_s: f64, drive: DriveCommand) {
        if dt_s.is_nan() || dt_s <= 0.0 {
            return;
        }
        let target = self.target_speed(drive);
        if self.params.thermal_drift {
            let level = if drive.enabled && drive.phase_deg.is_finite() {
                drive.phase_deg.clamp(-90.0, 90.0).to_radians().sin().abs()
            } else {
                0.0
            };
            self.thermal.advance(&self.params, dt_s, level);
        }
        let counts_per_deg = f64::from(self.params.counts_per_rev) / 360.0;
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

    /// The rotor's angle, counts, not floored: what a model of the motor
    /// knows and the encoder does not show.
    pub fn angle_counts(&self) -> f64 {
        self.angle_counts
    }

    /// Puts the rotor at `angle_counts`, turning at `speed_counts_per_s`:
    /// for a model of the motor that the encoder's reading corrects.
    pub fn place(&mut self, angle_counts: f64, speed_counts_per_s: f64) {
        self.angle_counts = angle_counts;
        self.speed_counts_per_s = speed_counts_per_s;
    }

    /// The rotor's angle floored to whole counts: what the encoder reads
    /// without its read noise (the reference marks follow this; it draws
    /// nothing from the noise generator).
    pub fn rotor_counts(&self) -> i64 {
        self.angle_counts.floor() as i64
    }

    /// Rotor angle, degrees (not quantised).
    pub fn angle_deg(&self) -> f64 {
        self.angle_counts * 360.0 / f64::from(self.params.counts_per_rev)
    }

    pub fn speed_deg_per_s(&self) -> f64 {
        self.speed_counts_per_s * 360.0 / f64::from(self.params.counts_per_rev)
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
    fn a_load_slows_one_way_and_speeds_the_other_and_can_stall() {
        let loaded = |load_fraction, phase| {
            let mut m = SimulatedMotor::new(MotorParams {
                load_fraction,
                ..MotorParams::default()
            })
            .unwrap();
            m.advance(0.2, drive(phase));
            m.speed_deg_per_s()
        };
        let free = loaded(0.0, 45.0);
        assert!(loaded(0.2, 45.0) < free && loaded(0.2, -45.0).abs() > free);
        // 0.9 of the speed at 90° is more than the drive gives at 20°.
        assert_eq!(loaded(0.9, 20.0), 0.0);
    }

    #[test]
    fn heating_slows_the_motor_and_widens_the_dead_zone() {
        let mut m = SimulatedMotor::new(MotorParams {
            thermal_drift: true,
            ..MotorParams::default()
        })
        .unwrap();
        let cold = m.present_characteristic();
        // Ten minutes at full drive: five time constants, nearly the full 60 K.
        m.advance(600.0, drive(90.0));
        let rise = m.thermal().rise_k;
        assert!(rise > 59.0 && rise <= 60.0, "{rise}");
        let (speed, dead_zone) = m.present_characteristic();
        assert!((speed - cold.0 * (1.0 - 0.004 * rise)).abs() < 1e-9);
        assert!((dead_zone - cold.1 * (1.0 + 0.015 * rise)).abs() < 1e-9);
        // It cools when the drive is off.
        m.advance(600.0, DriveCommand::OFF);
        assert!(m.thermal().rise_k < 1.0);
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

    #[test]
    fn a_rotor_starts_where_inside_its_count_it_is_told_and_the_reading_does_not_show_it() {
        for fraction in [0.1, 0.9] {
            let m = SimulatedMotor::new(MotorParams {
                initial_position_counts: 7,
                initial_fraction_of_count: fraction,
                ..MotorParams::default()
            })
            .unwrap();
            assert_eq!(m.rotor_counts(), 7);
            assert!((m.angle_counts() - (7.0 + fraction)).abs() < 1e-12);
        }
        // The same short drive moves a rotor near the top of its count
        // into the next count, and one near the bottom not.
        let nudged = |fraction: f64| {
            let mut m = SimulatedMotor::new(MotorParams {
                initial_fraction_of_count: fraction,
                ..MotorParams::default()
            })
            .unwrap();
            m.advance(1.024e-3, drive(10.0));
            m.advance(0.1, DriveCommand::OFF);
            (m.angle_counts(), m.encoder_counts())
        };
        let (low_angle, low_reading) = nudged(0.1);
        let (high_angle, high_reading) = nudged(0.9);
        assert!((high_angle - low_angle - 0.8).abs() < 1e-9);
        assert_eq!(
            (low_reading, high_reading),
            (0, 1),
            "{low_angle} {high_angle}"
        );
        for bad in [1.0, -0.1, f64::NAN] {
            let error = SimulatedMotor::new(MotorParams {
                initial_fraction_of_count: bad,
                ..MotorParams::default()
            })
            .unwrap_err()
            .to_string();
            assert_eq!(
                error,
                format!(
                    "motor.initial_fraction_of_count = {bad} is not accepted: use a value in [0, 1)"
                )
            );
        }
    }

    #[test]
    fn bad_marks_are_refused_in_one_line() {
        for (bad, words) in [
            (
                MotorParams {
                    limits: Some([100, 100]),
                    ..MotorParams::default()
                },
                "motor.limits = [100, 100] is not accepted: use [NEG, POS] with NEG < POS",
            ),
            (
                MotorParams {
                    bounce_ms: f64::NAN,
                    ..MotorParams::default()
                },
                "motor.bounce_ms = NaN is not accepted: use a value in [0, 1000]",
            ),
            (
                MotorParams {
                    bounce_ms: 1000.5,
                    ..MotorParams::default()
                },
                "motor.bounce_ms = 1000.5",
            ),
        ] {
            let error = SimulatedMotor::new(bad).unwrap_err().to_string();
            assert!(error.contains(words) && !error.contains('\n'), "{error}");
        }
        let good = MotorParams {
            index_at: Some(-3),
            limits: Some([-10, 10]),
            home_switch: Some(0),
            bounce_ms: 1000.0,
            ..MotorParams::default()
        };
        assert_eq!(good.validate(), Ok(()));
    }
}

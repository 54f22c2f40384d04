//! A fixed-gain PID position controller, the baseline the self-tuning
//! controller is compared with: phase = Kp·e + Ki·∫e + Kd·d(−y)/dt, limited
//! to ±90°, derivative on the measurement (no kick on a new setpoint), and
//! the integral frozen while the output is saturated (no wind-up).

use thiserror::Error;

use crate::position_controller::{ActiveLaw, ControlOutput, Health, PositionController, Telemetry};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidConfig {
    /// Degrees of phase per count of error.
    pub kp: f64,
    /// Degrees of phase per count·second of integrated error.
    pub ki: f64,
    /// Degrees of phase per count/second of speed.
    pub kd: f64,
    pub phase_limit_deg: f64,
    /// Control period, seconds.
    pub period_s: f64,
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum PidConfigError {
    #[error("PID gains {0:?} are not accepted: use finite numbers ≥ 0")]
    Gains([f64; 3]),
    #[error("PID phase limit {0} is not accepted: use a value in (0, 90]")]
    Limit(f64),
    #[error("PID period {0} s is not accepted: use a finite number > 0")]
    Period(f64),
}

#[derive(Debug, Clone)]
pub struct PidController {
    config: PidConfig,
    integral: f64,
    previous_position: Option<f64>,
}

impl PidController {
    pub fn new(config: PidConfig) -> Result<PidController, PidConfigError> {
        let gains = [config.kp, config.ki, config.kd];
        if !gains.iter().all(|g| g.is_finite() && *g >= 0.0) {
            return Err(PidConfigError::Gains(gains));
        }
        if !(config.phase_limit_deg > 0.0 && config.phase_limit_deg <= 90.0) {
            return Err(PidConfigError::Limit(config.phase_limit_deg));
        }
        if !(config.period_s.is_finite() && config.period_s > 0.0) {
            return Err(PidConfigError::Period(config.period_s));
        }
        Ok(PidController {
            config,
            integral: 0.0,
            previous_position: None,
        })
    }

    pub fn config(&self) -> &PidConfig {
        &self.config
    }
}

impl PositionController for PidController {
    fn step(&mut self, position_counts: f64, setpoint_counts: f64) -> ControlOutput {
        let c = self.config;
        let error = setpoint_counts - position_counts;
        let speed = self
            .previous_position
            .map_or(0.0, |previous| (position_counts - previous) / c.period_s);
        self.previous_position = Some(position_counts);
        let unlimited = c.kp * error + c.ki * (self.integral + error * c.period_s) - c.kd * speed;
        let phase = unlimited.clamp(-c.phase_limit_deg, c.phase_limit_deg);
        // Integrate only while the output is not pinned at its limit.
        if phase == unlimited {
            self.integral += error * c.period_s;
        }
        ControlOutput {
            u0: phase,
            phase_deg: if phase.is_finite() { phase } else { 0.0 },
            innovation: 0.0,
        }
    }

    fn observe(&mut self, position_counts: f64) {
        self.previous_position = Some(position_counts);
        self.integral = 0.0;
    }

    fn health(&self) -> Health {
        Health::Healthy
    }

    fn telemetry(&self) -> Telemetry {
        Telemetry::fixed_gain(ActiveLaw::Pid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pid(kp: f64, ki: f64, kd: f64) -> PidController {
        PidController::new(PidConfig {
            kp,
            ki,
            kd,
            phase_limit_deg: 90.0,
            period_s: 1e-3,
        })
        .unwrap()
    }

    #[test]
    fn proportional_integral_and_derivative_act_as_written() {
        let mut p = pid(2.0, 0.0, 0.0);
        assert_eq!(p.step(0.0, 10.0).phase_deg, 20.0);
        let mut i = pid(0.0, 100.0, 0.0);
        i.step(0.0, 10.0);
        // Two ticks of 10 counts × 1 ms at 100 °/(count·s).
        assert!((i.step(0.0, 10.0).phase_deg - 2.0).abs() < 1e-12);
        let mut d = pid(0.0, 0.0, 0.01);
        d.step(0.0, 0.0);
        // Moving +5 counts in 1 ms = 5000 counts/s: −50°.
        assert!((d.step(5.0, 0.0).phase_deg + 50.0).abs() < 1e-9);
    }

    #[test]
    fn saturation_freezes_the_integral() {
        let mut c = pid(1.0, 1000.0, 0.0);
        for _ in 0..1000 {
            assert_eq!(c.step(0.0, 1000.0).phase_deg, 90.0);
        }
        // At the target the integral has not wound up.
        assert!(c.step(1000.0, 1000.0).phase_deg.abs() < 90.0);
    }

    #[test]
    fn bad_gains_are_refused() {
        let error = PidController::new(PidConfig {
            kp: -1.0,
            ki: 0.0,
            kd: 0.0,
            phase_limit_deg: 90.0,
            period_s: 1e-3,
        })
        .unwrap_err();
        assert!(error.to_string().contains("use finite numbers ≥ 0"));
    }
}

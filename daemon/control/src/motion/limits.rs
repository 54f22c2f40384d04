//! The limits a move is planned within, in encoder counts and seconds.

use thiserror::Error;

/// Speed, acceleration and (optionally) jerk limits of one move. Without a
/// jerk limit the move is a trapezoid: the acceleration steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionLimits {
    pub velocity_counts_per_s: f64,
    pub acceleration_counts_per_s2: f64,
    pub jerk_counts_per_s3: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum MotionLimitsError {
    #[error("the {name} limit {value} is not accepted: use a positive, finite number")]
    NotPositive { name: &'static str, value: f64 },
}

impl MotionLimits {
    /// Limits whose every value is positive and finite.
    pub fn new(
        velocity_counts_per_s: f64,
        acceleration_counts_per_s2: f64,
        jerk_counts_per_s3: Option<f64>,
    ) -> Result<MotionLimits, MotionLimitsError> {
        let check = |name: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(value)
            } else {
                Err(MotionLimitsError::NotPositive { name, value })
            }
        };
        Ok(MotionLimits {
            velocity_counts_per_s: check("velocity", velocity_counts_per_s)?,
            acceleration_counts_per_s2: check("acceleration", acceleration_counts_per_s2)?,
            jerk_counts_per_s3: jerk_counts_per_s3
                .map(|jerk| check("jerk", jerk))
                .transpose()?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_must_be_positive_and_finite() {
        assert!(MotionLimits::new(1.0, 2.0, None).is_ok());
        assert!(MotionLimits::new(1.0, 2.0, Some(3.0)).is_ok());
        for (velocity, acceleration, jerk) in [
            (-1.0, 2.0, None),
            (0.0, 2.0, None),
            (f64::NAN, 2.0, None),
            (1.0, f64::INFINITY, None),
            (1.0, 2.0, Some(-3.0)),
        ] {
            let error = MotionLimits::new(velocity, acceleration, jerk).unwrap_err();
            assert!(error.to_string().contains("positive, finite"), "{error}");
        }
    }
}

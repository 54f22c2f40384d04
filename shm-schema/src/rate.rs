//! Rates with units, as an operator types them for a profiled move:
//! `50deg/s`, `500deg/s2` (or `/s^2`, `/s²`), `20000deg/s3`, and their
//! conversion to counts per second to the power of their order.

use thiserror::Error;

use crate::position::{Position, PositionError, PositionUnit};

/// Which derivative of the position a rate limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RateKind {
    Velocity,
    Acceleration,
    Jerk,
}

impl RateKind {
    pub fn name(self) -> &'static str {
        match self {
            RateKind::Velocity => "velocity",
            RateKind::Acceleration => "acceleration",
            RateKind::Jerk => "jerk",
        }
    }

    /// The forms accepted, for error messages.
    pub fn accepted_forms(self) -> &'static str {
        match self {
            RateKind::Velocity => {
                "a positive number with a unit per second: 50deg/s, 0.1rev/s, 1000counts/s"
            }
            RateKind::Acceleration => {
                "a positive number with a unit per second squared: 500deg/s2, 500deg/s^2, 500deg/s²"
            }
            RateKind::Jerk => {
                "a positive number with a unit per second cubed: 20000deg/s3, 20000deg/s^3, 20000deg/s³"
            }
        }
    }

    fn suffixes(self) -> &'static [&'static str] {
        match self {
            RateKind::Velocity => &["/s"],
            RateKind::Acceleration => &["/s2", "/s^2", "/s²"],
            RateKind::Jerk => &["/s3", "/s^3", "/s³"],
        }
    }
}

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum RateError {
    #[error("{kind} '{input}' is not accepted: expected {forms}", kind = .kind.name(), forms = .kind.accepted_forms())]
    Malformed { kind: RateKind, input: String },
    #[error("{kind} '{input}' is not a finite number: expected {forms}", kind = .kind.name(), forms = .kind.accepted_forms())]
    NotFinite { kind: RateKind, input: String },
    #[error("{kind} '{input}' is not positive: expected {forms}", kind = .kind.name(), forms = .kind.accepted_forms())]
    NotPositive { kind: RateKind, input: String },
}

/// A positive, finite rate with the unit of its numerator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rate {
    pub value: f64,
    pub unit: PositionUnit,
}

impl Rate {
    pub fn parse(kind: RateKind, input: &str) -> Result<Rate, RateError> {
        let text = input.trim();
        let malformed = || RateError::Malformed {
            kind,
            input: input.to_string(),
        };
        let numerator = kind
            .suffixes()
            .iter()
            .find_map(|suffix| text.strip_suffix(suffix))
            .ok_or_else(malformed)?;
        let position = Position::parse_number_and_unit(numerator).map_err(|error| match error {
            PositionError::NotFinite(_) => RateError::NotFinite {
                kind,
                input: input.to_string(),
            },
            _ => malformed(),
        })?;
        if position.value <= 0.0 {
            return Err(RateError::NotPositive {
                kind,
                input: input.to_string(),
            });
        }
        Ok(Rate {
            value: position.value,
            unit: position.unit,
        })
    }

    /// Counts per second (squared, cubed) for the given encoder resolution.
    pub fn to_counts(self, counts_per_rev: u32) -> f64 {
        self.value * self.unit.counts_per_unit(counts_per_rev)
    }
}

impl core::fmt::Display for Rate {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}{}", self.value, self.unit.symbol())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_parse_with_their_units() {
        let velocity = Rate::parse(RateKind::Velocity, "50deg/s").unwrap();
        assert!((velocity.to_counts(10_000) - 50.0 * 10_000.0 / 360.0).abs() < 1e-9);
        for text in ["500deg/s2", "500deg/s^2", "500 deg/s²"] {
            let rate = Rate::parse(RateKind::Acceleration, text).unwrap();
            assert_eq!((rate.value, rate.unit), (500.0, PositionUnit::Degrees));
        }
        let jerk = Rate::parse(RateKind::Jerk, "2rev/s3").unwrap();
        assert_eq!(jerk.to_counts(10_000), 20_000.0);
        assert_eq!(
            Rate::parse(RateKind::Velocity, "1.5counts/s")
                .unwrap()
                .to_counts(10_000),
            1.5
        );
    }

    #[test]
    fn bad_rates_are_refused_in_words() {
        for (kind, text, words) in [
            (RateKind::Velocity, "-5deg/s", "not positive"),
            (RateKind::Velocity, "0deg/s", "not positive"),
            (RateKind::Velocity, "nandeg/s", "not a finite number"),
            (RateKind::Velocity, "50/s", "not accepted"),
            (RateKind::Velocity, "50deg", "not accepted"),
            (RateKind::Velocity, "50deg/s2", "not accepted"),
            (RateKind::Acceleration, "500deg/s", "not accepted"),
            (RateKind::Jerk, "fast", "not accepted"),
        ] {
            let error = Rate::parse(kind, text).unwrap_err().to_string();
            assert!(error.contains(words), "{text}: {error}");
            assert!(error.contains("expected"), "{text}: {error}");
        }
    }
}

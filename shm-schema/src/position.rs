//! Positions with units, as an operator types them (`36deg`, `-0.5rev`,
//! `1000counts`), and their conversion to encoder counts.

use crate::wire::wire_enum;
use thiserror::Error;

/// Largest setpoint magnitude the daemon accepts, counts (100 000 revolutions
/// at 10 000 counts/rev): far beyond any stage, small enough that f64
/// arithmetic on counts stays exact.
pub const POSITION_LIMIT_COUNTS: i64 = 1_000_000_000;

/// The forms accepted on the command line, for error messages.
pub const ACCEPTED_FORMS: &str =
    "a number with a unit: 36deg, 36°, 0.628rad, 0.1rev, 1000counts or 1000cnt";

wire_enum! {
    pub enum PositionUnit {
        Counts = 0,
        Degrees = 1,
        Radians = 2,
        Revolutions = 3,
    }
}

impl PositionUnit {
    pub fn symbol(self) -> &'static str {
        match self {
            PositionUnit::Counts => "counts",
            PositionUnit::Degrees => "deg",
            PositionUnit::Radians => "rad",
            PositionUnit::Revolutions => "rev",
        }
    }

    /// The unit a symbol names ("counts", "cnt", "deg", "°", "rad", "rev"; any case).
    pub fn from_symbol(symbol: &str) -> Option<PositionUnit> {
        match symbol.to_lowercase().as_str() {
            "counts" | "count" | "cnt" => Some(PositionUnit::Counts),
            "deg" | "°" => Some(PositionUnit::Degrees),
            "rad" => Some(PositionUnit::Radians),
            "rev" => Some(PositionUnit::Revolutions),
            _ => None,
        }
    }

    /// Encoder counts in one of this unit.
    pub fn counts_per_unit(self, counts_per_rev: u32) -> f64 {
        self.revolutions_per_unit(counts_per_rev) * f64::from(counts_per_rev)
    }

    /// Revolutions per one of this unit, given the encoder resolution.
    fn revolutions_per_unit(self, counts_per_rev: u32) -> f64 {
        match self {
            PositionUnit::Counts => 1.0 / f64::from(counts_per_rev),
            PositionUnit::Degrees => 1.0 / 360.0,
            PositionUnit::Radians => 1.0 / core::f64::consts::TAU,
            PositionUnit::Revolutions => 1.0,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum PositionError {
    #[error("empty position; expected {ACCEPTED_FORMS}")]
    Empty,
    #[error("'{0}' has no unit; expected {ACCEPTED_FORMS}")]
    MissingUnit(String),
    #[error("'{input}' has unknown unit '{unit}'; expected {ACCEPTED_FORMS}")]
    UnknownUnit { input: String, unit: String },
    #[error("'{0}' does not start with a number; expected {ACCEPTED_FORMS}")]
    BadNumber(String),
    #[error("'{0}' is not a finite number; expected {ACCEPTED_FORMS}")]
    NotFinite(String),
    #[error("'{0}' is not a whole number of counts; expected {ACCEPTED_FORMS}")]
    NotWholeCounts(String),
    #[error("'{0}' is outside ±{POSITION_LIMIT_COUNTS} counts")]
    OutOfRange(String),
}

/// A finite number with a unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Position {
    pub value: f64,
    pub unit: PositionUnit,
}

impl Position {
    /// Parses `<number><unit>`, with optional spaces between. A bare number is
    /// refused: the unit is what keeps `36` from meaning 36 counts to one
    /// person and 36° to another.
    pub fn parse(input: &str) -> Result<Position, PositionError> {
        let position = Position::parse_number_and_unit(input)?;
        position
            .to_counts(crate::DEFAULT_COUNTS_PER_REV)
            .map_err(|error| match error {
                PositionError::NotWholeCounts(_) => {
                    PositionError::NotWholeCounts(input.to_string())
                }
                _ => PositionError::OutOfRange(input.to_string()),
            })?;
        Ok(position)
    }

    /// A finite number and a known unit, without the range checks of a
    /// position (rates share this).
    pub(crate) fn parse_number_and_unit(input: &str) -> Result<Position, PositionError> {
        let text = input.trim();
        if text.is_empty() {
            return Err(PositionError::Empty);
        }
        let split = text
            .char_indices()
            .find(|&(_, c)| !(c.is_ascii_digit() || matches!(c, '+' | '-' | '.' | 'e' | 'E')))
            .map_or(text.len(), |(index, _)| index);
        // `e` may begin a unit name as well as an exponent; a number never ends in one.
        let (mut number, mut unit) = text.split_at(split);
        while number.ends_with(['e', 'E']) {
            let cut = number.len() - 1;
            (number, unit) = text.split_at(cut);
        }
        let unit = unit.trim();
        let lowered = text.to_ascii_lowercase();
        if [
            "nan",
            "inf",
            "+inf",
            "-inf",
            "infinity",
            "+infinity",
            "-infinity",
        ]
        .iter()
        .any(|word| lowered.starts_with(word))
        {
            return Err(PositionError::NotFinite(input.to_string()));
        }
        if number.is_empty() {
            return Err(PositionError::BadNumber(input.to_string()));
        }
        let value: f64 = number
            .parse()
            .map_err(|_| PositionError::BadNumber(input.to_string()))?;
        if !value.is_finite() {
            return Err(PositionError::NotFinite(input.to_string()));
        }
        if unit.is_empty() {
            return Err(PositionError::MissingUnit(input.to_string()));
        }
        let unit = PositionUnit::from_symbol(unit).ok_or_else(|| PositionError::UnknownUnit {
            input: input.to_string(),
            unit: unit.to_string(),
        })?;
        Ok(Position { value, unit })
    }

    /// The nearest encoder count; counts themselves must be whole.
    pub fn to_counts(self, counts_per_rev: u32) -> Result<i64, PositionError> {
        if !self.value.is_finite() {
            return Err(PositionError::NotFinite(self.to_string()));
        }
        let counts = match self.unit {
            PositionUnit::Counts => {
                if self.value.fract() != 0.0 {
                    return Err(PositionError::NotWholeCounts(self.to_string()));
                }
                self.value
            }
            unit => {
                let revolutions = self.value * unit.revolutions_per_unit(counts_per_rev);
                (revolutions * f64::from(counts_per_rev)).round()
            }
        };
        if counts.abs() > POSITION_LIMIT_COUNTS as f64 {
            return Err(PositionError::OutOfRange(self.to_string()));
        }
        Ok(counts as i64)
    }
}

impl core::fmt::Display for Position {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}{}", self.value, self.unit.symbol())
    }
}

/// Degrees for a count, given the encoder resolution.
pub fn counts_to_deg(counts: i64, counts_per_rev: u32) -> f64 {
    counts as f64 * 360.0 / f64::from(counts_per_rev.max(1))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn counts(text: &str) -> i64 {
        Position::parse(text)
            .and_then(|p| p.to_counts(10_000))
            .unwrap_or_else(|e| panic!("{text}: {e}"))
    }

    #[test]
    fn accepted_forms_convert_to_counts() {
        assert_eq!(counts("36deg"), 1000);
        assert_eq!(counts("36°"), 1000);
        assert_eq!(counts("36 deg"), 1000);
        assert_eq!(counts("0.72deg"), 20);
        assert_eq!(counts("-36deg"), -1000);
        assert_eq!(counts("+1rev"), 10_000);
        assert_eq!(counts("0.1rev"), 1000);
        assert_eq!(counts("3.141592653589793rad"), 5000);
        assert_eq!(counts("1000counts"), 1000);
        assert_eq!(counts("1000cnt"), 1000);
        assert_eq!(counts("36DEG"), 1000);
        assert_eq!(counts("1e3cnt"), 1000);
        assert_eq!(counts("2.5e1deg"), 694);
    }

    #[test]
    fn refused_forms_say_what_is_accepted() {
        for (input, expected) in [
            ("36", "has no unit"),
            ("36furlongs", "unknown unit 'furlongs'"),
            ("nan", "not a finite number"),
            ("NaNdeg", "not a finite number"),
            ("infdeg", "not a finite number"),
            ("-infdeg", "not a finite number"),
            ("1e999deg", "not a finite number"),
            ("deg", "does not start with a number"),
            ("", "empty position"),
            ("1.5counts", "not a whole number"),
            ("1e12cnt", "outside"),
            ("1..2deg", "does not start with a number"),
        ] {
            let error = Position::parse(input).expect_err(input).to_string();
            assert!(error.contains(expected), "{input}: {error}");
            if !matches!(input, "1e12cnt") {
                assert!(
                    error.contains("36deg"),
                    "{input}: {error} lists no accepted form"
                );
            }
        }
    }

    #[test]
    fn degrees_of_counts() {
        assert!((counts_to_deg(1000, 10_000) - 36.0).abs() < 1e-12);
        assert!((counts_to_deg(-20, 10_000) + 0.72).abs() < 1e-12);
    }
}

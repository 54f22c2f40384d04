//! Text the command-line tools share: error words and durations.

use core::time::Duration;

/// Folds a rendered clap error into the one line an operator gets: the
/// error with what is accepted (`[possible values: …]`, tips), without the
/// usage block and the "try --help" footer.
pub fn one_line_error(rendered: &str) -> String {
    let line = rendered
        .lines()
        .map(str::trim)
        .filter(|line| !line.is_empty())
        .take_while(|line| !line.starts_with("Usage:") && !line.starts_with("For more information"))
        .collect::<Vec<_>>()
        .join(" ");
    let line = line.strip_prefix("error: ").unwrap_or(&line).to_string();
    if line.is_empty() {
        "bad command line; see --help".to_string()
    } else {
        line
    }
}

/// `10s`, `1.5s`, `500ms`; a bare number is seconds (up to 24 h).
pub fn parse_duration(text: &str) -> Result<Duration, String> {
    let trimmed = text.trim();
    let (number, scale) = if let Some(ms) = trimmed.strip_suffix("ms") {
        (ms, 1e-3)
    } else if let Some(s) = trimmed.strip_suffix('s') {
        (s, 1.0)
    } else {
        (trimmed, 1.0)
    };
    match number.trim().parse::<f64>() {
        Ok(value) if value.is_finite() && value >= 0.0 && value * scale <= 86_400.0 => {
            Ok(Duration::from_secs_f64(value * scale))
        }
        _ => Err(format!(
            "'{text}' is not a duration: use seconds or milliseconds such as 10s, 1.5s or 500ms (up to 24 h)"
        )),
    }
}

/// A position with a unit, as clap's value parser (`36deg`, `1000counts`).
pub fn parse_position(text: &str) -> Result<crate::Position, String> {
    crate::Position::parse(text).map_err(|error| error.to_string())
}

/// A speed with its unit (`50deg/s`), as clap's value parser.
pub fn parse_velocity(text: &str) -> Result<crate::Rate, String> {
    crate::Rate::parse(crate::RateKind::Velocity, text).map_err(|error| error.to_string())
}

/// An acceleration with its unit (`500deg/s2`), as clap's value parser.
pub fn parse_acceleration(text: &str) -> Result<crate::Rate, String> {
    crate::Rate::parse(crate::RateKind::Acceleration, text).map_err(|error| error.to_string())
}

/// A jerk with its unit (`20000deg/s3`), as clap's value parser.
pub fn parse_jerk(text: &str) -> Result<crate::Rate, String> {
    crate::Rate::parse(crate::RateKind::Jerk, text).map_err(|error| error.to_string())
}

/// The frequencies a wave may have (the daemon refuses others).
pub const WAVE_FREQUENCY_HZ: std::ops::RangeInclusive<f64> = 0.01..=50.0;

/// A wave's frequency: a number and Hz (`1Hz`, `0.5hz`, `2 Hz`), 0.01 to 50 Hz.
/// A homing method by name (`usmctl home --method`, Python's `axis.home`).
pub fn parse_homing_method(text: &str) -> Result<crate::HomingMethod, String> {
    crate::HomingMethod::from_name(text).ok_or_else(|| {
        format!(
            "'{text}' is not a homing method: use one of {}",
            crate::HomingMethod::NAMES
        )
    })
}

pub fn parse_frequency(text: &str) -> Result<f64, String> {
    let trimmed = text.trim();
    let number = trimmed
        .len()
        .checked_sub(2)
        .filter(|&at| trimmed.is_char_boundary(at) && trimmed[at..].eq_ignore_ascii_case("hz"))
        .map(|at| trimmed[..at].trim());
    match number.map(str::parse::<f64>) {
        Some(Ok(value)) if WAVE_FREQUENCY_HZ.contains(&value) => Ok(value),
        _ => Err(format!(
            "'{text}' is not a wave frequency: use a number and Hz from {} to {} Hz, such as 1Hz or 0.5hz",
            WAVE_FREQUENCY_HZ.start(),
            WAVE_FREQUENCY_HZ.end()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frequencies() {
        assert_eq!(parse_frequency("1Hz"), Ok(1.0));
        assert_eq!(parse_frequency("0.5hz"), Ok(0.5));
        assert_eq!(parse_frequency("2 Hz"), Ok(2.0));
        for bad in [
            "", "1", "Hz", "-1Hz", "nanHz", "0Hz", "100Hz", "1kHz", "1°Hz",
        ] {
            assert!(parse_frequency(bad).unwrap_err().contains("1Hz"), "{bad}");
        }
    }

    #[test]
    fn durations() {
        assert_eq!(parse_duration("10s"), Ok(Duration::from_secs(10)));
        assert_eq!(parse_duration("500ms"), Ok(Duration::from_millis(500)));
        assert_eq!(parse_duration("1.5"), Ok(Duration::from_millis(1500)));
        for bad in ["", "abc", "-1s", "nan", "1e9s", "10 min"] {
            assert!(parse_duration(bad).unwrap_err().contains("10s"), "{bad}");
        }
    }

    #[test]
    fn folds_clap_errors() {
        let rendered = "error: invalid value 'fpga' for '--backend <KIND>'\n  [possible values: sim]\n\nFor more information, try '--help'.\n";
        assert_eq!(
            one_line_error(rendered),
            "invalid value 'fpga' for '--backend <KIND>' [possible values: sim]"
        );
        let rendered = "error: unexpected argument '--foo' found\n\n  tip: to pass '--foo' as a value, use '-- --foo'\n\nUsage: usmctl status [OPTIONS]\n\nFor more information, try '--help'.\n";
        assert_eq!(
            one_line_error(rendered),
            "unexpected argument '--foo' found tip: to pass '--foo' as a value, use '-- --foo'"
        );
    }
}

/// An error and its causes as one line, outermost first, each cause's words
/// once: a layer whose words already stand in the line (a wrapper that
/// repeats its cause) adds nothing, and once the root cause is said, the
/// generic layers between (mcap's "I/O error from writing") are left out.
/// What every usm binary prints.
pub fn error_line(error: &(dyn std::error::Error + 'static)) -> String {
    let mut causes = Vec::new();
    let mut cause = error.source();
    while let Some(error) = cause {
        causes.push(error.to_string());
        cause = error.source();
    }
    let root = causes.last();
    let mut line = error.to_string();
    for words in &causes {
        if root.is_some_and(|root| line.contains(root.as_str())) {
            break;
        }
        if !line.contains(words.as_str()) {
            line.push_str(": ");
            line.push_str(words);
        }
    }
    one_line_error(&line)
}

#[cfg(test)]
mod error_line_tests {
    use super::error_line;

    #[derive(Debug, thiserror::Error)]
    enum Outer {
        #[error("cannot write run.mcap: {0}")]
        Repeats(#[source] std::io::Error),
        #[error("cannot write run.mcap")]
        Hides(#[source] std::io::Error),
        #[error("cannot write run.mcap: {}", .0.0)]
        NamesTheRoot(#[source] Generic),
        #[error("cannot write run.mcap")]
        Layered(#[source] Generic),
    }

    /// A library's layer between: generic words over the real cause.
    #[derive(Debug, thiserror::Error)]
    #[error("I/O error from writing, or reading a compression stream")]
    struct Generic(#[source] std::io::Error);

    #[test]
    fn each_cause_is_said_once() {
        let full = || std::io::Error::other("No space left on device");
        assert_eq!(
            error_line(&Outer::Repeats(full())),
            "cannot write run.mcap: No space left on device"
        );
        assert_eq!(
            error_line(&Outer::Hides(full())),
            "cannot write run.mcap: No space left on device"
        );
        // The root named on top: the generic layer adds nothing.
        assert_eq!(
            error_line(&Outer::NamesTheRoot(Generic(full()))),
            "cannot write run.mcap: No space left on device"
        );
        // Not named: every layer, outermost first.
        assert_eq!(
            error_line(&Outer::Layered(Generic(full()))),
            "cannot write run.mcap: I/O error from writing, or reading a compression stream: No space left on device"
        );
    }
}

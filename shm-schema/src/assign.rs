//! `key=value` assignments onto a configuration section, as `usmctl set`
//! and `usmctl replay --what-if --set` take them: the section is
//! serialised with every key, the values replace their keys, and the
//! section is read back, so a value is checked with the config file's own
//! words.

use serde::Serialize;
use serde::de::DeserializeOwned;
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum AssignError {
    #[error("'{0}' is not an assignment: use KEY=VALUE, e.g. kp=4")]
    NotKeyValue(String),
    #[error("unknown key '{key}'; use one of {known}")]
    UnknownKey { key: String, known: String },
    #[error("{0}")]
    Rejected(String),
}

/// Splits `key=value`, both trimmed.
pub fn split_assignment(assignment: &str) -> Result<(&str, &str), AssignError> {
    assignment
        .split_once('=')
        .map(|(key, value)| (key.trim(), value.trim()))
        .filter(|(key, value)| !key.is_empty() && !value.is_empty())
        .ok_or_else(|| AssignError::NotKeyValue(assignment.to_string()))
}

/// `current` with each `(key, value)` in force. A value is read as JSON
/// (`4`, `true`), or else taken as a string (`strict`).
pub fn assign<T: Serialize + DeserializeOwned>(
    current: &T,
    assignments: &[(&str, &str)],
) -> Result<T, AssignError> {
    let mut section = match serde_json::to_value(current) {
        Ok(serde_json::Value::Object(section)) => section,
        other => {
            return Err(AssignError::Rejected(format!(
                "cannot list the section's keys: {other:?}"
            )));
        }
    };
    for (key, text) in assignments {
        if !section.contains_key(*key) {
            let known: Vec<&str> = section.keys().map(String::as_str).collect();
            return Err(AssignError::UnknownKey {
                key: key.to_string(),
                known: known.join(", "),
            });
        }
        let parsed = serde_json::from_str(text)
            .unwrap_or_else(|_| serde_json::Value::String(text.to_string()));
        section.insert(key.to_string(), parsed);
    }
    serde_json::from_value(serde_json::Value::Object(section))
        .map_err(|error| AssignError::Rejected(error.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, Serialize, serde::Deserialize)]
    struct Section {
        kp: f64,
        name: String,
    }

    #[test]
    fn values_replace_their_keys_and_others_are_refused() {
        let section = Section {
            kp: 3.0,
            name: "eq3".into(),
        };
        let changed = assign(&section, &[("kp", "4"), ("name", "strict")]).unwrap();
        assert_eq!(
            changed,
            Section {
                kp: 4.0,
                name: "strict".into()
            }
        );
        assert!(matches!(
            assign(&section, &[("ki", "1")]),
            Err(AssignError::UnknownKey { .. })
        ));
        assert!(matches!(
            assign(&section, &[("kp", "fast")]),
            Err(AssignError::Rejected(_))
        ));
        assert_eq!(split_assignment(" kp = 4 "), Ok(("kp", "4")));
        assert!(split_assignment("kp").is_err());
        assert!(split_assignment("=4").is_err());
    }
}

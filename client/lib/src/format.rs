//! How a state sample reads to a person and to a program.

use serde_json::{Value, json};
use usm_shm_schema::homing::switch_bits;
use usm_shm_schema::position::counts_to_deg;
use usm_shm_schema::{
    FaultCode, HomingFailure, HomingPhase, LawCode, Mode, MotionCode, StateSample,
};

pub fn mode_name(sample: &StateSample) -> String {
    match sample.mode() {
        Some(mode) => mode.name().to_string(),
        None => format!("unknown({})", sample.mode),
    }
}

pub fn fault_words(sample: &StateSample) -> String {
    match sample.fault() {
        Some(FaultCode::None) => "none".to_string(),
        Some(fault) => fault.describe().to_string(),
        None => format!("unknown fault code {}", sample.fault_code),
    }
}

pub fn law_name(sample: &StateSample) -> &'static str {
    LawCode::from_code(sample.law).map_or("unknown", LawCode::name)
}

pub fn deg(counts: i64, sample: &StateSample) -> f64 {
    counts_to_deg(counts, sample.counts_per_rev)
}

/// Degrees for a fractional count (a reference, a speed in counts/s).
pub fn deg_f64(counts: f64, sample: &StateSample) -> f64 {
    counts * 360.0 / f64::from(sample.counts_per_rev.max(1))
}

pub fn motion_name(sample: &StateSample) -> &'static str {
    MotionCode::from_code(sample.motion).map_or("unknown", MotionCode::name)
}

pub fn homing_name(sample: &StateSample) -> &'static str {
    HomingPhase::from_code(sample.homing).map_or("unknown", HomingPhase::name)
}

/// The last homing's failure in words, None if it succeeded (or none ran).
pub fn homing_failure_words(sample: &StateSample) -> Option<String> {
    match sample.homing_failure() {
        Some(HomingFailure::None) => None,
        Some(failure) => Some(failure.describe().to_string()),
        None => Some(format!("unknown reason code {}", sample.homing_failure)),
    }
}

/// The pressed switches and the limits being escaped, in words.
pub fn switches_text(sample: &StateSample) -> String {
    let names = [
        (switch_bits::LIMIT_NEGATIVE, "negative limit pressed"),
        (switch_bits::LIMIT_POSITIVE, "positive limit pressed"),
        (switch_bits::HOME, "home switch pressed"),
        (
            switch_bits::ESCAPING_NEGATIVE,
            "escaping the negative limit",
        ),
        (
            switch_bits::ESCAPING_POSITIVE,
            "escaping the positive limit",
        ),
    ];
    let on: Vec<&str> = names
        .iter()
        .filter(|(bit, _)| sample.switches & bit != 0)
        .map(|(_, name)| *name)
        .collect();
    if on.is_empty() {
        "none".to_string()
    } else {
        on.join(", ")
    }
}

/// `status --json`: one object, units in the key names.
pub fn to_json(instance: &str, sample: &StateSample) -> Value {
    json!({
        "instance": instance,
        "schema_version": sample.schema_version,
        "seq": sample.seq,
        "tick": sample.tick,
        "timestamp_ns": sample.timestamp_ns,
        "mode": mode_name(sample),
        "fault": fault_words(sample),
        "fault_code": sample.fault_code,
        "position_counts": sample.position_counts,
        "position_deg": deg(sample.position_counts, sample),
        "setpoint_counts": sample.setpoint_counts,
        "setpoint_deg": deg(sample.setpoint_counts, sample),
        "error_counts": sample.error_counts,
        "reference_counts": sample.reference_counts,
        "reference_deg": deg_f64(sample.reference_counts, sample),
        "reference_velocity_counts_per_s": sample.reference_velocity_counts_per_s,
        "reference_velocity_deg_per_s": deg_f64(sample.reference_velocity_counts_per_s, sample),
        "motion": motion_name(sample),
        "on_target": sample.is_on_target(),
        "stream_dry_count": sample.stream_dry_count,
        "referenced": sample.is_referenced(),
        "homing": homing_name(sample),
        "homing_failure": homing_failure_words(sample),
        "homing_attempts": sample.homing_attempts,
        "position_offset_counts": sample.position_offset_counts,
        "switches": switches_text(sample),
        "limit_negative": sample.switches & switch_bits::LIMIT_NEGATIVE != 0,
        "limit_positive": sample.switches & switch_bits::LIMIT_POSITIVE != 0,
        "home_switch": sample.switches & switch_bits::HOME != 0,
        "u0": sample.u0,
        "phase_deg": sample.phase_deg,
        "model": {"n": sample.model_n, "m": sample.model_m, "d": sample.model_d},
        "law": law_name(sample),
        "theta": sample.theta(),
        "p_trace": sample.p_trace,
        "innovation": sample.innovation,
        "estimator_resets": sample.estimator_resets,
        "dead_zone_estimate_deg": sample.dead_zone_estimate_deg,
        "samples_dropped": sample.samples_dropped,
        "wakeup_latency_us": f64::from(sample.wakeup_latency_ns) / 1e3,
        "exec_time_us": f64::from(sample.exec_time_ns) / 1e3,
        "period_us": f64::from(sample.period_ns) / 1e3,
        "overruns": sample.overruns,
        "counts_per_rev": sample.counts_per_rev,
        "last_command_id": sample.last_command_id,
    })
}

fn theta_text(sample: &StateSample) -> String {
    let n = sample.model_n as usize;
    sample
        .theta()
        .iter()
        .enumerate()
        .map(|(i, value)| {
            if i < n {
                format!("a{}={:+.4}", i + 1, -value)
            } else {
                format!("b{}={:+.4}", i - n, value)
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// `status`: a few aligned lines.
pub fn to_text(instance: &str, sample: &StateSample) -> String {
    let mode = mode_name(sample);
    let fault = if sample.mode() == Some(Mode::Fault) {
        format!("  fault: {}", fault_words(sample))
    } else {
        String::new()
    };
    format!(
        "instance {instance}   mode {mode}{fault}   seq {}\n\
         position  {:>10} counts  {:>10.3}°\n\
         setpoint  {:>10} counts  {:>10.3}°\n\
         error     {:>10} counts\n\
         reference {:>10.2} counts  {:>10.3}°   {:.2}°/s   {}{}\n\
         homing    {}   homing {}{}   switches {}\n\
         phase     {:>10.2}°        u0 {:.4}\n\
         model     n={} m={} d={} law {}   {}\n\
         estimator trace(P) {:.3e}   innovation {:+.3} counts   resets {}   dead-zone comp {:.2}°\n\
         timing    wake-up {:.1} µs   exec {:.1} µs   period {:.3} ms   overruns {}",
        sample.seq,
        sample.position_counts,
        deg(sample.position_counts, sample),
        sample.setpoint_counts,
        deg(sample.setpoint_counts, sample),
        sample.error_counts,
        sample.reference_counts,
        deg_f64(sample.reference_counts, sample),
        deg_f64(sample.reference_velocity_counts_per_s, sample),
        motion_name(sample),
        if sample.is_on_target() {
            "   on target"
        } else {
            ""
        },
        if sample.is_referenced() {
            "referenced"
        } else {
            "not referenced"
        },
        homing_name(sample),
        homing_failure_words(sample)
            .map_or(String::new(), |words| format!(" (last failed: {words})")),
        switches_text(sample),
        sample.phase_deg,
        sample.u0,
        sample.model_n,
        sample.model_m,
        sample.model_d,
        law_name(sample),
        theta_text(sample),
        sample.p_trace,
        sample.innovation,
        sample.estimator_resets,
        sample.dead_zone_estimate_deg,
        f64::from(sample.wakeup_latency_ns) / 1e3,
        f64::from(sample.exec_time_ns) / 1e3,
        f64::from(sample.period_ns) / 1e6,
        sample.overruns,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_has_the_documented_keys_and_units() {
        let sample = StateSample {
            position_counts: 1000,
            setpoint_counts: 1000,
            theta_len: 4,
            model_n: 2,
            theta: [1.5, -0.5, 0.03, 0.07, 0.0, 0.0, 0.0, 0.0],
            mode: Mode::Enabled.code(),
            ..StateSample::default()
        };
        let value = to_json("x", &sample);
        for key in [
            "seq",
            "position_counts",
            "position_deg",
            "setpoint_counts",
            "setpoint_deg",
            "phase_deg",
            "mode",
            "motion",
            "on_target",
            "stream_dry_count",
            "referenced",
            "homing",
            "reference_counts",
            "theta",
            "overruns",
        ] {
            assert!(value.get(key).is_some(), "missing {key}");
        }
        assert_eq!(value["position_deg"], 36.0);
        assert_eq!(value["mode"], "enabled");
        assert_eq!(value["theta"].as_array().map(Vec::len), Some(4));
        let text = to_text("x", &sample);
        assert!(
            text.contains("a1=-1.5000") && text.contains("b0=+0.0300"),
            "{text}"
        );
    }
}

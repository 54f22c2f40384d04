//! Re-executes a recording through the controller code: from the first
//! controller snapshot on, every recorded input (encoder position, setpoint,
//! mode) goes through a fresh controller restored from that snapshot, and
//! every recorded output must come out bit for bit (u0, phase, θ, trace(P),
//! innovation, the dead-zone estimate, and each later snapshot whole).
//!
//! `what_if` runs the same inputs through a changed configuration. That is
//! open-loop: the recorded motor did not see the changed phase, so it says
//! how this controller's outputs would have differed, not how the motor
//! would have moved.

use serde::Serialize;
use thiserror::Error;
use usm_shm_schema::assign::{assign, split_assignment};
use usm_shm_schema::{ControllerSnapshot, Mode, StateSample};

use usm_control::{
    Along, ControlOutput, ControllerConfig, ControllerConfigError, SelfTuningController,
};

use crate::reader::Recording;
use crate::snapshot::{live_settings, motion_of, to_snapshot, to_state};

#[derive(Debug, Error)]
pub enum VerifyError {
    #[error("{0} holds no configuration of the daemon, so it cannot be re-executed")]
    NoConfig(String),
    #[error("{path}: its recorded configuration is not usable: {cause}")]
    BadConfig {
        path: String,
        #[source]
        cause: serde_json::Error,
    },
    #[error(transparent)]
    Controller(#[from] ControllerConfigError),
    #[error(
        "{0} holds no controller snapshot to start from (the daemon sends one a second: record for longer than a second)"
    )]
    NoSnapshot(String),
    #[error(
        "{path}: sample {seq} is missing (recorded {before} then {after}); re-execution needs every tick from the snapshot on"
    )]
    Gap {
        path: String,
        seq: u64,
        before: u64,
        after: u64,
    },
    #[error("--set {0}: {1}")]
    BadOverride(String, String),
}

/// The first output that did not come out as recorded.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Difference {
    pub seq: u64,
    pub tick: u64,
    pub field: String,
    pub recorded: f64,
    pub recomputed: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VerifyReport {
    /// seq of the snapshot re-execution started from.
    pub start_seq: u64,
    /// Ticks recorded before it (not re-executed).
    pub ticks_before_start: u64,
    pub ticks_checked: u64,
    pub snapshots_checked: u64,
    pub first_difference: Option<Difference>,
}

impl VerifyReport {
    pub fn reproduced(&self) -> bool {
        self.first_difference.is_none()
    }
}

/// What re-execution needs of the daemon's recorded configuration: its
/// `[controller]` section (the rest configures the daemon, not the law).
#[derive(serde::Deserialize)]
struct RecordedConfig {
    #[serde(default)]
    controller: ControllerConfig,
}

fn recorded_config(recording: &Recording) -> Result<ControllerConfig, VerifyError> {
    let json = recording
        .config_json()
        .ok_or_else(|| VerifyError::NoConfig(recording.path.clone()))?;
    serde_json::from_str::<RecordedConfig>(json)
        .map(|recorded| recorded.controller)
        .map_err(|cause| VerifyError::BadConfig {
            path: recording.path.clone(),
            cause,
        })
}

/// The first snapshot whose tick is in the recording, and where it is.
fn starting_point(recording: &Recording) -> Result<(ControllerSnapshot, usize), VerifyError> {
    recording
        .snapshots
        .iter()
        .find_map(|(_, _, snapshot)| {
            let index = recording
                .states
                .iter()
                .position(|(_, _, s)| s.seq == snapshot.seq)?;
            Some((*snapshot, index))
        })
        .ok_or_else(|| VerifyError::NoSnapshot(recording.path.clone()))
}

/// What the law was fed: the reference d ticks ahead, which schema 1
/// did not record (its loop fed the setpoint, with no profiles).
fn law_target_counts(sample: &StateSample) -> f64 {
    // Schema 3 keeps it in the encoder's counts, as the controller saw it.
    if sample.schema_version >= 2 {
        sample.reference_ahead_counts
    } else {
        sample.setpoint_counts as f64
    }
}

/// Drives the controller with one recorded tick; returns what it computed
/// (None when the drive was off and the controller only observed).
fn drive(controller: &mut SelfTuningController, sample: &StateSample) -> Option<ControlOutput> {
    // The controller runs in the encoder's counts; homing's offset is the
    // operator's (0 before schema 3).
    let position = sample
        .position_counts
        .saturating_sub(sample.position_offset_counts) as f64;
    if sample.mode() == Some(Mode::Enabled) {
        // As the loop told it: a move's end is its target (the setpoint).
        let end_counts = sample
            .setpoint_counts
            .saturating_sub(sample.position_offset_counts) as f64;
        let along = sample
            .motion()
            .map_or(Along::Held, |code| Along::of(motion_of(code), end_counts));
        Some(controller.next_control_output_along(position, law_target_counts(sample), along))
    } else {
        controller.observe_without_drive(position);
        None
    }
}

/// The recorded outputs of a tick beside the recomputed ones.
fn compare(
    sample: &StateSample,
    output: Option<ControlOutput>,
    controller: &SelfTuningController,
) -> Option<Difference> {
    let differ = |field: &str, recorded: f64, recomputed: f64| {
        (recorded.to_bits() != recomputed.to_bits()).then(|| Difference {
            seq: sample.seq,
            tick: sample.tick,
            field: field.to_string(),
            recorded,
            recomputed,
        })
    };
    let (u0, phase, innovation) =
        output.map_or((0.0, 0.0, 0.0), |o| (o.u0, o.phase_deg, o.innovation));
    let mut checks = vec![
        ("u0", sample.u0, u0),
        ("phase_deg", sample.phase_deg, phase),
        ("innovation", sample.innovation, innovation),
        ("p_trace", sample.p_trace, controller.p_trace()),
        (
            "dead_zone_estimate_deg",
            sample.dead_zone_estimate_deg,
            controller.dead_zone_estimate_deg(),
        ),
    ];
    let theta_names = [
        "theta[0]", "theta[1]", "theta[2]", "theta[3]", "theta[4]", "theta[5]", "theta[6]",
        "theta[7]",
    ];
    for (i, value) in controller.theta().iter().enumerate() {
        checks.push((theta_names[i], sample.theta[i], *value));
    }
    checks
        .into_iter()
        .find_map(|(field, recorded, recomputed)| differ(field, recorded, recomputed))
}

fn compare_snapshot(
    recorded: &ControllerSnapshot,
    controller: &SelfTuningController,
    sample: &StateSample,
) -> Option<Difference> {
    let recomputed = to_snapshot(&controller.state(), recorded.tick, recorded.seq);
    (recomputed != *recorded).then(|| Difference {
        seq: sample.seq,
        tick: sample.tick,
        field: "controller snapshot".to_string(),
        recorded: recorded.covariance.iter().flatten().sum(),
        recomputed: recomputed.covariance.iter().flatten().sum(),
    })
}

pub fn verify(recording: &Recording) -> Result<VerifyReport, VerifyError> {
    let config = recorded_config(recording)?;
    let (snapshot, start) = starting_point(recording)?;
    let mut controller = SelfTuningController::new(config)?;
    controller.restore(&to_state(&snapshot));
    let mut report = VerifyReport {
        start_seq: snapshot.seq,
        ticks_before_start: start as u64,
        ticks_checked: 0,
        snapshots_checked: 0,
        first_difference: None,
    };
    let mut snapshots = recording
        .snapshots
        .iter()
        .map(|(_, _, s)| s)
        .filter(|s| s.seq > snapshot.seq)
        .peekable();
    let mut previous = recording.states[start].2.seq;
    for (_, _, sample) in &recording.states[start + 1..] {
        if sample.seq != previous + 1 {
            return Err(VerifyError::Gap {
                path: recording.path.clone(),
                seq: previous + 1,
                before: previous,
                after: sample.seq,
            });
        }
        previous = sample.seq;
        // `usmctl set` changed the gains before this tick: the loop emitted
        // a snapshot after it, which holds them.
        if let Some(next) = snapshots.peek()
            && next.seq == sample.seq
        {
            let live = live_settings(next);
            if live != controller.config().live() {
                controller.retune(&live);
            }
        }
        let output = drive(&mut controller, sample);
        report.ticks_checked += 1;
        if let Some(difference) = compare(sample, output, &controller) {
            report.first_difference = Some(difference);
            return Ok(report);
        }
        while let Some(recorded) = snapshots.next_if(|s| s.seq <= sample.seq) {
            if recorded.seq == sample.seq {
                report.snapshots_checked += 1;
                if let Some(difference) = compare_snapshot(recorded, &controller, sample) {
                    report.first_difference = Some(difference);
                    return Ok(report);
                }
            }
        }
    }
    Ok(report)
}

/// How outputs would differ with a changed configuration (open-loop).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WhatIf {
    pub overrides: Vec<String>,
    pub ticks: u64,
    pub max_abs_phase_difference_deg: f64,
    pub mean_abs_phase_difference_deg: f64,
    /// Ticks where the phase differs by more than 1°.
    pub ticks_phase_differs_over_1deg: u64,
    pub max_abs_u0_difference: f64,
    /// θ at the end, recorded and recomputed.
    pub theta_recorded_end: Vec<f64>,
    pub theta_what_if_end: Vec<f64>,
    /// True when the changed configuration started from θ0 (model orders
    /// changed) instead of the recorded snapshot.
    pub started_fresh: bool,
}

/// Applies `key=value` pairs to the recorded `[controller]` section.
fn changed_config(
    recorded: ControllerConfig,
    overrides: &[String],
) -> Result<ControllerConfig, VerifyError> {
    let pairs = overrides
        .iter()
        .map(|assignment| {
            split_assignment(assignment)
                .map_err(|error| VerifyError::BadOverride(assignment.clone(), error.to_string()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    assign(&recorded, &pairs)
        .map_err(|error| VerifyError::BadOverride(overrides.join(" "), error.to_string()))
}

pub fn what_if(recording: &Recording, overrides: &[String]) -> Result<WhatIf, VerifyError> {
    let recorded = recorded_config(recording)?;
    let config = changed_config(recorded, overrides)?;
    let (snapshot, start) = starting_point(recording)?;
    let mut controller = SelfTuningController::new(config)?;
    let same_orders = (recorded.n, recorded.m, recorded.d) == (config.n, config.m, config.d);
    if same_orders {
        controller.restore(&to_state(&snapshot));
        // The snapshot's gains are the recording's; the what-if's are these.
        controller.retune(&config.live());
    }
    let (mut max_phase, mut sum_phase, mut over, mut max_u0, mut ticks) =
        (0.0f64, 0.0, 0u64, 0.0f64, 0u64);
    for (_, _, sample) in &recording.states[start + 1..] {
        let output = drive(&mut controller, sample);
        let (u0, phase) = output.map_or((0.0, 0.0), |o| (o.u0, o.phase_deg));
        let difference = (phase - sample.phase_deg).abs();
        max_phase = max_phase.max(difference);
        sum_phase += difference;
        over += u64::from(difference > 1.0);
        max_u0 = max_u0.max((u0 - sample.u0).abs());
        ticks += 1;
    }
    let theta_recorded_end = recording
        .states
        .last()
        .map(|(_, _, s)| s.theta().to_vec())
        .unwrap_or_default();
    Ok(WhatIf {
        overrides: overrides.to_vec(),
        ticks,
        max_abs_phase_difference_deg: max_phase,
        mean_abs_phase_difference_deg: if ticks > 0 {
            sum_phase / ticks as f64
        } else {
            0.0
        },
        ticks_phase_differs_over_1deg: over,
        max_abs_u0_difference: max_u0,
        theta_recorded_end,
        theta_what_if_end: controller.theta().to_vec(),
        started_fresh: !same_orders,
    })
}

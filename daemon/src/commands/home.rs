//! Validation of `usmctl home` and of what homing changes for every other
//! command: absolute targets wait for the reference where `[homing]
//! required`, nothing but `stop` reaches a homing axis, and an axis on a
//! tripped limit switch takes only moves away from it.

use usm_shm_schema::homing::switch_bits;
use usm_shm_schema::{CommandKind, CommandRequest, HomingMethod, Mode, RejectReason};

use super::{CommandRules, Refusal, at_most};
use crate::homing::{HomingConfig, HomingPlan};
use crate::loop_body::LoopCommand;

/// What `[homing]` and the backend say, for the command server.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HomingRules {
    pub config: HomingConfig,
    /// Absolute targets are refused until the axis is referenced.
    pub required: bool,
    /// The backend has an index latch and switch inputs.
    pub available: bool,
}

impl Default for HomingRules {
    fn default() -> Self {
        HomingRules {
            config: HomingConfig::default(),
            required: false,
            available: true,
        }
    }
}

/// The referencing side of the axis as its newest state sample shows it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AxisView {
    pub position_counts: i64,
    pub referenced: bool,
    pub homing: bool,
    /// [`switch_bits`].
    pub switches: u32,
}

impl AxisView {
    pub fn from_sample(sample: &usm_shm_schema::StateSample) -> AxisView {
        AxisView {
            position_counts: sample.position_counts,
            referenced: sample.is_referenced(),
            homing: sample.homing != 0,
            switches: sample.switches,
        }
    }

    fn escaping(&self) -> bool {
        switch_bits::escaping(self.switches)
    }
}

impl CommandRules {
    /// What homing refuses of a request before its own checks: anything
    /// but stop and disable while homing, absolute targets before homing.
    pub(super) fn check_referencing(
        &self,
        kind: CommandKind,
        request: &CommandRequest,
        axis: &AxisView,
    ) -> Result<(), Refusal> {
        use CommandKind::*;
        let moves = matches!(
            kind,
            SetpointAbsolute
                | SetpointRelative
                | MoveAbsolute
                | MoveRelative
                | Track
                | TrackStream
                | Home
        );
        if axis.homing && moves {
            return Err(RejectReason::Homing.into());
        }
        let absolute = match kind {
            SetpointAbsolute | MoveAbsolute | TrackStream => true,
            Track => request.offset_given != 0,
            _ => false,
        };
        if absolute && self.homing.required && !axis.referenced {
            return Err(RejectReason::NotReferenced.into());
        }
        if matches!(kind, Track | TrackStream) && axis.escaping() {
            return Err(RejectReason::IntoLimitSwitch.into());
        }
        Ok(())
    }

    /// A target (operator counts) towards a limit being escaped is refused.
    pub(super) fn check_away_from_limit(
        &self,
        target_counts: i64,
        axis: &AxisView,
    ) -> Result<(), Refusal> {
        if switch_bits::blocks(
            axis.switches,
            target_counts as f64,
            axis.position_counts as f64,
        ) {
            return Err(RejectReason::IntoLimitSwitch.into());
        }
        Ok(())
    }

    /// `usmctl home`: the method (0: `[homing] method`), the search speed
    /// (0: `[homing] search_velocity_deg_per_s`) within `[motion]`, and a
    /// mode it can run in.
    pub(super) fn home(
        &self,
        request: &CommandRequest,
        mode: Mode,
        id: u64,
    ) -> Result<LoopCommand, Refusal> {
        let config = &self.homing.config;
        let method = if request.method == 0 {
            config.method.method()
        } else {
            HomingMethod::from_code(request.method).ok_or(RejectReason::UnknownHomingMethod)?
        };
        match (method, mode) {
            (_, Mode::Fault) => return Err(RejectReason::InFault.into()),
            (HomingMethod::Here, _) => {}
            (_, Mode::Disabled) => return Err(RejectReason::DriveDisabled.into()),
            (_, Mode::Enabled) => {}
        }
        if method != HomingMethod::Here && !self.homing.available {
            return Err(RejectReason::HomingUnavailable.into());
        }
        let counts_per_deg = f64::from(self.counts_per_rev) / 360.0;
        let max = self.moves.velocity_max_counts_per_s;
        let above = RejectReason::VelocityAboveLimit;
        let search_counts =
            match self.rate_counts(request.velocity, request.velocity_unit, max, above)? {
                Some(counts) => counts,
                None => at_most(
                    config.search_velocity_deg_per_s * counts_per_deg,
                    max,
                    above,
                )?,
            };
        let latch_counts = at_most(config.latch_velocity_deg_per_s * counts_per_deg, max, above)?;
        let profile = |velocity: f64| usm_control::motion::MotionLimits {
            velocity_counts_per_s: velocity,
            ..self.moves.default
        };
        Ok(LoopCommand::Home {
            id,
            plan: HomingPlan {
                method,
                search: profile(search_counts),
                latch: profile(latch_counts.min(search_counts)),
                search_range_counts: config.search_range_deg * counts_per_deg,
                index_direction: config.direction.sign(),
                offset_counts: config.offset_counts,
            },
        })
    }
}

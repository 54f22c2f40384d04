//! The state sample `usmd` publishes once per control tick.

use crate::wire::wire_enum;
use iceoryx2::prelude::ZeroCopySend;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Room for θ = [-a1 … -an, b0 … bm] with n ≤ 4 and m ≤ 3.
pub const THETA_CAPACITY: usize = 8;

wire_enum! {
    /// Operating mode of the loop, as published in [`StateSample::mode`].
    pub enum Mode {
        /// Drive off, phase 0; setpoints are refused.
        Disabled = 0,
        /// Closed-loop position control.
        Enabled = 1,
        /// Drive off after a fault; see [`StateSample::fault_code`].
        Fault = 2,
    }
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::Disabled => "disabled",
            Mode::Enabled => "enabled",
            Mode::Fault => "fault",
        }
    }
}

wire_enum! {
    /// What the reference is doing, as published in [`StateSample::motion`].
    pub enum MotionCode {
        /// At rest (also right after a step setpoint, which it takes at once).
        Idle = 0,
        /// A profiled move is under way.
        Moving = 1,
        /// Following a waveform or a streamed trajectory.
        Tracking = 2,
        /// Slowing to rest after `stop`.
        Stopping = 3,
    }
}

impl MotionCode {
    pub fn name(self) -> &'static str {
        match self {
            MotionCode::Idle => "idle",
            MotionCode::Moving => "moving",
            MotionCode::Tracking => "tracking",
            MotionCode::Stopping => "stopping",
        }
    }
}

wire_enum! {
    /// The law that computed a tick's phase, as published in [`StateSample::law`].
    pub enum LawCode {
        /// The self-tuning controller with the paper's eq. (3).
        Eq3 = 0,
        /// The self-tuning controller with the strict minimiser of J.
        Strict = 1,
        /// A fixed-gain PID (the baseline the reproduction compares with).
        Pid = 2,
        /// The loop's fixed-gain fallback after an estimator failure.
        Fallback = 3,
    }
}

impl LawCode {
    pub fn name(self) -> &'static str {
        match self {
            LawCode::Eq3 => "eq3",
            LawCode::Strict => "strict",
            LawCode::Pid => "pid",
            LawCode::Fallback => "fixed-gain fallback",
        }
    }
}

wire_enum! {
    /// Why the loop left closed-loop control, as published in
    /// [`StateSample::fault_code`].
    pub enum FaultCode {
        None = 0,
        /// The backend failed to read the encoder or write the drive.
        Backend = 1,
        /// The hardware watchdog tripped: the loop stopped kicking it.
        Watchdog = 2,
        /// The encoder interface reported a fault.
        Encoder = 3,
        /// The power stage reported a fault.
        Drive = 4,
        /// The fault / emergency-stop line is asserted.
        EmergencyStop = 5,
        /// The position left the soft limits while enabled.
        SoftLimit = 6,
        /// At full drive, the position error did not shrink for the configured time.
        FollowingError = 7,
        /// Driven hard, the encoder did not count for the configured time.
        EncoderStalled = 8,
        /// The encoder count changed by more than the motor can move in the time.
        EncoderJump = 9,
        /// The loop missed too many consecutive deadlines.
        Overruns = 10,
        /// The estimator failed (θ or P not finite, trace(P) past its bound, b0's
        /// sign lost) with `estimator_fault = "trip"`.
        Estimator = 11,
        /// The negative limit switch was hit.
        LimitNegative = 12,
        /// The positive limit switch was hit.
        LimitPositive = 13,
    }
}

impl FaultCode {
    pub fn describe(self) -> &'static str {
        match self {
            FaultCode::None => "no fault",
            FaultCode::Backend => "the motor backend failed to read the encoder or write the drive",
            FaultCode::Watchdog => {
                "the hardware watchdog tripped (the loop stopped kicking it) and turned the drive off"
            }
            FaultCode::Encoder => "the encoder interface reported a fault",
            FaultCode::Drive => "the power stage reported a fault",
            FaultCode::EmergencyStop => "the fault / emergency-stop line is asserted",
            FaultCode::SoftLimit => {
                "the position left the soft limits ([supervisor] min/max_position_counts)"
            }
            FaultCode::FollowingError => {
                "following error: at full drive the position error stopped shrinking (motor blocked or overloaded?)"
            }
            FaultCode::EncoderStalled => {
                "no encoder counts while driven hard (encoder disconnected or motor blocked?)"
            }
            FaultCode::EncoderJump => {
                "the encoder count jumped further than the motor can move (encoder or wiring fault?)"
            }
            FaultCode::Overruns => {
                "the control loop missed too many consecutive deadlines ([supervisor] max_missed_periods)"
            }
            FaultCode::Estimator => {
                "the estimator failed (θ or P not finite, trace(P) past its bound, or b0's sign lost) and [supervisor] estimator_fault = \"trip\""
            }
            FaultCode::LimitNegative => {
                "limit switch: the negative limit switch was hit (after reset, only moves towards positive are taken)"
            }
            FaultCode::LimitPositive => {
                "limit switch: the positive limit switch was hit (after reset, only moves towards negative are taken)"
            }
        }
    }
}

/// One control tick, published every 1.024 ms.
///
/// Fields are ordered widest first so the layout has no hidden padding.
/// A field a recording of an older schema lacks reads as its default.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize, JsonSchema)]
#[serde(default)]
#[repr(C)]
#[type_name("usm.v6.StateSample")]
pub struct StateSample {
    /// Grows by one per published sample; a gap means a subscriber missed samples.
    pub seq: u64,
    /// Index of the control period this tick belongs to (skipped periods count).
    pub tick: u64,
    /// CLOCK_MONOTONIC time of this tick's deadline, nanoseconds.
    pub timestamp_ns: u64,
    /// The target: where a step or a move ends.
    pub setpoint_counts: i64,
    pub position_counts: i64,
    /// setpoint − position.
    pub error_counts: i64,
    /// The reference the controller tracks this tick, counts (fractional
    /// during a move; the setpoint once it has arrived).
    pub reference_counts: f64,
    pub reference_velocity_counts_per_s: f64,
    /// w(k+d): the reference d ticks ahead, which the law steered y(k+d)
    /// to; what re-executing a recording feeds the controller. Unlike the
    /// other positions it is in the encoder's own counts, as the controller
    /// saw it: `position_counts − position_offset_counts` coordinates.
    pub reference_ahead_counts: f64,
    /// Controller output u0 before the dead-zone gain and the phase limit.
    pub u0: f64,
    /// Phase difference written to the drive, degrees (0 when the drive is off).
    pub phase_deg: f64,
    /// Identified θ = [-a1 … -an, b0 … bm]; the first `theta_len` entries are valid.
    pub theta: [f64; THETA_CAPACITY],
    /// Trace of the RLS covariance P.
    pub p_trace: f64,
    /// Prediction error y(k) − φᵀ(k)θ(k−1) of this tick, counts.
    pub innovation: f64,
    /// Deadline misses since the loop started.
    pub overruns: u64,
    /// Id of the newest command the loop has applied (0 before any).
    pub last_command_id: u64,
    /// Times the estimator started again from θ0: it went non-finite, or
    /// its estimate drifted off any motor's model (not a fault).
    pub estimator_resets: u64,
    /// Samples the loop could not hand to the publisher (its queue was full);
    /// they also show as gaps in `seq`.
    pub samples_dropped: u64,
    /// Learned dead-zone compensation added to the phase, degrees (0 unless learning).
    pub dead_zone_estimate_deg: f64,
    /// What homing added to the encoder's counts: every position here
    /// (but `reference_ahead_counts`) is encoder counts + this.
    pub position_offset_counts: i64,
    /// How late this tick woke after its deadline, nanoseconds.
    pub wakeup_latency_ns: u32,
    /// Time from wake-up to publishing this sample, nanoseconds.
    pub exec_time_ns: u32,
    pub period_ns: u32,
    pub counts_per_rev: u32,
    pub schema_version: u32,
    /// [`Mode`] code.
    pub mode: u32,
    /// [`FaultCode`] code.
    pub fault_code: u32,
    pub theta_len: u32,
    pub model_n: u32,
    pub model_m: u32,
    pub model_d: u32,
    /// 0 = eq. (3) as printed, 1 = strict minimiser of J, 2 = fixed-gain PID.
    pub law: u32,
    /// [`MotionCode`] code.
    pub motion: u32,
    /// 1 when the reference is at rest and |target − position| has stayed
    /// within `[motion] on_target_window_counts` for `on_target_settle_ms`.
    pub on_target: u32,
    /// A streamed trajectory ran dry (no point came in time) and the
    /// reference holds its last point: the number of times so far.
    pub stream_dry_count: u32,
    /// 1 once homing has set the position from a reference mark.
    pub referenced: u32,
    /// [`crate::HomingPhase`] code.
    pub homing: u32,
    /// [`crate::HomingFailure`] code of the last attempt (`None` if it succeeded).
    pub homing_failure: u32,
    /// Homing attempts finished so far, successful or not.
    pub homing_attempts: u32,
    /// [`crate::homing::switch_bits`].
    pub switches: u32,
}

impl Default for StateSample {
    fn default() -> Self {
        StateSample {
            seq: 0,
            tick: 0,
            timestamp_ns: 0,
            setpoint_counts: 0,
            position_counts: 0,
            error_counts: 0,
            reference_counts: 0.0,
            reference_velocity_counts_per_s: 0.0,
            reference_ahead_counts: 0.0,
            u0: 0.0,
            phase_deg: 0.0,
            theta: [0.0; THETA_CAPACITY],
            p_trace: 0.0,
            innovation: 0.0,
            overruns: 0,
            last_command_id: 0,
            estimator_resets: 0,
            samples_dropped: 0,
            dead_zone_estimate_deg: 0.0,
            position_offset_counts: 0,
            wakeup_latency_ns: 0,
            exec_time_ns: 0,
            period_ns: 0,
            counts_per_rev: crate::DEFAULT_COUNTS_PER_REV,
            schema_version: crate::SCHEMA_VERSION,
            mode: Mode::Disabled.code(),
            fault_code: FaultCode::None.code(),
            theta_len: 0,
            model_n: 0,
            model_m: 0,
            model_d: 0,
            law: 0,
            motion: MotionCode::Idle.code(),
            on_target: 0,
            stream_dry_count: 0,
            referenced: 0,
            homing: 0,
            homing_failure: 0,
            homing_attempts: 0,
            switches: 0,
        }
    }
}

impl StateSample {
    /// The valid part of θ.
    pub fn theta(&self) -> &[f64] {
        let len = (self.theta_len as usize).min(THETA_CAPACITY);
        &self.theta[..len]
    }

    pub fn mode(&self) -> Option<Mode> {
        Mode::from_code(self.mode)
    }

    pub fn fault(&self) -> Option<FaultCode> {
        FaultCode::from_code(self.fault_code)
    }

    pub fn motion(&self) -> Option<MotionCode> {
        MotionCode::from_code(self.motion)
    }

    pub fn is_on_target(&self) -> bool {
        self.on_target != 0
    }

    pub fn is_referenced(&self) -> bool {
        self.referenced != 0
    }

    pub fn homing(&self) -> Option<crate::HomingPhase> {
        crate::HomingPhase::from_code(self.homing)
    }

    pub fn homing_failure(&self) -> Option<crate::HomingFailure> {
        crate::HomingFailure::from_code(self.homing_failure)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_has_no_padding() {
        // 19 eight-byte fields + 8 θ entries + 20 four-byte fields.
        assert_eq!(core::mem::size_of::<StateSample>(), 19 * 8 + 8 * 8 + 20 * 4);
        assert_eq!(core::mem::align_of::<StateSample>(), 8);
    }

    #[test]
    fn codes_round_trip() {
        for mode in [Mode::Disabled, Mode::Enabled, Mode::Fault] {
            assert_eq!(Mode::from_code(mode.code()), Some(mode));
        }
        assert_eq!(Mode::from_code(7), None);
        assert_eq!(FaultCode::from_code(1), Some(FaultCode::Backend));
        assert_eq!(FaultCode::from_code(99), None);
    }

    #[test]
    fn theta_slice_is_clamped() {
        let sample = StateSample {
            theta_len: 99,
            ..StateSample::default()
        };
        assert_eq!(sample.theta().len(), THETA_CAPACITY);
    }
}

//! Validation of a wave request (`usmctl track`): its shape, amplitude,
//! frequency and duration, its peak speed and acceleration against
//! `[motion]`, and the whole wave inside the soft limits; and of the start
//! of a streamed trajectory (`usmctl track file`), whose points the
//! command thread checks as they come (`ipc::command_server::stream`).

use usm_control::motion::{StreamPoint, WaveShape, Waveform};
use usm_shm_schema::position::Position;
use usm_shm_schema::{CommandRequest, PositionUnit, RejectReason, WaveformCode};

use super::{CommandRules, Refusal, position_counts};
use crate::loop_body::LoopCommand;

// The frequencies a wave may have, Hz: at least ~20 ticks a cycle at the
// 1.024 ms period.
use usm_shm_schema::cli::WAVE_FREQUENCY_HZ as FREQUENCY_HZ;

impl CommandRules {
    /// A wave about `offset` (else the present target `setpoint_counts`),
    /// approached and let go of within the default move limits.
    pub(super) fn track(
        &self,
        request: &CommandRequest,
        setpoint_counts: i64,
        id: u64,
    ) -> Result<LoopCommand, Refusal> {
        let shape = match WaveformCode::from_code(request.waveform) {
            Some(WaveformCode::Sine) => WaveShape::Sine,
            Some(WaveformCode::Triangle) => WaveShape::Triangle,
            None => return Err(RejectReason::BadWave.into()),
        };
        let unit = PositionUnit::from_code(request.unit).ok_or(RejectReason::UnknownUnit)?;
        let amplitude_counts = request.value * unit.counts_per_unit(self.counts_per_rev);
        let duration_s = if request.duration_s == 0.0 {
            f64::INFINITY
        } else {
            request.duration_s
        };
        let accepted = amplitude_counts.is_finite()
            && amplitude_counts > 0.0
            && FREQUENCY_HZ.contains(&request.frequency_hz)
            && duration_s > 0.0
            && !duration_s.is_nan();
        if !accepted {
            return Err(RejectReason::BadWave.into());
        }
        let center_counts = if request.offset_given != 0 {
            let unit =
                PositionUnit::from_code(request.offset_unit).ok_or(RejectReason::UnknownUnit)?;
            position_counts(
                &Position {
                    value: request.offset,
                    unit,
                },
                self.counts_per_rev,
            )?
        } else {
            setpoint_counts
        };
        let wave = Waveform {
            shape,
            center_counts: center_counts as f64,
            amplitude_counts,
            frequency_hz: request.frequency_hz,
            duration_s,
        };
        let rules = &self.moves;
        if wave.peak_velocity_counts_per_s() > rules.velocity_max_counts_per_s * (1.0 + 1e-12) {
            return Err(Refusal::AboveLimit {
                reason: RejectReason::WaveVelocityAboveLimit,
                limit: rules.velocity_max_counts_per_s,
            });
        }
        if let Some(peak) = wave.peak_acceleration_counts_per_s2()
            && peak > rules.acceleration_max_counts_per_s2 * (1.0 + 1e-12)
        {
            return Err(Refusal::AboveLimit {
                reason: RejectReason::WaveAccelerationAboveLimit,
                limit: rules.acceleration_max_counts_per_s2,
            });
        }
        self.within_limits((wave.center_counts - amplitude_counts).floor())?;
        self.within_limits((wave.center_counts + amplitude_counts).ceil())?;
        Ok(LoopCommand::Track {
            id,
            wave,
            limits: rules.default,
        })
    }
}

impl CommandRules {
    /// A stream whose first point is at `request.value` counts.
    pub(super) fn track_stream(
        &self,
        request: &CommandRequest,
        id: u64,
    ) -> Result<LoopCommand, Refusal> {
        let first = request.value;
        if !first.is_finite() {
            return Err(RejectReason::NotFinite.into());
        }
        if request.stream_id == 0 {
            return Err(RejectReason::BadStream.into());
        }
        self.within_limits(first)?;
        Ok(LoopCommand::TrackStream {
            id,
            stream_id: request.stream_id,
            first: StreamPoint {
                time_s: 0.0,
                position_counts: first,
                last: false,
            },
            limits: self.moves.default,
        })
    }

    /// A fractional position inside the soft limits, or the limit it crosses.
    pub fn within_limits(&self, counts: f64) -> Result<(), Refusal> {
        if counts < self.min_position_counts as f64 {
            return Err(Refusal::OutsideLimits {
                limit_counts: self.min_position_counts,
            });
        }
        if counts > self.max_position_counts as f64 {
            return Err(Refusal::OutsideLimits {
                limit_counts: self.max_position_counts,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use usm_shm_schema::{Mode, Position};

    use super::*;
    use crate::motion_config::MotionConfig;
    use crate::supervisor::SupervisorConfig;

    fn rules() -> CommandRules {
        CommandRules::new(
            10_000,
            &SupervisorConfig {
                min_position_counts: -5000,
                max_position_counts: 5000,
                ..SupervisorConfig::default()
            },
            &MotionConfig::default(),
        )
    }

    fn sine(amplitude_deg: f64, frequency_hz: f64) -> CommandRequest {
        CommandRequest::track(
            WaveformCode::Sine,
            Position {
                value: amplitude_deg,
                unit: PositionUnit::Degrees,
            },
            frequency_hz,
            None,
            5.0,
        )
    }

    fn refusal(request: &CommandRequest) -> Option<RejectReason> {
        match rules().validate(request, Mode::Enabled, 100, 1) {
            Ok(_) => None,
            Err(Refusal::Reason(reason) | Refusal::AboveLimit { reason, .. }) => Some(reason),
            Err(Refusal::OutsideLimits { .. }) => Some(RejectReason::OutsideLimits),
        }
    }

    #[test]
    fn a_wave_is_centred_on_the_target_and_kept_within_the_limits() {
        let Ok(LoopCommand::Track { wave, .. }) =
            rules().validate(&sine(10.0, 1.0), Mode::Enabled, 100, 1)
        else {
            panic!("10° at 1 Hz is accepted");
        };
        assert_eq!(wave.center_counts, 100.0);
        assert!((wave.amplitude_counts - 10_000.0 / 36.0).abs() < 1e-9);
        assert_eq!(wave.duration_s, 5.0);
        let until_stopped = CommandRequest {
            duration_s: 0.0,
            ..sine(10.0, 1.0)
        };
        let Ok(LoopCommand::Track { wave, .. }) =
            rules().validate(&until_stopped, Mode::Enabled, 0, 1)
        else {
            panic!("a wave until stopped is accepted");
        };
        assert!(wave.duration_s.is_infinite());
        for (request, reason) in [
            (sine(-1.0, 1.0), RejectReason::BadWave),
            (sine(f64::NAN, 1.0), RejectReason::BadWave),
            (sine(10.0, 0.0), RejectReason::BadWave),
            (sine(10.0, 100.0), RejectReason::BadWave),
            (
                CommandRequest {
                    duration_s: -1.0,
                    ..sine(10.0, 1.0)
                },
                RejectReason::BadWave,
            ),
            (
                CommandRequest {
                    waveform: 9,
                    ..sine(10.0, 1.0)
                },
                RejectReason::BadWave,
            ),
            (sine(30.0, 5.0), RejectReason::WaveVelocityAboveLimit),
            (sine(200.0, 0.1), RejectReason::OutsideLimits),
        ] {
            assert_eq!(refusal(&request), Some(reason), "{request:?}");
        }
        assert_eq!(
            rules()
                .validate(&sine(10.0, 1.0), Mode::Disabled, 0, 1)
                .err(),
            Some(Refusal::Reason(RejectReason::DriveDisabled))
        );
    }
}

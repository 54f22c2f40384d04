//! The controller's state as the daemon publishes it: conversions between
//! the pure `usm_control::ControllerState` and the wire's
//! `ControllerSnapshot`, used where the daemon emits a snapshot and where a
//! recording is re-executed from one.

use usm_control::motion::Motion;
use usm_control::{
    ControllerState, DeadZoneState, GRID_WORDS, HISTORY_LEN, LagState, Law, LiveSettings,
    REFERENCE_PAST_LEN, ShortMoveState,
};
use usm_shm_schema::snapshot::HISTORY_CAPACITY;
use usm_shm_schema::{ControllerSnapshot, MotionCode};

// The wire's histories hold the controller's, and its grid the planner's.
const _: () = assert!(HISTORY_LEN <= HISTORY_CAPACITY && REFERENCE_PAST_LEN <= HISTORY_CAPACITY);
const _: () = assert!(GRID_WORDS == 64);

/// What the reference is doing, as a state sample publishes it.
pub fn motion_code(motion: Motion) -> MotionCode {
    match motion {
        Motion::Idle => MotionCode::Idle,
        Motion::Moving => MotionCode::Moving,
        Motion::Tracking => MotionCode::Tracking,
        Motion::Stopping => MotionCode::Stopping,
    }
}

/// The reference's doing a recorded sample says: [`motion_code`] undone.
pub fn motion_of(code: MotionCode) -> Motion {
    match code {
        MotionCode::Idle => Motion::Idle,
        MotionCode::Moving => Motion::Moving,
        MotionCode::Tracking => Motion::Tracking,
        MotionCode::Stopping => Motion::Stopping,
    }
}

/// The snapshot of `state` taken after tick `tick` (state sample `seq`).
pub fn to_snapshot(state: &ControllerState, tick: u64, seq: u64) -> ControllerSnapshot {
    let dead_zone = &state.dead_zone;
    let short_move = &state.short_move;
    let mut snapshot = ControllerSnapshot {
        tick,
        seq,
        theta: state.theta,
        covariance: state.covariance,
        estimator_resets: state.estimator_resets,
        covariance_resets: state.covariance_resets,
        ticks_at_rest: state.ticks_at_rest,
        primed: u32::from(state.primed),
        dead_zone_estimate_deg: dead_zone.positive_deg,
        dead_zone_estimate_negative_deg: dead_zone.negative_deg,
        dead_zone_ticks_without_motion: dead_zone.ticks_without_motion,
        dead_zone_has_last_position: u32::from(dead_zone.last_position.is_some()),
        dead_zone_last_position: dead_zone.last_position.unwrap_or(0.0),
        dead_zone_last_error_sign: dead_zone.last_error_sign,
        lag_ticks: state.lag.lag_ticks,
        lag_run_start_counts: state.lag.run_start_counts,
        lag_run_line_counts: state.lag.run_line_counts,
        lag_run_direction: state.lag.run_direction,
        lag_full_speed_positive: state.lag.full_speed_counts_per_tick[0],
        lag_full_speed_negative: state.lag.full_speed_counts_per_tick[1],
        short_move_target_counts: short_move.target_counts,
        short_move_direction: short_move.direction,
        short_move_measured_speed: short_move.measured_speed,
        short_move_speed_span: short_move.speed_span,
        short_move_floor_sin: short_move.floor_sin,
        short_move_position_low: short_move.position_low,
        short_move_position_high: short_move.position_high,
        short_move_burst_sin: short_move.burst_sin,
        short_move_burst_start_counts: short_move.burst_start_counts,
        short_move_target_known: u32::from(short_move.target_known),
        short_move_burst_ticks: short_move.burst_ticks,
        short_move_burst_left: short_move.burst_left,
        short_move_pending: u32::from(short_move.pending),
        short_move_off_ticks: short_move.off_ticks,
        short_move_wait_ticks: short_move.wait_ticks,
        lag_run_ticks: state.lag.run_ticks.unwrap_or(0),
        lag_run_active: u32::from(state.lag.run_ticks.is_some()),
        kp: state.live.kp,
        lambda: state.live.lambda,
        rho: state.live.forgetting,
        phase_bias_deg: state.live.phase_bias_deg,
        phase_limit_deg: state.live.phase_limit_deg,
        law: match state.live.law {
            Law::Eq3 => 0,
            Law::Strict => 1,
        },
        dead_zone_learning: u32::from(state.live.dead_zone_learning),
        feedforward: u32::from(state.live.feedforward),
        ..ControllerSnapshot::default()
    };
    snapshot.y_past[..HISTORY_LEN].copy_from_slice(&state.y_past);
    snapshot.u0_past[..HISTORY_LEN].copy_from_slice(&state.u0_past);
    snapshot.reference_past[..REFERENCE_PAST_LEN].copy_from_slice(&state.reference_past);
    // The wire holds the grid's 64 words as two halves: serde takes
    // arrays of at most 32.
    for (half, words) in snapshot
        .short_move_feasible
        .iter_mut()
        .zip(short_move.feasible.chunks(32))
    {
        half.copy_from_slice(words);
    }
    snapshot
}

/// The short-move planner's state a snapshot holds.
fn short_move_state(snapshot: &ControllerSnapshot) -> ShortMoveState {
    let mut feasible = [0; GRID_WORDS];
    for (words, half) in feasible
        .chunks_mut(32)
        .zip(snapshot.short_move_feasible.iter())
    {
        words.copy_from_slice(half);
    }
    ShortMoveState {
        target_known: snapshot.short_move_target_known != 0,
        target_counts: snapshot.short_move_target_counts,
        direction: snapshot.short_move_direction,
        measured_speed: snapshot.short_move_measured_speed,
        speed_span: snapshot.short_move_speed_span,
        feasible,
        floor_sin: snapshot.short_move_floor_sin,
        position_low: snapshot.short_move_position_low,
        position_high: snapshot.short_move_position_high,
        burst_sin: snapshot.short_move_burst_sin,
        burst_ticks: snapshot.short_move_burst_ticks,
        burst_left: snapshot.short_move_burst_left,
        burst_start_counts: snapshot.short_move_burst_start_counts,
        pending: snapshot.short_move_pending != 0,
        off_ticks: snapshot.short_move_off_ticks,
        wait_ticks: snapshot.short_move_wait_ticks,
    }
}

/// The state a snapshot holds.
pub fn to_state(snapshot: &ControllerSnapshot) -> ControllerState {
    let mut y_past = [0.0; HISTORY_LEN];
    let mut u0_past = [0.0; HISTORY_LEN];
    y_past.copy_from_slice(&snapshot.y_past[..HISTORY_LEN]);
    u0_past.copy_from_slice(&snapshot.u0_past[..HISTORY_LEN]);
    let mut reference_past = [0.0; REFERENCE_PAST_LEN];
    reference_past.copy_from_slice(&snapshot.reference_past[..REFERENCE_PAST_LEN]);
    ControllerState {
        short_move: short_move_state(snapshot),
        reference_past,
        live: live_settings(snapshot),
        theta: snapshot.theta,
        covariance: snapshot.covariance,
        y_past,
        u0_past,
        estimator_resets: snapshot.estimator_resets,
        covariance_resets: snapshot.covariance_resets,
        ticks_at_rest: snapshot.ticks_at_rest,
        primed: snapshot.primed != 0,
        dead_zone: DeadZoneState {
            positive_deg: snapshot.dead_zone_estimate_deg,
            negative_deg: snapshot.dead_zone_estimate_negative_deg,
            last_position: (snapshot.dead_zone_has_last_position != 0)
                .then_some(snapshot.dead_zone_last_position),
            last_error_sign: snapshot.dead_zone_last_error_sign,
            ticks_without_motion: snapshot.dead_zone_ticks_without_motion,
        },
        lag: LagState {
            lag_ticks: snapshot.lag_ticks,
            run_ticks: (snapshot.lag_run_active != 0).then_some(snapshot.lag_run_ticks),
            run_start_counts: snapshot.lag_run_start_counts,
            run_line_counts: snapshot.lag_run_line_counts,
            run_direction: snapshot.lag_run_direction,
            full_speed_counts_per_tick: [
                snapshot.lag_full_speed_positive,
                snapshot.lag_full_speed_negative,
            ],
        },
    }
}

/// The gains and law a snapshot was taken under.
pub fn live_settings(snapshot: &ControllerSnapshot) -> LiveSettings {
    LiveSettings {
        kp: snapshot.kp,
        lambda: snapshot.lambda,
        forgetting: snapshot.rho,
        phase_bias_deg: snapshot.phase_bias_deg,
        phase_limit_deg: snapshot.phase_limit_deg,
        law: if snapshot.law == 1 {
            Law::Strict
        } else {
            Law::Eq3
        },
        dead_zone_learning: snapshot.dead_zone_learning != 0,
        feedforward: snapshot.feedforward != 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use usm_control::{Along, ControllerConfig, SelfTuningController};

    #[test]
    fn a_motion_and_its_published_code_map_both_ways() {
        for motion in [
            Motion::Idle,
            Motion::Moving,
            Motion::Tracking,
            Motion::Stopping,
        ] {
            assert_eq!(motion_of(motion_code(motion)), motion);
        }
        let codes: Vec<MotionCode> = (0..=255).filter_map(MotionCode::from_code).collect();
        assert_eq!(codes.len(), 4, "{codes:?}");
        for code in codes {
            assert_eq!(motion_code(motion_of(code)), code);
        }
    }

    #[test]
    fn a_state_survives_the_round_trip_through_a_snapshot() {
        let config = ControllerConfig {
            dead_zone_learning: true,
            ..ControllerConfig::default()
        };
        let mut controller = SelfTuningController::new(config).unwrap();
        for tick in 0..200 {
            controller.next_control_output_along(
                f64::from(tick % 37),
                f64::from(tick),
                Along::Course,
            );
        }
        let mut state = controller.state();
        // Measured only on a run at the phase limit, which this is not.
        state.lag.full_speed_counts_per_tick = [4.5, 3.25];
        // A short move half planned, its grid's words each different.
        let mut feasible = [0u64; GRID_WORDS];
        for (index, word) in feasible.iter_mut().enumerate() {
            *word = (index as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        }
        state.short_move = ShortMoveState {
            target_known: true,
            target_counts: 225.0,
            direction: -1.0,
            measured_speed: 4.75,
            speed_span: 0.125,
            feasible,
            floor_sin: 0.0625,
            position_low: 231.25,
            position_high: 231.75,
            burst_sin: 0.5,
            burst_ticks: 2,
            burst_left: 1,
            burst_start_counts: 240.0,
            pending: true,
            off_ticks: 3,
            wait_ticks: 17,
        };
        let snapshot = to_snapshot(&state, 7, 9);
        assert_eq!((snapshot.tick, snapshot.seq), (7, 9));
        assert_eq!(to_state(&snapshot), state);
    }

    #[test]
    fn a_schema_4_snapshot_reads_as_no_top_speed_measured() {
        let snapshot = ControllerSnapshot {
            lag_full_speed_positive: 4.5,
            lag_full_speed_negative: 3.25,
            ..ControllerSnapshot::default()
        };
        let mut json = serde_json::to_value(snapshot).unwrap();
        let fields = json.as_object_mut().unwrap();
        assert!(fields.remove("lag_full_speed_positive").is_some());
        assert!(fields.remove("lag_full_speed_negative").is_some());
        let read: ControllerSnapshot = serde_json::from_value(json).unwrap();
        assert_eq!(to_state(&read).lag.full_speed_counts_per_tick, [0.0, 0.0]);
    }
}

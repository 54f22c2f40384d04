//! Homing and limit switches on the simulated motor, on the virtual clock:
//! the index from either side, 20 homings from random starts to the same
//! reference, the switch methods with and without bounce, a limit hit at
//! speed and the escape from it, absolute moves refused before homing, and
//! each way homing fails leaving the axis unreferenced.

mod harness;

use harness::{Axis, quick_homing};
use usm_control::motor::{MotorParams, XorShift64};
use usm_shm_schema::{CommandRequest, FaultCode, HomingFailure, HomingMethod, Mode, RejectReason};
use usmd::backend::SimBackend;
use usmd::homing::{Direction, HomingConfig};

fn sim(motor: MotorParams) -> SimBackend {
    SimBackend::from_params(motor, harness::PERIOD_NS).expect("the motor is valid")
}

fn motor_with_index(index_at: i64, start: i64) -> MotorParams {
    MotorParams {
        index_at: Some(index_at),
        initial_position_counts: start,
        ..MotorParams::default()
    }
}

/// The encoder count the reference mark is at: operator position − offset
/// is the encoder's count, and the mark is at `[homing] offset_counts`.
fn mark_counts(sample: &usm_shm_schema::StateSample, config: &HomingConfig) -> i64 {
    config.offset_counts - sample.position_offset_counts
}

#[test]
fn the_index_is_found_from_either_side_and_lands_at_the_offset() {
    let config = HomingConfig {
        offset_counts: 500,
        ..quick_homing()
    };
    // Below the mark, searching up; above it, searching up (the next turn's
    // mark) and searching down (this turn's).
    for (start, direction, expected_mark) in [
        (0, Direction::Positive, 2345),
        (3000, Direction::Positive, 12_345),
        (3000, Direction::Negative, 2345),
    ] {
        let config = HomingConfig {
            direction,
            ..config
        };
        let mut axis = Axis::new(sim(motor_with_index(12_345, start)), config, false);
        let homed = axis.home(HomingMethod::Index);
        assert!(homed.is_referenced(), "{homed:?}");
        assert_eq!(
            mark_counts(&homed, &config),
            expected_mark,
            "from {start} {direction:?}"
        );
        // It returned to the mark, which reads as the offset.
        assert!(
            (homed.position_counts - 500).abs() <= 1,
            "at {} after homing from {start}",
            homed.position_counts
        );
        assert_eq!(homed.mode, Mode::Enabled.code());
    }
}

#[test]
fn twenty_homings_from_random_starts_give_the_same_reference() {
    let config = quick_homing();
    let mut starts = XorShift64::new(0x5eed);
    for method in [HomingMethod::Index, HomingMethod::HomeSwitch] {
        let motor = MotorParams {
            index_at: Some(7000),
            home_switch: Some(7000),
            ..MotorParams::default()
        };
        let mut axis = Axis::new(sim(motor), config, false);
        let mut marks = Vec::new();
        for _ in 0..20 {
            // Anywhere in the turn below the mark (where the index search,
            // going up, finds this turn's mark), from wherever homing left it.
            let start = 7000 - 100 - (starts.next_u64() % 9800) as i64;
            let from = axis.sample.position_counts - axis.sample.position_offset_counts;
            axis.move_by(start - from)
                .expect("a relative move is taken");
            let homed = axis.home(method);
            assert!(homed.is_referenced(), "{method:?}: {homed:?}");
            marks.push(mark_counts(&homed, &config));
        }
        let first = marks[0];
        assert!(
            marks.iter().all(|&m| m == first),
            "{method:?}: marks {marks:?}"
        );
        let expected = if method == HomingMethod::Index {
            7000
        } else {
            // The switch is pressed from 7000 up; backing off down, it
            // releases at the first count below.
            6999
        };
        assert_eq!(first, expected, "{method:?}");
    }
}

#[test]
fn a_bouncing_home_switch_gives_the_reference_it_gives_without_bounce() {
    let reference = |bounce_ms: f64| {
        let motor = MotorParams {
            home_switch: Some(3000),
            bounce_ms,
            ..MotorParams::default()
        };
        let config = quick_homing();
        let mut axis = Axis::new(sim(motor), config, false);
        let homed = axis.home(HomingMethod::HomeSwitch);
        assert!(homed.is_referenced(), "bounce {bounce_ms} ms: {homed:?}");
        mark_counts(&homed, &config)
    };
    let still = reference(0.0);
    let bouncing = reference(3.0);
    assert_eq!(still, 2999);
    assert!(
        (bouncing - still).abs() <= 1,
        "with 3 ms of bounce the mark is {bouncing}, without {still}"
    );
}

#[test]
fn the_limit_methods_latch_where_their_switch_releases() {
    let motor = MotorParams {
        limits: Some([-4000, 4000]),
        ..MotorParams::default()
    };
    let config = quick_homing();
    let mut axis = Axis::new(sim(motor), config, false);
    let homed = axis.home(HomingMethod::LimitNegative);
    assert!(homed.is_referenced(), "{homed:?}");
    assert_eq!(mark_counts(&homed, &config), -3999);
    assert_eq!(
        homed.fault_code,
        FaultCode::None.code(),
        "the sought limit does not trip"
    );
    let homed = axis.home(HomingMethod::LimitPositive);
    assert!(homed.is_referenced(), "{homed:?}");
    assert_eq!(mark_counts(&homed, &config), 3999);
}

#[test]
fn a_limit_hit_at_speed_trips_names_it_and_only_moves_away_are_taken() {
    let motor = MotorParams {
        limits: Some([-4000, 4000]),
        ..MotorParams::default()
    };
    let mut axis = Axis::new(sim(motor), quick_homing(), false);
    let hit = axis.move_to(6000).expect("inside the soft limits");
    assert_eq!(hit.mode, Mode::Fault.code());
    assert_eq!(hit.fault(), Some(FaultCode::LimitPositive));
    assert!(
        hit.fault()
            .unwrap()
            .describe()
            .contains("positive limit switch")
    );
    assert_eq!(hit.phase_deg, 0.0, "the drive is off");
    let tripped_at = hit.position_counts;
    assert!(tripped_at >= 4000, "tripped at {tripped_at}");
    // Coasting stops; reset and enable: on the switch, only away.
    axis.run_until(500, |_| false);
    axis.send(CommandRequest::reset()).expect("reset");
    axis.tick();
    axis.send(CommandRequest::enable()).expect("enable");
    axis.tick();
    assert_eq!(
        axis.sample.mode,
        Mode::Enabled.code(),
        "the limit does not trip again"
    );
    assert_eq!(
        axis.move_to(axis.sample.position_counts + 100),
        Err(RejectReason::IntoLimitSwitch)
    );
    let away = axis.move_to(0).expect("a move away is taken");
    assert_eq!(away.mode, Mode::Enabled.code());
    assert!(away.position_counts.abs() <= 1, "{away:?}");
    assert_eq!(away.switches, 0, "released, and the escape is over");
    // Once off the switch, hitting it again trips again.
    let again = axis.move_to(6000).expect("taken");
    assert_eq!(again.fault(), Some(FaultCode::LimitPositive));
}

/// Homing commanded while a step runs the other way searches from the
/// rotor: before, its search started from the step's target, two turns
/// away, the rotor ran on towards it and the following-error check
/// tripped (fault code 7, homing failed).
#[test]
fn homing_during_a_step_searches_from_the_rotor() {
    let config = quick_homing();
    let mut axis = Axis::new(sim(motor_with_index(12_345, 0)), config, false);
    let step = CommandRequest::new(
        usm_shm_schema::CommandKind::SetpointAbsolute,
        -20_000.0,
        usm_shm_schema::PositionUnit::Counts,
    );
    axis.send(step).expect("the step is taken");
    assert!(axis.run_until(5_000, |s| s.position_counts < -2000));
    let homed = axis.home(HomingMethod::Index);
    assert!(homed.is_referenced(), "{homed:?}");
    // The first mark above the rotor, searching up from it.
    assert_eq!(mark_counts(&homed, &config), 2345, "{homed:?}");
}

#[test]
fn absolute_targets_wait_for_homing_where_it_is_required() {
    let mut axis = Axis::new(sim(motor_with_index(2345, 0)), quick_homing(), true);
    assert_eq!(axis.move_to(1000), Err(RejectReason::NotReferenced));
    let setpoint = CommandRequest::new(
        usm_shm_schema::CommandKind::SetpointAbsolute,
        1000.0,
        usm_shm_schema::PositionUnit::Counts,
    );
    assert_eq!(axis.send(setpoint), Err(RejectReason::NotReferenced));
    let words = RejectReason::NotReferenced.describe();
    assert!(words.contains("usmctl home"), "{words}");
    axis.move_by(100).expect("relative moves are taken");
    axis.send(CommandRequest::stop()).expect("stop is taken");
    let homed = axis.home(HomingMethod::Index);
    assert!(homed.is_referenced());
    let there = axis
        .move_to(1000)
        .expect("referenced: absolute moves are taken");
    assert!((there.position_counts - 1000).abs() <= 1, "{there:?}");
}

#[test]
fn homing_that_fails_says_why_and_leaves_the_axis_unreferenced() {
    // Referenced first, so each failure visibly takes it away.
    let config = HomingConfig {
        search_range_deg: 90.0,
        ..quick_homing()
    };
    let motor = MotorParams {
        index_at: Some(9000),
        limits: Some([-20_000, 1500]),
        ..MotorParams::default()
    };
    let mut axis = Axis::new(sim(motor), config, false);
    let fresh = |axis: &mut Axis<SimBackend>| {
        let homed = axis.home(HomingMethod::Here);
        assert!(homed.is_referenced());
    };

    // No home switch within 90° (2500 counts) going up from −5000.
    fresh(&mut axis);
    axis.move_by(-5000).expect("taken");
    let failed = axis.home(HomingMethod::HomeSwitch);
    assert!(!failed.is_referenced());
    assert_eq!(failed.homing_failure(), Some(HomingFailure::NoSwitch));

    // Disabled mid-search.
    fresh(&mut axis);
    let before = axis.sample.homing_attempts;
    axis.send(CommandRequest::home(Some(HomingMethod::Index), None))
        .expect("taken");
    axis.run_until(50, |_| false);
    assert_eq!(
        axis.send(CommandRequest::new(
            usm_shm_schema::CommandKind::MoveRelative,
            10.0,
            usm_shm_schema::PositionUnit::Counts
        )),
        Err(RejectReason::Homing),
        "nothing but stop and disable reaches a homing axis"
    );
    axis.send(CommandRequest::disable()).expect("taken");
    let disabled = axis.tick();
    assert_eq!(disabled.homing_attempts, before + 1);
    assert!(!disabled.is_referenced());
    assert_eq!(disabled.homing_failure(), Some(HomingFailure::Disabled));

    // A limit on the way to the index (marks at −1000 and 9000, the
    // positive limit at 1500): a trip, and the reason.
    axis.send(CommandRequest::enable()).expect("taken");
    axis.tick();
    fresh(&mut axis);
    let encoder = axis.sample.position_counts - axis.sample.position_offset_counts;
    axis.move_by(-encoder).expect("taken");
    let hit = axis.home(HomingMethod::Index);
    assert!(!hit.is_referenced());
    assert_eq!(hit.homing_failure(), Some(HomingFailure::HitPositiveLimit));
    assert_eq!(hit.fault(), Some(FaultCode::LimitPositive));
}

#[test]
fn while_homing_the_setpoint_is_where_the_search_goes() {
    let mut axis = Axis::new(sim(MotorParams::default()), quick_homing(), false);
    axis.move_to(1000).expect("taken");
    axis.send(CommandRequest::home(
        Some(HomingMethod::LimitNegative),
        None,
    ))
    .expect("taken");
    let searching = axis.tick();
    assert_eq!(
        searching.homing(),
        Some(usm_shm_schema::HomingPhase::Searching)
    );
    assert!(
        searching.setpoint_counts < -5000,
        "the search's end, not the last move's target: {searching:?}"
    );
}

#[test]
fn the_soft_limits_count_from_the_reference() {
    let supervisor = usmd::supervisor::SupervisorConfig {
        min_position_counts: -3000,
        max_position_counts: 3000,
        ..Default::default()
    };
    let mut axis = Axis::with_supervisor(
        sim(motor_with_index(12_345, 0)),
        quick_homing(),
        false,
        supervisor,
    );
    let homed = axis.home(HomingMethod::Index);
    assert_eq!(homed.position_offset_counts, -2345, "{homed:?}");
    assert_eq!(axis.move_to(3001), Err(RejectReason::OutsideLimits));
    // 3000 from the mark is encoder count 5345: past the limit if the
    // limits counted from power-up, inside them from the reference.
    let there = axis.move_to(3000).expect("inside the soft limits");
    assert_eq!(there.mode, Mode::Enabled.code(), "{there:?}");
    assert!((there.position_counts - 3000).abs() <= 1, "{there:?}");
    let encoder_counts = there.position_counts - there.position_offset_counts;
    assert!(
        (encoder_counts - 5345).abs() <= 1,
        "encoder at {encoder_counts}"
    );
    assert_eq!(axis.move_to(-3001), Err(RejectReason::OutsideLimits));
}

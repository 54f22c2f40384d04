//! The motion targets on the calibrated simulated motor, on the virtual
//! clock (so the figures are exact and repeatable, not timed): the 36°
//! profiled move, a sine tracked by the self-tuning controller with its
//! feed-forward against the PID baseline, a wave's start and end, and a
//! stop in the middle of one.

use usm_control::motion::{MotionLimits, WaveShape, Waveform};
use usm_control::motor::MotorParams;
use usm_control::{ControllerConfig, PidController, PositionController, SelfTuningController};
use usm_shm_schema::{MotionCode, StateSample};
use usmd::loop_body::LoopCommand;
use usmd::motion_config::MotionConfig;
use usmd::offline::{TrackRun, run_move_into, run_script, run_track_into};
use usmd::reproduce::pid_tuning::tune_on_cold_motor;
use usmd::runner::{NullSink, RecordingSink};

const PERIOD_NS: u32 = 1_024_000;

fn counts_per_deg(motor: &MotorParams) -> f64 {
    f64::from(motor.counts_per_rev) / 360.0
}

fn sine(motor: &MotorParams, amplitude_deg: f64, frequency_hz: f64) -> Waveform {
    Waveform {
        shape: WaveShape::Sine,
        center_counts: motor.initial_position_counts as f64,
        amplitude_counts: amplitude_deg * counts_per_deg(motor),
        frequency_hz,
        duration_s: 5.0,
    }
}

fn limits(motor: &MotorParams) -> MotionLimits {
    MotionConfig::default().rules(motor.counts_per_rev).default
}

fn track<C: PositionController>(motor: MotorParams, controller: C, wave: Waveform) -> TrackRun {
    let (run, _) = run_track_into(
        motor,
        controller,
        PERIOD_NS,
        (wave, limits(&motor)),
        true,
        NullSink,
    )
    .expect("the calibrated motor is valid");
    run
}

fn self_tuning() -> SelfTuningController {
    SelfTuningController::new(ControllerConfig::default()).expect("the defaults are valid")
}

/// The reference's velocity changes by no more than `max_acceleration` allows.
fn assert_velocity_continuous(samples: &[StateSample], max_acceleration_counts_per_s2: f64) {
    let period_s = f64::from(PERIOD_NS) * 1e-9;
    for pair in samples.windows(2) {
        let step =
            pair[1].reference_velocity_counts_per_s - pair[0].reference_velocity_counts_per_s;
        assert!(
            step.abs() <= max_acceleration_counts_per_s2 * period_s * 1.01 + 1e-9,
            "the reference velocity jumps by {step} counts/s at tick {}",
            pair[1].tick
        );
    }
}

#[test]
fn a_36_degree_move_keeps_its_profile_and_ends_on_target() {
    let motor = MotorParams::default();
    let per_deg = counts_per_deg(&motor);
    let limits = MotionLimits {
        velocity_counts_per_s: 50.0 * per_deg,
        acceleration_counts_per_s2: 500.0 * per_deg,
        jerk_counts_per_s3: None,
    };
    let (run, _) = run_move_into(
        motor,
        self_tuning(),
        PERIOD_NS,
        (0, 1000, limits),
        (1400, false),
        NullSink,
    )
    .expect("the calibrated motor is valid");
    let m = run.metrics;
    let move_time = m.move_time_s.expect("the move arrives");
    assert!(
        (move_time / m.profile_duration_s - 1.0).abs() <= 0.02,
        "{m:?}"
    );
    assert!(m.peak_speed_counts_per_s <= 1.02 * 50.0 * per_deg, "{m:?}");
    assert_eq!((m.overshoot_counts, m.final_error_counts), (0, 0), "{m:?}");
    let late = m.on_target_after_profile_s.expect("on target");
    assert!(late <= 0.030, "{m:?}");
}

/// Under the `[motion]` defaults (an S-curve) the calibrated motor's
/// moves read their target before the loop reports them on target, from
/// starts across a few counts (each its own place inside a count) and
/// either way: `usmctl move --wait` then prints the target, not a count
/// short. Handing the last counts to the held target's (then) pulses once the
/// reading stood still for 8 ticks broke this (on target at 999, the
/// rotor in 20 ms later).
#[test]
fn moves_under_the_motion_defaults_arrive_before_they_are_on_target() {
    let motor = MotorParams::default();
    let limits = MotionConfig::default().rules(motor.counts_per_rev).default;
    for (from, to) in [(0, 1000), (20, 1000), (7, -300), (-13, 450), (1000, 0)] {
        let (run, _) = run_move_into(
            motor,
            self_tuning(),
            PERIOD_NS,
            (from, to, limits),
            (2000, false),
            NullSink,
        )
        .expect("the calibrated motor is valid");
        let m = run.metrics;
        let arrived = m
            .move_time_s
            .unwrap_or_else(|| panic!("{from} -> {to}: {m:?}"));
        assert!(arrived <= m.profile_duration_s, "{from} -> {to}: {m:?}");
        assert_eq!((m.overshoot_counts, m.final_error_counts), (0, 0), "{m:?}");
    }
}

#[test]
fn a_sine_is_tracked_within_two_counts_and_at_most_half_the_pid_error() {
    let motor = MotorParams::default();
    let wave = sine(&motor, 10.0, 1.0);
    let run = track(motor, self_tuning(), wave);
    let pid = tune_on_cold_motor(motor).expect("the grid finds a gain");
    let baseline = track(
        motor,
        PidController::new(pid.config()).expect("the tuned gains are valid"),
        wave,
    );
    let (ours, theirs) = (run.metrics, baseline.metrics);
    assert!(ours.counted_ticks > 3800, "{ours:?}");
    assert!(ours.tracking_rms_counts <= 2.0, "{ours:?}");
    assert!(ours.tracking_max_counts <= 6.0, "{ours:?}");
    assert!(
        2.0 * ours.tracking_rms_counts <= theirs.tracking_rms_counts
            && 2.0 * ours.tracking_max_counts <= theirs.tracking_max_counts,
        "self-tuning {ours:?} against PID {theirs:?}"
    );
}

#[test]
fn a_wave_starts_and_ends_at_rest_and_hands_its_end_to_the_setpoint() {
    let motor = MotorParams::default();
    let wave = Waveform {
        duration_s: 2.0,
        ..sine(&motor, 10.0, 1.0)
    };
    let run = track(motor, self_tuning(), wave);
    let samples = &run.samples;
    let peak_acceleration = wave
        .peak_acceleration_counts_per_s2()
        .expect("a sine has one")
        .max(limits(&motor).acceleration_counts_per_s2);
    assert_velocity_continuous(samples, peak_acceleration);
    let motions: Vec<MotionCode> = samples.iter().filter_map(|s| s.motion()).collect();
    let first_tracking = motions
        .iter()
        .position(|m| *m == MotionCode::Tracking)
        .expect("the wave starts");
    assert!(
        motions[..first_tracking].contains(&MotionCode::Moving),
        "the approach to the wave's lowest point is a move"
    );
    let last = samples.last().expect("the run has samples");
    assert_eq!(last.motion(), Some(MotionCode::Idle), "the wave is over");
    let lowest = wave.start_counts().round() as i64;
    assert_eq!(
        last.setpoint_counts, lowest,
        "two whole cycles end at the bottom"
    );
    assert!((last.position_counts - lowest).abs() <= 1, "{last:?}");
}

#[test]
fn a_stop_slows_a_wave_to_rest_without_a_jump() {
    let motor = MotorParams::default();
    let wave = Waveform {
        duration_s: f64::INFINITY,
        ..sine(&motor, 10.0, 1.0)
    };
    let limits = limits(&motor);
    let stop_tick = 1500;
    let script = vec![
        (
            1,
            LoopCommand::Track {
                id: 1,
                wave,
                limits,
            },
        ),
        (stop_tick, LoopCommand::Stop { id: 2, limits }),
    ];
    let samples = run_script(
        motor,
        self_tuning(),
        PERIOD_NS,
        script,
        3000,
        RecordingSink::default(),
    )
    .expect("the calibrated motor is valid")
    .samples;
    let peak_acceleration = wave
        .peak_acceleration_counts_per_s2()
        .expect("a sine has one")
        .max(limits.acceleration_counts_per_s2);
    assert_velocity_continuous(&samples, peak_acceleration);
    assert!(
        samples
            .iter()
            .any(|s| s.motion() == Some(MotionCode::Stopping))
    );
    let last = samples.last().expect("the run has samples");
    assert_eq!(last.motion(), Some(MotionCode::Idle));
    assert_eq!(last.reference_velocity_counts_per_s, 0.0);
    assert!(
        (last.position_counts as f64 - last.reference_counts).abs() <= 1.0,
        "{last:?}"
    );
}

/// How far a stop within `limits` from `speed` counts/s goes: the ramp
/// down at the acceleration limit, and what the jerk limit adds to it.
fn braking_counts(speed: f64, limits: &MotionLimits) -> f64 {
    let acceleration = limits.acceleration_counts_per_s2;
    let jerk_part = limits
        .jerk_counts_per_s3
        .map_or(0.0, |jerk| speed.abs() * acceleration / (2.0 * jerk));
    speed * speed / (2.0 * acceleration) + jerk_part
}

/// A step's run cut short: `command` at `at_tick` while the rotor is on
/// its way from 0 to `step_counts`, on the calibrated motor.
fn cut_short(step_counts: i64, at_tick: u64, command: LoopCommand, ticks: u64) -> Vec<StateSample> {
    let script = vec![
        (
            1,
            LoopCommand::SetpointAbsolute {
                id: 1,
                counts: step_counts,
            },
        ),
        (at_tick, command),
    ];
    run_script(
        MotorParams::default(),
        self_tuning(),
        PERIOD_NS,
        script,
        ticks,
        RecordingSink::default(),
    )
    .expect("the calibrated motor is valid")
    .samples
}

/// `usmctl stop` during a long step slows the rotor from where it is and
/// how fast it goes: before, the reference of a step was at rest on its
/// target, so the stop planned nothing: here the reference stayed on
/// 20 000 counts, idle, with the rotor at 2403 on its way there.
#[test]
fn a_stop_during_a_step_slows_the_rotor_from_where_it_is() {
    let motor = MotorParams::default();
    let limits = limits(&motor);
    let samples = cut_short(20_000, 500, LoopCommand::Stop { id: 2, limits }, 2500);
    let stop = samples
        .iter()
        .position(|s| s.last_command_id == 2)
        .expect("the stop was applied");
    let at_stop = &samples[stop];
    let rotor = at_stop.position_counts as f64;
    assert!(rotor > 1000.0 && rotor < 19_000.0, "{at_stop:?}");
    // The reference starts on the rotor at its speed (about 4700 counts/s
    // at the calibrated top speed), and slows it within the limits.
    assert!(
        (at_stop.reference_counts - rotor).abs() <= 10.0,
        "{at_stop:?}"
    );
    assert!(
        at_stop.reference_velocity_counts_per_s > 3000.0,
        "{at_stop:?}"
    );
    assert_eq!(at_stop.motion(), Some(MotionCode::Stopping));
    assert_velocity_continuous(&samples[stop..], limits.acceleration_counts_per_s2);
    // It rests where the stop ends, short of the step's target by far.
    let speed = at_stop.reference_velocity_counts_per_s;
    let braking = braking_counts(speed, &limits);
    let last = samples.last().expect("the run has samples");
    assert_eq!(last.motion(), Some(MotionCode::Idle));
    assert!(
        (last.setpoint_counts as f64 - (rotor + braking)).abs() <= 20.0,
        "rest {} from {rotor} at {speed} counts/s",
        last.setpoint_counts
    );
    assert!(
        (last.position_counts - last.setpoint_counts).abs() <= 1,
        "{last:?}"
    );
}

/// A profiled move commanded while a step runs the other way starts from
/// the rotor: before, it started from the step's target, 20 000 counts
/// away, the rotor ran on towards it and the following-error check
/// tripped.
#[test]
fn a_move_during_a_step_starts_from_the_rotor() {
    let motor = MotorParams::default();
    let limits = limits(&motor);
    let target = 278;
    let command = LoopCommand::Move {
        id: 2,
        target_counts: target,
        limits,
    };
    let samples = cut_short(-20_000, 1000, command, 8000);
    let applied = samples
        .iter()
        .position(|s| s.last_command_id == 2)
        .expect("the move was applied");
    let rotor = samples[applied].position_counts;
    assert!(rotor < -2000, "{:?}", samples[applied]);
    // It turns back within what its speed and the limits need.
    let speed = samples[applied].reference_velocity_counts_per_s;
    assert!(speed < -3000.0, "{:?}", samples[applied]);
    let braking = braking_counts(speed, &limits);
    let furthest = samples[applied..]
        .iter()
        .map(|s| s.position_counts)
        .min()
        .expect("samples after the move");
    assert!(
        (furthest as f64) >= rotor as f64 - braking - 20.0,
        "ran on to {furthest} from {rotor} at {speed} counts/s, braking {braking}"
    );
    assert_velocity_continuous(&samples[applied..], limits.acceleration_counts_per_s2);
    let last = samples.last().expect("the run has samples");
    assert_eq!(last.mode(), Some(usm_shm_schema::Mode::Enabled), "{last:?}");
    assert_eq!(last.position_counts, target, "{last:?}");
}

//! The shape of planned moves: limits held, velocity (and, with a jerk
//! limit, acceleration) continuous, rest on the target, and the same when
//! a move is replaced or stopped while the reference moves.

use usm_control::motion::{Kinematic, MotionLimits, NoPoints, Profile, Reference};

/// 36° at 50°/s, 500°/s², 20 000°/s³ on a 10 000-count encoder.
fn paper_limits(jerk: bool) -> MotionLimits {
    let counts_per_deg = 10_000.0 / 360.0;
    MotionLimits::new(
        50.0 * counts_per_deg,
        500.0 * counts_per_deg,
        jerk.then_some(20_000.0 * counts_per_deg),
    )
    .unwrap()
}

const STEP_S: f64 = 1e-4;

/// Samples `profile` finely and checks it against `limits`, allowing what
/// the start state already exceeds; returns the samples.
fn check_shape(profile: &Profile, from: Kinematic, limits: &MotionLimits) -> Vec<Kinematic> {
    let top_speed = limits
        .velocity_counts_per_s
        .max(from.velocity_counts_per_s.abs());
    let top_acceleration = limits
        .acceleration_counts_per_s2
        .max(from.acceleration_counts_per_s2.abs());
    let steps = (profile.duration_s() / STEP_S).ceil() as usize + 2;
    let samples: Vec<Kinematic> = (0..=steps)
        .map(|i| profile.sample(i as f64 * STEP_S))
        .collect();
    let first = samples[0];
    assert!((first.position_counts - from.position_counts).abs() < 1e-9);
    assert!((first.velocity_counts_per_s - from.velocity_counts_per_s).abs() < 1e-9);
    for (i, pair) in samples.windows(2).enumerate() {
        let (before, after) = (pair[0], pair[1]);
        let at = i as f64 * STEP_S;
        assert!(
            after.velocity_counts_per_s.abs() <= top_speed * (1.0 + 1e-9) + 1e-9,
            "speed {} above {top_speed} at {at} s",
            after.velocity_counts_per_s
        );
        assert!(
            after.acceleration_counts_per_s2.abs() <= top_acceleration * (1.0 + 1e-9) + 1e-9,
            "acceleration {} above {top_acceleration} at {at} s",
            after.acceleration_counts_per_s2
        );
        let velocity_step = (after.velocity_counts_per_s - before.velocity_counts_per_s).abs();
        assert!(
            velocity_step <= top_acceleration * STEP_S * (1.0 + 1e-6) + 1e-6,
            "velocity jumps by {velocity_step} at {at} s"
        );
        if let Some(jerk) = limits.jerk_counts_per_s3 {
            let acceleration_step =
                (after.acceleration_counts_per_s2 - before.acceleration_counts_per_s2).abs();
            assert!(
                acceleration_step <= jerk * STEP_S * (1.0 + 1e-6) + 1e-6,
                "acceleration jumps by {acceleration_step} at {at} s"
            );
        }
    }
    let end = profile.end();
    let last = samples[samples.len() - 1];
    assert_eq!(last, end);
    let just_before = profile.sample(profile.duration_s() - 1e-12);
    assert!((just_before.position_counts - end.position_counts).abs() < 1e-6);
    assert!(just_before.velocity_counts_per_s.abs() < 1e-3);
    samples
}

#[test]
fn a_move_from_rest_holds_its_limits_and_takes_its_closed_form_time() {
    for jerk in [true, false] {
        let limits = paper_limits(jerk);
        let from = Kinematic::at_rest(0.0);
        let profile = Profile::to_target(from, 1000.0, &limits);
        let samples = check_shape(&profile, from, &limits);
        assert_eq!(profile.end(), Kinematic::at_rest(1000.0));
        // No overshoot, never backwards.
        for pair in samples.windows(2) {
            assert!(pair[1].position_counts >= pair[0].position_counts - 1e-9);
            assert!(pair[1].position_counts <= 1000.0 + 1e-9);
        }
        // The speed limit is reached: T = D/V + V/A (+ A/J with a jerk limit).
        let expected = 1000.0 / limits.velocity_counts_per_s
            + limits.velocity_counts_per_s / limits.acceleration_counts_per_s2
            + limits
                .jerk_counts_per_s3
                .map_or(0.0, |j| limits.acceleration_counts_per_s2 / j);
        assert!(
            (profile.duration_s() - expected).abs() < 1e-9,
            "{} s, expected {expected} s",
            profile.duration_s()
        );
        let peak = samples
            .iter()
            .map(|s| s.velocity_counts_per_s)
            .fold(0.0, f64::max);
        assert!((peak - limits.velocity_counts_per_s).abs() < 1e-6);
    }
}

#[test]
fn short_moves_reach_neither_limit_and_still_end_on_target() {
    for jerk in [true, false] {
        let limits = paper_limits(jerk);
        for target in [1.0, -3.0, 40.0, -150.0] {
            let from = Kinematic::at_rest(10.0);
            let profile = Profile::to_target(from, target, &limits);
            check_shape(&profile, from, &limits);
            assert_eq!(profile.end().position_counts, target);
        }
    }
}

/// Replaces the move in progress at `switch_s` and checks the whole path.
fn replan(first_target: f64, switch_s: f64, second_target: f64, jerk: bool) {
    let limits = paper_limits(jerk);
    let first = Profile::to_target(Kinematic::at_rest(0.0), first_target, &limits);
    let at_switch = first.sample(switch_s);
    let second = Profile::to_target(at_switch, second_target, &limits);
    check_shape(&second, at_switch, &limits);
    assert_eq!(second.end().position_counts, second_target);
}

#[test]
fn a_move_replaced_while_moving_continues_from_the_reference() {
    for jerk in [true, false] {
        // Accelerating, cruising, decelerating; further on, back behind,
        // just ahead (too close to stop in time), and onto the same target.
        for switch_s in [0.02, 0.05, 0.3, 0.76, 0.8] {
            for second in [3000.0, 200.0, -500.0, 1000.0, 1010.0] {
                replan(1000.0, switch_s, second, jerk);
            }
        }
    }
}

#[test]
fn a_stop_slows_to_rest_without_turning_back() {
    for jerk in [true, false] {
        let limits = paper_limits(jerk);
        let first = Profile::to_target(Kinematic::at_rest(0.0), -1000.0, &limits);
        for switch_s in [0.01, 0.05, 0.4, 0.8] {
            let from = first.sample(switch_s);
            let stop = Profile::stop(from, &limits);
            let samples = check_shape(&stop, from, &limits);
            for sample in &samples {
                assert!(sample.velocity_counts_per_s <= 1e-9, "turned back");
            }
            // Braking from cruise takes the ramp's time and no more.
            if switch_s == 0.4 {
                let expected = limits.velocity_counts_per_s / limits.acceleration_counts_per_s2
                    + limits
                        .jerk_counts_per_s3
                        .map_or(0.0, |j| limits.acceleration_counts_per_s2 / j);
                assert!((stop.duration_s() - expected).abs() < 1e-9);
            }
        }
    }
}

/// A small deterministic generator, so the test needs no crate.
struct Lcg(u64);

impl Lcg {
    fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn between(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.unit()
    }
}

#[test]
fn any_state_within_the_limits_reaches_any_target() {
    let mut random = Lcg(7);
    for case in 0..400 {
        let jerk = case % 3 != 0;
        let limits = MotionLimits::new(
            random.between(200.0, 5000.0),
            random.between(100.0, 50_000.0),
            jerk.then(|| random.between(1000.0, 2e6)),
        )
        .unwrap();
        // A state a profile within these limits can be in: bringing the
        // acceleration to zero does not take the speed past the limit.
        let acceleration = if jerk {
            random.between(-1.0, 1.0) * limits.acceleration_counts_per_s2
        } else {
            0.0
        };
        let settling = limits
            .jerk_counts_per_s3
            .map_or(0.0, |j| acceleration * acceleration.abs() / (2.0 * j));
        let top = limits.velocity_counts_per_s;
        let from = Kinematic {
            position_counts: random.between(-2000.0, 2000.0),
            velocity_counts_per_s: random
                .between(-top, top)
                .clamp(-top - settling, top - settling),
            acceleration_counts_per_s2: acceleration,
        };
        let target = random.between(-2000.0, 2000.0).round();
        let profile = Profile::to_target(from, target, &limits);
        // No slower than braking, then twice a move from rest over the
        // distance with the braking added.
        let (speed, accel) = (
            from.velocity_counts_per_s.abs(),
            limits.acceleration_counts_per_s2,
        );
        let jerk_time = limits.jerk_counts_per_s3.map_or(0.0, |j| accel / j);
        let distance = (target - from.position_counts).abs() + speed * speed / accel;
        let bound = from.acceleration_counts_per_s2.abs() / accel * jerk_time
            + speed / accel
            + jerk_time
            + 2.0 * (distance / top + top / accel + jerk_time);
        assert!(
            profile.duration_s() <= bound,
            "case {case}: {} s",
            profile.duration_s()
        );
        check_shape(&profile, from, &limits);
        assert_eq!(profile.end().position_counts, target, "case {case}");
    }
}

#[test]
fn the_reference_feeds_forward_and_comes_to_rest() {
    let limits = paper_limits(true);
    let mut reference = Reference::new(0.001_024);
    reference.hold(0.0);
    reference.move_to(1000.0, &limits);
    let mut last = reference.now();
    let mut ticks = 0;
    while reference.motion() != usm_control::motion::Motion::Idle {
        let ahead = reference.ahead_counts(2);
        let now = reference.advance(1, &mut NoPoints);
        reference.advance(0, &mut NoPoints);
        assert!(now.position_counts >= last.position_counts);
        assert!(ahead >= now.position_counts - 1e-9);
        last = now;
        ticks += 1;
        assert!(ticks < 2000, "the move never ended");
    }
    assert_eq!(reference.now(), Kinematic::at_rest(1000.0));
    // 0.845 s of profile at 1.024 ms a tick.
    assert_eq!(ticks, (0.845 / 0.001_024_f64).ceil() as u32);
}

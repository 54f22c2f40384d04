//! Braking that anticipates the motor's lag, for a held reference (a step).
//!
//! The eq. (3) law looks d ticks ahead, so on a long step it keeps the phase
//! near its limit until a few counts from the target; a rotor with a speed
//! lag τ then runs on past it, whatever the law does next (12 counts at
//! 170°/s and 8 ms). With the drive off such a rotor coasts v·τ: so once
//! that reaches the target the drive is turned off, the rotor coasts onto
//! it, and the law takes over again for the last counts. τ is measured
//! from the motor (`lag`). The last count itself is planned from rest
//! (`short_move`).

use crate::course::Course;

/// Whether to coast this tick: the reference is held at `setpoint_counts`,
/// the rotor moves towards it, and with the drive off it would come to rest
/// on or past it. `y_recent` holds y(k), y(k−1), … (at least two entries);
/// `lag_ticks` is the estimator's (in (0, `MAX_LAG_TICKS`]);
/// `driven_speed` the speed this tick's drive would take the rotor
/// towards, counts per tick (0 when not known).
pub fn should_coast(
    lag_ticks: f64,
    y_recent: &[f64],
    setpoint_counts: f64,
    driven_speed: f64,
) -> bool {
    let (Some(&now), Some(&before), Some(&oldest)) =
        (y_recent.first(), y_recent.get(1), y_recent.last())
    else {
        return false;
    };
    let remaining = setpoint_counts - now;
    let direction = remaining.signum();
    // Still moving towards the target over the history (a creeping rotor
    // moves a count every few ticks), and not last away from it.
    if remaining.abs() < 1.0
        || (now - oldest) * direction <= 0.0
        || (now - before) * direction < 0.0
    {
        return false;
    }
    // Not coasting now means one more tick of drive before the next
    // chance: brake if the coast from there would reach the target, or
    // come within the count the encoder cannot resolve. A first-order
    // rotor going at ω, driven one tick towards v and then let coast,
    // comes to rest ω·τ + v from here, whatever ω: so the tick's drive
    // counts at the speed it drives towards. Just off rest the counts
    // moved give that speed; otherwise it is the speed now, or the
    // drive's from the measured top speed where that is faster (a rotor
    // slowed by a coast and driven again at tens of degrees).
    let speed = speed_towards(y_recent, direction);
    let (speed, next_tick) = match speed_from_rest(lag_ticks, y_recent, direction) {
        Some(from_rest) if from_rest.now > speed => (from_rest.now, from_rest.driven),
        _ => (speed, speed.max(driven_speed)),
    };
    speed * lag_ticks + next_tick + 1.0 >= remaining.abs()
}

/// A coast aims this far short of the target's count, counts, from the
/// reading: the rotor lies anywhere in the count it reads, so an exact
/// coast comes to rest within half a count of the target count's lower
/// edge, never past the count; in the count below it where the rotor lay
/// in the lower half of its count at the brake (docs/reproduction.md §5,
/// "From where inside the count"). Aimed 0.25, 0 or 0.75 short instead
/// (with the learner's breakaway margin at 2°): 139, 132 and 157 motors
/// of 330 meet every target from every start, against 154.
const AIM_SHORT_COUNTS: f64 = 0.5;
/// The course's average speed is at least this share of the top speed: a
/// cruise.
const CRUISE_SHARE: f64 = 0.9;

/// The brake's first tick out of a cruise at the phase limit: the speed to
/// drive towards for this one tick, counts per tick, before the coast, or 0
/// for none. Coasting from now the rotor comes to rest ω·τ on; a tick
/// towards v adds v to that (see [`should_coast`]). The brake comes on a
/// tick before the coast would pass the target, so coasting from now ends
/// anywhere up to a tick's travel short, and the rest is a re-drive from
/// rest; this tick drives that gap instead. ω is the larger of the top
/// speed (`top_speed`, measured) and the course's average; nothing unless
/// the course shows a cruise near the top speed, where both are known.
pub fn last_tick_speed(
    lag_ticks: f64,
    y_recent: &[f64],
    setpoint_counts: f64,
    top_speed: f64,
) -> f64 {
    let Some(&now) = y_recent.first() else {
        return 0.0;
    };
    let ticks = y_recent.len() - 1;
    if ticks == 0 {
        return 0.0;
    }
    let remaining = setpoint_counts - now;
    let average = average_towards(y_recent, remaining.signum(), ticks);
    if average < CRUISE_SHARE * top_speed {
        return 0.0;
    }
    let coast = average.max(top_speed) * lag_ticks;
    (remaining.abs() - AIM_SHORT_COUNTS - coast).clamp(0.0, top_speed)
}

/// Whether a coast goes on: the drive was off last tick (the brake, or a
/// pulse), the reference is held, and the rotor still came a count or
/// more towards the target over the last two ticks, more than a count
/// from it. Driven again while it slows, the rotor passes the target: the
/// law, which knows no lag, answers the counts still to go with tens of
/// degrees, and a tick or two of that under a lag of several ms carries
/// it a dozen counts (motor 13 of the family: 43° and 31° from 971 came
/// to rest on 983). On a flickering reading two readings say little (a
/// flicker of a count looks like motion, one the other way like a stop):
/// there the course's mean and trend stand for them, as the dead-zone
/// learner judges them.
pub fn keeps_coasting(course: &Course, setpoint_counts: f64) -> bool {
    let y_recent = course.readings;
    let (Some(&now), Some(&two_ticks_ago)) = (y_recent.first(), y_recent.get(2)) else {
        return false;
    };
    let (remaining, moved) = if course.flickers {
        (
            setpoint_counts - course.mean_counts(),
            course.trend_counts(),
        )
    } else {
        (setpoint_counts - now, now - two_ticks_ago)
    };
    remaining.abs() > 1.0 && moved * remaining.signum() >= 1.0
}

/// Counts a rotor must have moved since rest before its speed is taken
/// from them.
const MIN_MOVED_COUNTS: f64 = 2.0;

/// A rotor that has just left rest, as first-order lag sees it: its speed
/// now, and the speed it is driven towards (the travel one more tick of
/// drive adds to the coast), both counts per tick.
struct FromRest {
    now: f64,
    driven: f64,
}

/// Just after leaving rest the rotor is still gaining speed, so the last
/// ticks' average is well below its speed now (about half of it two ticks
/// into a 7.8 ms lag): the course since rest then says more. Driven for k
/// ticks towards v from rest, it has moved v·(k − τ·e) and goes at v·e,
/// with e = 1 − e^(−k/τ). None unless the two oldest readings are at rest,
/// it left them two or more ticks ago and has moved two counts or more
/// (before that, the counts moved are mostly the encoder's rounding, which
/// under a long lag this multiplies: at k = 2 and τ = 40 ticks, v is 20
/// times the counts moved).
fn speed_from_rest(lag_ticks: f64, y_recent: &[f64], direction: f64) -> Option<FromRest> {
    let (&rest, older) = y_recent.split_last()?;
    if older.last() != Some(&rest) {
        return None;
    }
    // The drive began with the newest reading still at rest.
    let ticks = y_recent.iter().position(|&y| y == rest)?;
    let moved = (y_recent[0] - rest) * direction;
    if ticks < 2 || moved < MIN_MOVED_COUNTS {
        return None;
    }
    let ticks = ticks as f64;
    let gained = -(-ticks / lag_ticks).exp_m1();
    let now = moved * gained / (ticks - lag_ticks * gained);
    Some(FromRest {
        now,
        driven: now / gained,
    })
}

/// The rotor's speed towards the target, counts per tick: the larger of the
/// last two ticks' and the whole history's average, so that neither the
/// encoder's quantisation nor an acceleration makes it look slower than it
/// is (a speed seen too high brakes early, which costs a few ticks; seen
/// too low it overshoots).
fn speed_towards(y_recent: &[f64], direction: f64) -> f64 {
    let recent = average_towards(y_recent, direction, 2.min(y_recent.len() - 1));
    let longer = average_towards(y_recent, direction, y_recent.len() - 1);
    recent.max(longer)
}

/// The rotor's average speed towards `direction` over the last `ticks`
/// ticks of `y_recent` (y(k), y(k−1), …), counts per tick.
fn average_towards(y_recent: &[f64], direction: f64, ticks: usize) -> f64 {
    (y_recent[0] - y_recent[ticks]) * direction / ticks as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coasts_once_the_coast_reaches_the_target_and_not_before() {
        // 5 counts a tick and 8 ticks of lag: a coast of 40 counts.
        let up = |now: f64| [now, now - 5.0, now - 10.0, now - 15.0];
        assert!(!should_coast(8.0, &up(950.0), 1000.0, 0.0));
        assert!(should_coast(8.0, &up(965.0), 1000.0, 0.0));
        let down = |now: f64| [now, now + 5.0, now + 10.0, now + 15.0];
        assert!(should_coast(8.0, &down(-965.0), -1000.0, 0.0));
        assert!(!should_coast(8.0, &down(-950.0), -1000.0, 0.0));
        // A shorter lag coasts later.
        assert!(!should_coast(2.0, &up(965.0), 1000.0, 0.0));
        assert!(should_coast(2.0, &up(991.0), 1000.0, 0.0));
    }

    #[test]
    fn a_rotor_just_off_rest_is_braked_for_the_speed_it_is_gaining() {
        // Two ticks from rest under an 8-tick lag, 2 counts moved: going
        // 1.9 counts a tick now, and driven towards 8.7.
        let course = [2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        // The last tick's count alone would coast 8 · 1 + 1 + 1 counts.
        assert!(should_coast(8.0, &course, 20.0, 0.0));
        assert!(!should_coast(8.0, &course, 30.0, 0.0));
        // Its speed now, and the speed the drive takes it to.
        let from_rest = speed_from_rest(8.0, &course, 1.0).expect("it left rest");
        assert!((from_rest.now - 1.9).abs() < 0.05, "{}", from_rest.now);
        assert!((from_rest.driven - 8.7).abs() < 0.1, "{}", from_rest.driven);
        // One tick off rest, or with no rest in the course: no such estimate.
        assert!(speed_from_rest(8.0, &[1.0, 0.0, 0.0, 0.0], 1.0).is_none());
        assert!(speed_from_rest(8.0, &[9.0, 7.0, 5.0, 3.0], 1.0).is_none());
    }

    #[test]
    fn a_slow_rotor_driven_fast_is_braked_for_the_speed_the_drive_gives() {
        // A count a tick, 12 to go under an 8-tick lag: the coast alone
        // (8 + 1 + 1) stops short; a tick towards 4 counts a tick does not.
        let slowing = [970.0, 969.0, 968.0, 967.0];
        assert!(!should_coast(8.0, &slowing, 982.0, 0.0));
        assert!(!should_coast(8.0, &slowing, 982.0, 1.0));
        assert!(should_coast(8.0, &slowing, 982.0, 4.0));
    }

    #[test]
    fn the_last_tick_out_of_a_cruise_drives_what_the_coast_leaves_short() {
        // 5 counts a tick and 8 ticks of lag: the coast from 955 ends on
        // 995, 4.5 short of 1000 less half a count.
        let cruise = |now: f64| [now, now - 5.0, now - 10.0, now - 15.0];
        assert_eq!(last_tick_speed(8.0, &cruise(955.0), 1000.0, 5.0), 4.5);
        // The gap is the tick's at most, and none once the coast reaches.
        assert_eq!(last_tick_speed(8.0, &cruise(940.0), 1000.0, 5.0), 5.0);
        assert_eq!(last_tick_speed(8.0, &cruise(960.0), 1000.0, 5.0), 0.0);
        // Either way.
        let down = |now: f64| [now, now + 5.0, now + 10.0, now + 15.0];
        assert_eq!(last_tick_speed(8.0, &down(-957.0), -1000.0, 5.0), 2.5);
        // Not at cruise (still gaining speed), or no top speed measured:
        // nothing, the coast alone.
        let gaining = [960.0, 958.0, 957.0, 956.0];
        assert_eq!(last_tick_speed(8.0, &gaining, 1000.0, 5.0), 0.0);
        assert_eq!(last_tick_speed(8.0, &cruise(955.0), 1000.0, 0.0), 0.0);
        // A course faster than the top speed measured counts at its own.
        assert_eq!(last_tick_speed(8.0, &cruise(958.0), 1000.0, 4.5), 1.5);
    }

    #[test]
    fn a_coast_goes_on_while_the_rotor_still_comes_towards_the_target() {
        let keeps = |readings: &[f64], target: f64| keeps_coasting(&Course::new(readings), target);
        // A count in two ticks, nine to go: still coasting, either way.
        assert!(keeps(&[971.0, 970.0, 970.0], 980.0));
        assert!(keeps(&[-971.0, -970.0, -970.0], -980.0));
        // At rest, moving away, or in the last count: over.
        assert!(!keeps(&[971.0, 971.0, 971.0], 980.0));
        assert!(!keeps(&[983.0, 982.0, 981.0], 980.0));
        assert!(!keeps(&[979.0, 978.0, 977.0], 980.0));
        assert!(!keeps(&[971.0], 980.0));
    }

    #[test]
    fn on_a_flickering_reading_the_coast_follows_the_course_trend() {
        let keeps = |readings: &[f64]| {
            let course = Course::new(readings);
            assert!(course.flickers, "{readings:?}");
            keeps_coasting(&course, 980.0)
        };
        // At rest on 970, the reading a count up now: no motion in the
        // course, the coast is over (two readings said it went on).
        assert!(!keeps(&[
            971.0, 970.0, 970.0, 969.0, 970.0, 971.0, 970.0, 970.0
        ]));
        // Still coming on, about a count a tick, with the flicker on top
        // (the reading now a count behind the one two ticks ago, which
        // said it had stopped): it goes on.
        assert!(keeps(&[
            969.0, 971.0, 970.0, 968.0, 969.0, 966.0, 964.0, 963.0
        ]));
    }

    #[test]
    fn a_rotor_at_rest_moving_away_or_on_target_is_left_to_the_law() {
        assert!(!should_coast(8.0, &[995.0, 995.0, 995.0], 1000.0, 0.0));
        assert!(!should_coast(8.0, &[995.0, 996.0, 997.0], 1000.0, 0.0));
        assert!(!should_coast(8.0, &[1000.0, 995.0, 990.0], 1000.0, 0.0));
    }
}

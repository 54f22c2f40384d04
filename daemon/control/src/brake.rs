//! Braking that anticipates the motor's lag, for a held reference (a step).
//!
//! The eq. (3) law looks d ticks ahead, so on a long step it keeps the phase
//! near its limit until a few counts from the target; a rotor with a speed
//! lag τ then runs on past it, whatever the law does next (12 counts at
//! 170°/s and 8 ms). With the drive off such a rotor coasts v·τ: so once
//! that reaches the target the drive is turned off, the rotor coasts onto
//! it, and the law takes over again for the last counts. τ is measured
//! from the motor (`lag`).

/// Whether to coast this tick: the reference is held at `setpoint_counts`,
/// the rotor moves towards it, and with the drive off it would come to rest
/// on or past it. `y_recent` holds y(k), y(k−1), … (at least two entries).
pub fn should_coast(lag_ticks: f64, y_recent: &[f64], setpoint_counts: f64) -> bool {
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
    // Not coasting now means one more tick of travel before the next
    // chance: brake if the coast from there would reach the target, or
    // come within the count the encoder cannot resolve.
    speed_towards(y_recent, direction) * (lag_ticks + 1.0) + 1.0 >= remaining.abs()
}

/// The rotor's speed towards the target, counts per tick: the larger of the
/// last two ticks' and the whole history's average, so that neither the
/// encoder's quantisation nor an acceleration makes it look slower than it
/// is (a speed seen too high brakes early, which costs a few ticks; seen
/// too low it overshoots).
fn speed_towards(y_recent: &[f64], direction: f64) -> f64 {
    let average = |ticks: usize| (y_recent[0] - y_recent[ticks]) * direction / ticks as f64;
    let recent = average(2.min(y_recent.len() - 1));
    let longer = average(y_recent.len() - 1);
    recent.max(longer)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coasts_once_the_coast_reaches_the_target_and_not_before() {
        // 5 counts a tick and 8 ticks of lag: a coast of 40 counts.
        let up = |now: f64| [now, now - 5.0, now - 10.0, now - 15.0];
        assert!(!should_coast(8.0, &up(950.0), 1000.0));
        assert!(should_coast(8.0, &up(965.0), 1000.0));
        let down = |now: f64| [now, now + 5.0, now + 10.0, now + 15.0];
        assert!(should_coast(8.0, &down(-965.0), -1000.0));
        assert!(!should_coast(8.0, &down(-950.0), -1000.0));
        // A shorter lag coasts later.
        assert!(!should_coast(2.0, &up(965.0), 1000.0));
        assert!(should_coast(2.0, &up(991.0), 1000.0));
    }

    #[test]
    fn a_rotor_at_rest_moving_away_or_on_target_is_left_to_the_law() {
        assert!(!should_coast(8.0, &[995.0, 995.0, 995.0], 1000.0));
        assert!(!should_coast(8.0, &[995.0, 996.0, 997.0], 1000.0));
        assert!(!should_coast(8.0, &[1000.0, 995.0, 990.0], 1000.0));
    }
}

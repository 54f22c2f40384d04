//! How the rotor moves, from the encoder's last readings: where a move, a
//! stop or a wave starts from when the reference is a step the rotor has
//! not reached yet. Fixed size and no allocation: the loop's tick feeds it.

use super::profile::Kinematic;

/// Readings the speed is taken over (8 ms at the default period): a noisy
/// reading's flicker of a count moves it by an eighth of a count a tick.
const WINDOW_TICKS: usize = 8;
const SLOTS: usize = WINDOW_TICKS + 1;

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MeasuredMotion {
    /// The readings and the period each was taken in, the newest at
    /// `newest`.
    readings: [(i64, u64); SLOTS],
    newest: usize,
    count: usize,
}

impl MeasuredMotion {
    /// This tick's reading, taken in period `tick` (skipped periods count).
    pub fn push(&mut self, position_counts: i64, tick: u64) {
        self.newest = (self.newest + 1) % SLOTS;
        self.readings[self.newest] = (position_counts, tick);
        self.count = (self.count + 1).min(SLOTS);
    }

    /// The rotor at its last reading, with its mean speed over the window
    /// (periods `period_s` apart); at rest before two readings.
    pub fn kinematic(&self, period_s: f64) -> Kinematic {
        let (newest, newest_tick) = self.readings[self.newest];
        let (oldest, oldest_tick) = self.readings[(self.newest + SLOTS + 1 - self.count) % SLOTS];
        let seconds = newest_tick.saturating_sub(oldest_tick) as f64 * period_s;
        let velocity_counts_per_s = if self.count >= 2 && seconds > 0.0 {
            (newest - oldest) as f64 / seconds
        } else {
            0.0
        };
        Kinematic {
            position_counts: newest as f64,
            velocity_counts_per_s,
            acceleration_counts_per_s2: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PERIOD_S: f64 = 1e-3;

    #[test]
    fn the_speed_is_the_mean_over_the_window() {
        let mut measured = MeasuredMotion::default();
        assert_eq!(measured.kinematic(PERIOD_S), Kinematic::at_rest(0.0));
        measured.push(100, 0);
        assert_eq!(measured.kinematic(PERIOD_S), Kinematic::at_rest(100.0));
        // 5 counts a tick: 5000 counts/s, at the newest reading.
        for tick in 1..=20 {
            measured.push(100 + 5 * tick, tick as u64);
        }
        let now = measured.kinematic(PERIOD_S);
        assert_eq!(now.position_counts, 200.0);
        assert!((now.velocity_counts_per_s - 5000.0).abs() < 1e-6, "{now:?}");
        // Only the last 8 ticks count: stopped for 8, at rest.
        for tick in 21..21 + WINDOW_TICKS as u64 {
            measured.push(200, tick);
        }
        assert_eq!(measured.kinematic(PERIOD_S).velocity_counts_per_s, 0.0);
        // Going down two periods a reading (a period skipped each time):
        // 3 counts a period.
        let last = 20 + WINDOW_TICKS as u64;
        for step in 1..=WINDOW_TICKS as i64 {
            measured.push(200 - 6 * step, last + 2 * step as u64);
        }
        let down = measured.kinematic(PERIOD_S).velocity_counts_per_s;
        assert!((down + 3000.0).abs() < 1e-6, "{down}");
    }

    #[test]
    fn a_window_not_yet_full_uses_the_readings_it_has() {
        let mut measured = MeasuredMotion::default();
        measured.push(0, 0);
        measured.push(-2, 1);
        measured.push(-4, 2);
        let now = measured.kinematic(PERIOD_S);
        assert_eq!(now.position_counts, -4.0);
        assert!((now.velocity_counts_per_s + 2000.0).abs() < 1e-6, "{now:?}");
    }
}

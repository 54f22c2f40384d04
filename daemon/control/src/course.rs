//! The controller's last readings as the brake, the dead-zone learner and
//! the on-target test judge them: whether they
//! flicker (the encoder's noise, not the rotor, moves them), and the mean,
//! trend and median that stand for a flickering reading. Judged once a tick.

use crate::state::HISTORY_LEN;

/// Readings a course holds at most: y(k) and the controller's history.
pub const COURSE_LEN: usize = HISTORY_LEN + 1;

/// A reading flickers when it turns back this often within the course: a
/// rotor that turns at the peak of a wave, or after passing the target,
/// does so once.
const MIN_FLICKERS: usize = 2;

/// The controller's readings y(k), y(k−1), … (at least one for the
/// learner; at most [`COURSE_LEN`]), and whether they flicker.
#[derive(Debug, Clone, Copy)]
pub struct Course<'a> {
    pub readings: &'a [f64],
    pub flickers: bool,
}

impl<'a> Course<'a> {
    pub fn new(readings: &'a [f64]) -> Course<'a> {
        Course {
            readings,
            flickers: direction_changes(readings) >= MIN_FLICKERS,
        }
    }

    /// The readings' mean, counts (0 for none).
    pub fn mean_counts(&self) -> f64 {
        mean(self.readings)
    }

    /// How far the mean of the newer half of the readings lies from the
    /// older half's, counts: the motion a flickering reading still shows.
    /// Two turns take at least four readings, so both halves hold two.
    pub fn trend_counts(&self) -> f64 {
        let half = self.readings.len() / 2;
        mean(&self.readings[..half]) - mean(&self.readings[half..])
    }

    /// The readings' median, counts (0 for none), sorted on the stack: of
    /// the first [`COURSE_LEN`] readings.
    pub fn median_counts(&self) -> f64 {
        let mut buffer = [0.0; COURSE_LEN];
        let count = self.readings.len().min(COURSE_LEN);
        let sorted = &mut buffer[..count];
        sorted.copy_from_slice(&self.readings[..count]);
        sorted.sort_unstable_by(f64::total_cmp);
        let half = count / 2;
        match count {
            0 => 0.0,
            _ if count.is_multiple_of(2) => (sorted[half - 1] + sorted[half]) / 2.0,
            _ => sorted[half],
        }
    }
}

fn mean(readings: &[f64]) -> f64 {
    if readings.is_empty() {
        return 0.0;
    }
    readings.iter().sum::<f64>() / readings.len() as f64
}

/// How often the readings turn back (y(k), y(k−1), …; ticks without a
/// change do not count).
fn direction_changes(course: &[f64]) -> usize {
    let mut changes = 0;
    let mut last = 0.0;
    for pair in course.windows(2).filter(|pair| pair[0] != pair[1]) {
        let step = (pair[0] - pair[1]).signum();
        if last != 0.0 && step != last {
            changes += 1;
        }
        last = step;
    }
    changes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_of_an_even_course_is_between_its_middle_readings() {
        let course = [3.0, 1.0, 2.0, 10.0, 2.0, 1.0, 3.0, 2.0];
        assert_eq!(Course::new(&course).median_counts(), 2.0);
        assert_eq!(Course::new(&[1.0, 4.0]).median_counts(), 2.5);
        assert_eq!(Course::new(&[5.0, 1.0, 4.0]).median_counts(), 4.0);
        assert_eq!(Course::new(&[]).median_counts(), 0.0);
    }
}

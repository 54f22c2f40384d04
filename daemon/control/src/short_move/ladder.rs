//! The partial bursts' phases as sin φ, worked out once, and a lookup of
//! where any sin φ falls among them: the plan places every motor of the
//! grid on this ladder, and a binary search over 180 rungs for each of
//! 4032 motors was half of a planning tick's cost.

/// Partial phases are tried this far apart, degrees, up to the limit.
pub const PHASE_STEP_DEG: f64 = 0.5;
/// Rungs up to 90°.
pub const RUNGS: usize = 180;
/// Equal slices of sin φ in [0, 1] the lookup keeps a count for.
const SLICES: usize = 1024;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ladder {
    /// sin φ of the partial burst `index`: (index + 1)·[`PHASE_STEP_DEG`].
    sins: [f64; RUNGS],
    /// For each slice, the rungs in the slices below it: where a count of
    /// the rungs at or below a sin φ in that slice starts.
    below: [u8; SLICES + 1],
}

const _: () = assert!(RUNGS <= u8::MAX as usize);

impl Default for Ladder {
    fn default() -> Self {
        let mut sins = [0.0; RUNGS];
        for (index, sin) in sins.iter_mut().enumerate() {
            *sin = rung_sin(index);
        }
        let mut below = [0u8; SLICES + 1];
        let mut rung = 0;
        for (slice, count) in below.iter_mut().enumerate() {
            while rung < RUNGS && slice_of(sins[rung]) < slice {
                rung += 1;
            }
            // RUNGS fits a u8 (asserted above).
            *count = rung as u8;
        }
        Ladder { sins, below }
    }
}

impl Ladder {
    /// The rungs below `partial`, weakest first.
    pub fn sins(&self, partial: usize) -> &[f64] {
        &self.sins[..partial.min(RUNGS)]
    }

    /// How many of the rungs below `partial` are at or below `sin`: what
    /// `sins(partial).partition_point(|&rung| rung <= sin)` gives. A rung
    /// in a lower slice is below `sin` (the slice of a number never falls
    /// as it grows), so the count starts there and steps over the few
    /// rungs of `sin`'s own slice.
    pub fn count_at_most(&self, sin: f64, partial: usize) -> usize {
        let partial = partial.min(RUNGS);
        let mut count = usize::from(self.below[slice_of(sin)]).min(partial);
        while count < partial && self.sins[count] <= sin {
            count += 1;
        }
        count
    }
}

/// sin φ of the partial burst `index`.
pub fn rung_sin(index: usize) -> f64 {
    ((index + 1) as f64 * PHASE_STEP_DEG).to_radians().sin()
}

/// The slice of [0, 1] `sin` falls in (below 0 and NaN the first, 1 and
/// over the last).
fn slice_of(sin: f64) -> usize {
    // The cast saturates: NaN and negatives give 0.
    ((sin * SLICES as f64) as usize).min(SLICES)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lookup_counts_as_a_search_does() {
        let ladder = Ladder::default();
        let mut probes: Vec<f64> = (0..=20_000)
            .map(|step| f64::from(step) / 20_000.0)
            .collect();
        // The rungs themselves and their neighbouring numbers, where a
        // slice's edge could misplace them.
        for index in 0..RUNGS {
            let rung = rung_sin(index);
            probes.extend([rung, rung.next_down(), rung.next_up()]);
        }
        probes.extend([-0.5, 1.5, f64::NAN, f64::INFINITY, f64::NEG_INFINITY]);
        for partial in [0, 1, 7, 60, 179, RUNGS, RUNGS + 5] {
            let rungs = ladder.sins(partial);
            for &sin in &probes {
                let searched = rungs.partition_point(|&rung| rung <= sin);
                assert_eq!(
                    ladder.count_at_most(sin, partial),
                    searched,
                    "{sin} {partial}"
                );
            }
        }
    }
}

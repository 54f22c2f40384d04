//! The last count in pulses, for a held reference (a step). A rotor at
//! rest one count from the target, driven on, creeps: the encoder shows
//! the target's count only once the rotor is in it, and by then, under a
//! lag of several ms, it carries a coast of more than a count
//! (docs/reproduction.md §5). So there the drive is off but for one tick
//! in every 2τ + 1 (τ in ticks): each pulse moves the rotor a fraction of
//! a count and has died out before the next.

/// The period, in lags (plus one tick).
const PERIOD_LAGS: f64 = 2.0;
/// Each pulse is stronger than the one before by this, while the reading
/// has not changed: the rotor's breakaway for a pulse of one tick lies
/// above the dead-zone the learner knows, which holds for a steady drive.
const STEP_DEG: f64 = 2.0;

/// This tick of the last count.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pulse {
    /// Whether the drive is on this tick.
    pub drive: bool,
    /// What the pulse adds to the compensated phase, degrees (≥ 0).
    pub boost_deg: f64,
}

/// The tick `ticks_at_rest` ticks after the reading last changed, under a
/// lag of `lag_ticks`, `ticks_stalled` ticks into the last count: the
/// first pulse comes after 2τ at rest, so that a coast into the last count
/// has ended, and each is stronger by the pulses that came before since
/// the rotor last moved (a rest on the target before the move does not
/// count: the dead-zone learner's stall counter starts at a new target).
/// `lag_ticks` is the estimator's, in (0, `MAX_LAG_TICKS`]: a period of
/// at most 81 ticks.
pub fn last_count_pulse(lag_ticks: f64, ticks_at_rest: u32, ticks_stalled: u32) -> Pulse {
    let period = (PERIOD_LAGS * lag_ticks).ceil() as u32 + 1;
    Pulse {
        drive: ticks_at_rest % period == period - 1,
        boost_deg: f64::from(ticks_stalled / period) * STEP_DEG,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_count_is_driven_one_tick_in_two_lags_each_stronger() {
        let pulses: Vec<(u32, f64)> = (0..40)
            .map(|ticks| (ticks, last_count_pulse(8.0, ticks, ticks)))
            .filter(|(_, pulse)| pulse.drive)
            .map(|(ticks, pulse)| (ticks, pulse.boost_deg))
            .collect();
        assert_eq!(pulses, [(16, 0.0), (33, STEP_DEG)]);
        // Without lag, every tick, as the law alone would.
        assert!((0..4).all(|ticks| last_count_pulse(0.0, ticks, ticks).drive));
        // A long rest before the move makes the first pulse no stronger.
        assert_eq!(last_count_pulse(8.0, 3399, 16).boost_deg, 0.0);
    }
}

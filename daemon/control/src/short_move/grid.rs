//! The motors a short move may be driving: a grid over the top speed that
//! way, the dead-zone and a load, the travel of a burst on each, and which
//! of them are still consistent (one bit each).

/// What the stator's hold takes off a burst's travel at most, counts
/// (τ·holding speed: 8.5 ticks at 2°/s of 10 000 counts a turn).
pub const HOLD_LOSS_COUNTS: f64 = 0.5;
/// The grid: top speeds, dead-zones of 1–12° by 1°, and loads of −32.5 %
/// to +32.5 % by 5 % (the family spans 1–10° and ±30 %).
const SPEEDS: usize = 24;
const DEAD_ZONES: usize = 12;
const LOADS: usize = 14;
pub const CELLS: usize = SPEEDS * DEAD_ZONES * LOADS;
/// Words of the grid's membership bits.
pub const GRID_WORDS: usize = 64;
const _: () = assert!(CELLS <= GRID_WORDS * 64);
/// Top speeds (at 90°) the grid spans before any is measured, counts per
/// tick (0.3–12: 10–430°/s at 10 000 counts a turn).
const PRIOR_SPEEDS: (f64, f64) = (0.3, 12.0);

/// A burst: sin φ for `ticks` ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Burst {
    pub sin: f64,
    pub ticks: u32,
}

/// The grid's axes, worked out once (the top speeds again when the
/// grid's centre changes). A motor of the grid has a top speed V that way
/// at 90°, a dead-zone φ_dz and a load's share `against` the motion (< 0
/// helps it); its steady speed past the dead-zone is
/// A·(sin φ − sin φ_dz)/(1 − sin φ_dz) − against·A, A = V/(1 − against).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axes {
    full_speeds: [f64; SPEEDS],
    /// Half the step between two speeds, a share: a motor of the grid
    /// stands for the speeds that far either side.
    pub speed_tolerance: f64,
    dead_zone_sins: [f64; DEAD_ZONES],
    /// 1/(1 − sin φ_dz).
    dead_zone_gains: [f64; DEAD_ZONES],
    loads: [f64; LOADS],
    /// 1/(1 − against).
    load_gains: [f64; LOADS],
}

impl Axes {
    /// Centred on `measured_speed` ± `span` of it, or the prior span.
    pub fn new(measured_speed: f64, span: f64) -> Axes {
        let mut axes = Axes {
            full_speeds: [0.0; SPEEDS],
            speed_tolerance: 0.0,
            dead_zone_sins: [0.0; DEAD_ZONES],
            dead_zone_gains: [0.0; DEAD_ZONES],
            loads: [0.0; LOADS],
            load_gains: [0.0; LOADS],
        };
        let steps = (SPEEDS - 1) as f64;
        let (low, high) = if measured_speed > 0.0 {
            (measured_speed * (1.0 - span), measured_speed * (1.0 + span))
        } else {
            PRIOR_SPEEDS
        };
        for (index, speed) in axes.full_speeds.iter_mut().enumerate() {
            *speed = low * (high / low).powf(index as f64 / steps);
        }
        axes.speed_tolerance = (high / low).powf(0.5 / steps) - 1.0;
        for index in 0..DEAD_ZONES {
            let sin = (1.0 + index as f64).to_radians().sin();
            axes.dead_zone_sins[index] = sin;
            axes.dead_zone_gains[index] = 1.0 / (1.0 - sin);
        }
        for index in 0..LOADS {
            let load = -0.325 + 0.05 * index as f64;
            axes.loads[index] = load;
            axes.load_gains[index] = 1.0 / (1.0 - load);
        }
        axes
    }

    /// The grid's motor `cell`: its dead-zone's and load's indices, and
    /// its amplitude A.
    fn motor(&self, cell: usize) -> (usize, usize, f64) {
        let dead_zone = cell / LOADS % DEAD_ZONES;
        let load = cell % LOADS;
        let amplitude = self.full_speeds[cell / (DEAD_ZONES * LOADS)] * self.load_gains[load];
        (dead_zone, load, amplitude)
    }

    /// The steady speed of the grid's motor `cell` at sin φ = `sin`,
    /// counts per tick.
    pub fn speed(&self, cell: usize, sin: f64) -> f64 {
        let (dead_zone, load, amplitude) = self.motor(cell);
        let dead_zone_sin = self.dead_zone_sins[dead_zone];
        if sin <= dead_zone_sin {
            return 0.0;
        }
        let driven = amplitude * (sin - dead_zone_sin) * self.dead_zone_gains[dead_zone];
        (driven - self.loads[load] * amplitude).max(0.0)
    }

    /// The largest sin φ at which the grid's motor `cell` goes no faster
    /// than `speed` counts per tick: the speed law inverted, or the
    /// dead-zone's edge where a helping load's jump there is faster.
    pub fn fastest_sin(&self, cell: usize, speed: f64) -> f64 {
        let (dead_zone, load, amplitude) = self.motor(cell);
        let against = self.loads[load] * amplitude;
        let dead_zone_sin = self.dead_zone_sins[dead_zone];
        if speed < -against || amplitude <= 0.0 {
            return dead_zone_sin;
        }
        dead_zone_sin + (speed + against) / (amplitude * self.dead_zone_gains[dead_zone])
    }

    /// The travel of `burst` on the grid's motor `cell`, counts: the least
    /// after the hold's loss, the most before it.
    pub fn travel(&self, cell: usize, burst: Burst) -> (f64, f64) {
        let travel = self.speed(cell, burst.sin) * f64::from(burst.ticks);
        let least = travel * (1.0 - self.speed_tolerance);
        (
            least - least.min(HOLD_LOSS_COUNTS),
            travel * (1.0 + self.speed_tolerance),
        )
    }
}

/// Calls `each` with every motor of the grid marked in `feasible`'s
/// `words`.
pub fn for_each_cell_in(
    feasible: &[u64; GRID_WORDS],
    words: std::ops::Range<usize>,
    mut each: impl FnMut(usize),
) {
    let first = words.start;
    let Some(slice) = feasible.get(words) else {
        return;
    };
    for (offset, &word) in slice.iter().enumerate() {
        let index = first + offset;
        let mut bits = word;
        while bits != 0 {
            let cell = index * 64 + bits.trailing_zeros() as usize;
            bits &= bits - 1;
            if cell < CELLS {
                each(cell);
            }
        }
    }
}

/// Every motor of the grid (worked out by the compiler, not on the loop's
/// tick that starts a move).
pub const FULL_GRID: [u64; GRID_WORDS] = {
    let mut grid = [0u64; GRID_WORDS];
    let mut cell = 0;
    while cell < CELLS {
        grid[cell / 64] |= 1 << (cell % 64);
        cell += 1;
    }
    grid
};

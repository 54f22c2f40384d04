//! Seeded Gaussian noise: SplitMix64 with Box–Muller. Small, fast, and the
//! same numbers on every machine, so simulated runs repeat exactly.

#[derive(Debug, Clone)]
pub struct NormalNoise {
    state: u64,
}

impl NormalNoise {
    pub fn new(seed: u64) -> NormalNoise {
        NormalNoise { state: seed }
    }

    fn uniform(&mut self) -> f64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        // In (0, 1]: never 0, so the logarithm below is finite.
        ((z >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// One sample of the standard normal distribution.
    pub fn sample(&mut self) -> f64 {
        let radius = (-2.0 * self.uniform().ln()).sqrt();
        radius * (core::f64::consts::TAU * self.uniform()).cos()
    }
}

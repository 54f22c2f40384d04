//! Recursive least squares with exponential forgetting (the paper's eq. 5),
//! on fixed 8×8 storage: entries past θ's length stay zero, so the same
//! stack-allocated code serves every model order without allocating.
//!
//! The paper's RLS winds up at standstill (P grows by 1/ρ per tick in every
//! direction the regressor does not excite, overflowing f64 within about a
//! minute). Two guards keep it usable: when trace(P) passes its bound, P is
//! reset to P0 with θ kept if the motor rests (covariance resetting) and
//! scaled back to the bound if it moves; and a non-finite θ or P
//! re-initialises the estimator. Resets are counted, never silent.

use nalgebra::{SMatrix, SVector};
/// Entries of θ the estimator can hold: n + m + 1 ≤ 4 + 3 + 1.
pub const THETA_CAPACITY: usize = 8;

pub type Vector = SVector<f64, THETA_CAPACITY>;
type Matrix = SMatrix<f64, THETA_CAPACITY, THETA_CAPACITY>;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RlsConfig {
    /// Forgetting factor ρ in (0, 1].
    pub forgetting: f64,
    /// P0 = p0 · I.
    pub p0: f64,
    /// When trace(P) passes this, P is reset to P0 at rest (θ is kept), or
    /// scaled back to it while moving.
    pub p_trace_max: f64,
}

impl Default for RlsConfig {
    fn default() -> Self {
        RlsConfig {
            forgetting: 0.99,
            p0: 1.0e3,
            p_trace_max: 1.0e5,
        }
    }
}

/// What one update did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RlsUpdate {
    /// y − φᵀθ before the update.
    pub innovation: f64,
    /// True when θ or P went non-finite and the estimator was re-initialised.
    pub reset: bool,
}

#[derive(Debug, Clone)]
pub struct Rls {
    config: RlsConfig,
    len: usize,
    theta: Vector,
    theta_initial: Vector,
    covariance: Matrix,
    covariance_resets: u64,
}

impl Rls {
    /// A new forgetting factor from the next update on (validated by the caller).
    pub fn set_forgetting(&mut self, forgetting: f64) {
        self.config.forgetting = forgetting;
    }

    /// `theta_initial` holds θ0 in its first `len` entries (len ≤ 8).
    pub fn new(config: RlsConfig, theta_initial: Vector, len: usize) -> Rls {
        let len = len.min(THETA_CAPACITY);
        let mut theta_initial = theta_initial;
        theta_initial.rows_mut(len, THETA_CAPACITY - len).fill(0.0);
        let mut rls = Rls {
            config,
            len,
            theta: theta_initial,
            theta_initial,
            covariance: Matrix::zeros(),
            covariance_resets: 0,
        };
        rls.reset();
        rls
    }

    /// Back to θ0 and P0.
    pub fn reset(&mut self) {
        self.theta = self.theta_initial;
        self.covariance = Matrix::zeros();
        for i in 0..self.len {
            self.covariance[(i, i)] = self.config.p0;
        }
    }

    /// One step of eq. (5) for regressor `phi` (zero past θ's length) and
    /// measurement `y`; `at_rest` says the motor has not moved for a while.
    pub fn update(&mut self, phi: &Vector, y: f64, at_rest: bool) -> RlsUpdate {
        // Dispatch to a copy of the step compiled for each length, so the
        // small loops unroll (θ has n + m + 1 ≤ 8 entries, at least 2).
        match self.len {
            0..=2 => self.update_len::<2>(phi, y, at_rest),
            3 => self.update_len::<3>(phi, y, at_rest),
            4 => self.update_len::<4>(phi, y, at_rest),
            5 => self.update_len::<5>(phi, y, at_rest),
            6 => self.update_len::<6>(phi, y, at_rest),
            7 => self.update_len::<7>(phi, y, at_rest),
            _ => self.update_len::<THETA_CAPACITY>(phi, y, at_rest),
        }
    }

    /// The step on the leading N×N block. P stays exactly symmetric: one
    /// triangle is computed and mirrored.
    fn update_len<const N: usize>(&mut self, phi: &Vector, y: f64, at_rest: bool) -> RlsUpdate {
        let phi: &[f64; N] = phi.as_slice()[..N].try_into().unwrap_or(&[0.0; N]);
        let mut theta = [0.0; N];
        theta.copy_from_slice(&self.theta.as_slice()[..N]);
        let storage = self.covariance.as_mut_slice();
        // Column-major: entry (row, col) of P is at col·8 + row.
        let mut p = [[0.0; N]; N];
        for (col, column) in p.iter_mut().enumerate() {
            column.copy_from_slice(&storage[col * THETA_CAPACITY..col * THETA_CAPACITY + N]);
        }

        let mut innovation = y;
        for i in 0..N {
            innovation -= phi[i] * theta[i];
        }
        let mut p_phi = [0.0; N];
        for (row, slot) in p_phi.iter_mut().enumerate() {
            for col in 0..N {
                *slot += p[col][row] * phi[col];
            }
        }
        let mut denominator = self.config.forgetting;
        for i in 0..N {
            denominator += phi[i] * p_phi[i];
        }
        let inverse_rho = 1.0 / self.config.forgetting;
        let mut trace = 0.0;
        // Any NaN or infinity anywhere shows in this sum.
        let mut checksum = innovation;
        for row in 0..N {
            let gain = p_phi[row] / denominator;
            theta[row] += gain * innovation;
            checksum += theta[row];
            // P ← (P − K φᵀP)/ρ, with φᵀP = (Pφ)ᵀ since P is symmetric.
            for col in row..N {
                let value = (p[col][row] - gain * p_phi[col]) * inverse_rho;
                p[col][row] = value;
                p[row][col] = value;
                checksum += value;
            }
            trace += p[row][row];
        }
        // Past the bound: at rest, P goes back to P0 = p0·I with θ kept
        // (covariance resetting) — the next move then starts as the first one
        // did, where scaling would keep P's lopsided shape (all its mass in
        // the directions rest does not excite). While moving, P is scaled
        // down instead, keeping the directions the move has taught it;
        // resetting there (e.g. seconds at the ±90° limit) scatters θ.
        // Rounding can cost a large, badly conditioned P its positive
        // definiteness (a slow, unexciting move winds it up): φᵀPφ below 0
        // (beyond rounding) or a diagonal entry at or below 0 is the sign.
        // Its gain is then garbage, so θ keeps its value from before this
        // step and P restarts at P0.
        let mut definite = denominator >= self.config.forgetting * (1.0 - 1e-9);
        for (i, column) in p.iter().enumerate() {
            definite &= column[i] > 0.0;
        }
        if !definite {
            theta.copy_from_slice(&self.theta.as_slice()[..N]);
            for (col, column) in p.iter_mut().enumerate() {
                for (row, value) in column.iter_mut().enumerate() {
                    *value = if row == col { self.config.p0 } else { 0.0 };
                }
            }
            self.covariance_resets += 1;
        } else if trace > self.config.p_trace_max {
            if at_rest {
                for (col, column) in p.iter_mut().enumerate() {
                    for (row, value) in column.iter_mut().enumerate() {
                        *value = if row == col { self.config.p0 } else { 0.0 };
                    }
                }
                self.covariance_resets += 1;
            } else {
                let scale = self.config.p_trace_max / trace;
                for value in p.iter_mut().flatten() {
                    *value *= scale;
                }
            }
        }
        if !checksum.is_finite() {
            self.reset();
            return RlsUpdate {
                innovation,
                reset: true,
            };
        }
        self.theta.as_mut_slice()[..N].copy_from_slice(&theta);
        for (col, column) in p.iter().enumerate() {
            storage[col * THETA_CAPACITY..col * THETA_CAPACITY + N].copy_from_slice(column);
        }
        RlsUpdate {
            innovation,
            reset: false,
        }
    }

    pub fn theta(&self) -> &Vector {
        &self.theta
    }

    /// Overwrites one entry of θ (projection of a known sign).
    pub fn set_theta(&mut self, index: usize, value: f64) {
        if index < self.len {
            self.theta[index] = value;
        }
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn p_trace(&self) -> f64 {
        self.covariance.trace()
    }

    /// Times P was reset to P0 because its trace passed the bound.
    pub fn covariance_resets(&self) -> u64 {
        self.covariance_resets
    }

    /// θ and P (column-major, `[col][row]`) as they are now.
    pub fn state(&self) -> (Vector, [[f64; THETA_CAPACITY]; THETA_CAPACITY]) {
        let mut covariance = [[0.0; THETA_CAPACITY]; THETA_CAPACITY];
        for (col, column) in covariance.iter_mut().enumerate() {
            column.copy_from_slice(
                &self.covariance.as_slice()[col * THETA_CAPACITY..(col + 1) * THETA_CAPACITY],
            );
        }
        (self.theta, covariance)
    }

    /// Continues from a saved θ and P; entries past θ's length are kept zero.
    pub fn restore(
        &mut self,
        theta: &Vector,
        covariance: &[[f64; THETA_CAPACITY]; THETA_CAPACITY],
        covariance_resets: u64,
    ) {
        self.theta = *theta;
        self.theta
            .rows_mut(self.len, THETA_CAPACITY - self.len)
            .fill(0.0);
        let storage = self.covariance.as_mut_slice();
        for (col, column) in covariance.iter().enumerate() {
            for (row, value) in column.iter().enumerate() {
                storage[col * THETA_CAPACITY + row] = if row < self.len && col < self.len {
                    *value
                } else {
                    0.0
                };
            }
        }
        self.covariance_resets = covariance_resets;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y(k) = 1.5 y(k−1) − 0.7 y(k−2) + 0.5 u(k−1) + 0.25 u(k−2) + noise.
    fn identify(noise_amplitude: f64, ticks: usize) -> Vector {
        let truth = [1.5, -0.7, 0.5, 0.25];
        let config = RlsConfig {
            forgetting: 1.0,
            p0: 1.0e6,
            p_trace_max: 1.0e9,
        };
        let mut rls = Rls::new(config, Vector::zeros(), 4);
        let (mut y1, mut y2, mut u1, mut u2) = (0.0, 0.0, 0.0, 0.0);
        let mut state: u64 = 12345;
        let mut random = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 33) as f64 / (1u64 << 31) as f64) - 0.5
        };
        for _ in 0..ticks {
            let u = random() * 2.0;
            let y = truth[0] * y1
                + truth[1] * y2
                + truth[2] * u1
                + truth[3] * u2
                + noise_amplitude * random();
            let mut phi = Vector::zeros();
            phi.rows_mut(0, 4).copy_from_slice(&[y1, y2, u1, u2]);
            rls.update(&phi, y, false);
            (y2, y1, u2, u1) = (y1, y, u1, u);
        }
        let mut estimate = *rls.theta();
        for (i, t) in truth.iter().enumerate() {
            estimate[i] -= t;
        }
        estimate
    }

    #[test]
    fn recovers_a_known_arx_system_exactly_without_noise() {
        let error = identify(0.0, 200);
        assert!(error.amax() < 1e-6, "θ error {error}");
    }

    #[test]
    fn recovers_a_known_arx_system_within_tolerance_with_noise() {
        // Uniform noise of ±0.05 against a ±1 input: 2 % of each parameter.
        let error = identify(0.1, 5000);
        assert!(error.amax() < 0.02, "θ error {error}");
        assert!(error.amax() > 0.0);
    }

    #[test]
    fn trace_stays_bounded_and_finite_at_standstill() {
        let config = RlsConfig::default();
        let mut theta = Vector::zeros();
        theta[0] = 1.5;
        theta[1] = -0.5;
        theta[2] = 0.1;
        let mut rls = Rls::new(config, theta, 4);
        let mut phi = Vector::zeros();
        phi[0] = 1000.0;
        phi[1] = 1000.0;
        // One simulated hour at 1.024 ms: the regressor never changes.
        for tick in 0..3_515_625u64 {
            // Half the hour counted as motion (scaling), half as rest (resetting).
            let update = rls.update(&phi, 1000.0, tick % 2 == 0);
            assert!(!update.reset);
            assert!(rls.p_trace() <= config.p_trace_max);
        }
        assert!(rls.p_trace() <= config.p_trace_max);
        assert!(rls.p_trace() > 0.0);
        assert!(rls.theta().iter().all(|v| v.is_finite()));
        // Without the bound P would have grown by 1/ρ per tick: (1/0.99)^3.5e6
        // overflows. With it, P went back to P0 every few hundred ticks.
        assert!(
            rls.covariance_resets() > 1000,
            "{}",
            rls.covariance_resets()
        );
    }

    #[test]
    fn past_the_bound_p_is_reset_at_rest_and_scaled_while_moving() {
        let config = RlsConfig {
            forgetting: 0.5,
            p0: 10.0,
            p_trace_max: 100.0,
        };
        let mut phi = Vector::zeros();
        phi[0] = 1.0;
        let grown = |at_rest: bool| {
            let mut rls = Rls::new(config, Vector::zeros(), 2);
            // ρ = 0.5 doubles the unexcited direction each tick.
            for _ in 0..4 {
                rls.update(&phi, 0.0, at_rest);
            }
            rls
        };
        let resting = grown(true);
        assert_eq!(resting.covariance_resets(), 1);
        let moving = grown(false);
        assert_eq!(moving.covariance_resets(), 0);
        assert!(moving.p_trace() <= 100.0 + 1e-9 && moving.p_trace() > 90.0);
    }

    #[test]
    fn a_covariance_that_lost_positive_definiteness_restarts_and_keeps_theta() {
        let config = RlsConfig::default();
        let mut rls = Rls::new(config, Vector::repeat(0.5), 2);
        // What rounding left of a wound-up P: indefinite, a negative
        // diagonal after the step (seen on a 2°/s back-off of homing).
        let mut covariance = [[0.0; THETA_CAPACITY]; THETA_CAPACITY];
        covariance[0][0] = 1.0e4;
        covariance[1][1] = -2.0e4;
        covariance[0][1] = 3.0e3;
        covariance[1][0] = 3.0e3;
        rls.restore(&Vector::repeat(0.5), &covariance, 0);
        let mut phi = Vector::zeros();
        phi[0] = 1.0;
        phi[1] = 1.0;
        let update = rls.update(&phi, 100.0, false);
        assert!(!update.reset);
        assert_eq!(rls.covariance_resets(), 1);
        assert_eq!(&rls.theta().as_slice()[..2], &[0.5, 0.5], "θ kept");
        assert!(
            (rls.p_trace() - 2.0 * config.p0).abs() < 1e-9,
            "P back at P0"
        );
        // A healthy P is left to the ordinary step.
        let update = rls.update(&phi, 1.0, false);
        assert!(!update.reset);
        assert_eq!(rls.covariance_resets(), 1);
    }

    #[test]
    fn padding_stays_zero() {
        let mut rls = Rls::new(RlsConfig::default(), Vector::repeat(3.0), 3);
        assert_eq!(rls.theta()[5], 0.0);
        let mut phi = Vector::zeros();
        phi[0] = 1.0;
        phi[2] = -1.0;
        rls.update(&phi, 2.0, false);
        assert!(rls.theta().rows(3, 5).iter().all(|v| *v == 0.0));
        assert!((rls.p_trace() - rls.covariance.fixed_view::<3, 3>(0, 0).trace()).abs() < 1e-9);
    }

    #[test]
    fn non_finite_measurement_resets() {
        let mut rls = Rls::new(RlsConfig::default(), Vector::repeat(0.5), 2);
        let mut phi = Vector::zeros();
        phi[0] = 1.0;
        let update = rls.update(&phi, f64::NAN, false);
        assert!(update.reset);
        assert_eq!(rls.theta()[0], 0.5);
    }
}

//! The Diophantine split 1 = F(q⁻¹)A(q⁻¹) + q⁻ᵈG(q⁻¹), deg F = d−1,
//! deg G = n−1: F is the first d terms of 1/A, G what is left over.

use super::orders::{MAX_D, MAX_N};

/// F and G for one A and d. Coefficient i multiplies q⁻ⁱ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diophantine {
    f: [f64; MAX_D],
    f_len: usize,
    g: [f64; MAX_N],
    g_len: usize,
}

impl Diophantine {
    /// `a` holds a1 … an (A = 1 + a1 q⁻¹ + … + an q⁻ⁿ, a0 = 1 implied);
    /// 1 ≤ n ≤ 4 and 1 ≤ d ≤ 3 (checked by `ModelOrders`).
    pub fn solve(a: &[f64], d: usize) -> Diophantine {
        let n = a.len().min(MAX_N);
        let d = d.clamp(1, MAX_D);
        let a_at = |index: usize| -> f64 {
            match index {
                0 => 1.0,
                i if i <= n => a[i - 1],
                _ => 0.0,
            }
        };
        // Long division of 1 by A, d terms.
        let mut f = [0.0; MAX_D];
        f[0] = 1.0;
        for i in 1..d {
            f[i] = -(1..=i).map(|j| a_at(j) * f[i - j]).sum::<f64>();
        }
        // G collects what F·A leaves at powers d … d+n−1: g_j = −Σ f_i a_{d+j−i}.
        let mut g = [0.0; MAX_N];
        for (j, g_j) in g.iter_mut().enumerate().take(n) {
            *g_j = -(0..d).map(|i| f[i] * a_at(d + j - i)).sum::<f64>();
        }
        Diophantine {
            f,
            f_len: d,
            g,
            g_len: n,
        }
    }

    pub fn f(&self) -> &[f64] {
        &self.f[..self.f_len]
    }

    pub fn g(&self) -> &[f64] {
        &self.g[..self.g_len]
    }
}

/// Product of two polynomials in q⁻¹ into `out` (coefficients beyond
/// `out.len()` are dropped); returns the product's length.
pub fn multiply(left: &[f64], right: &[f64], out: &mut [f64]) -> usize {
    let len = (left.len() + right.len()).saturating_sub(1).min(out.len());
    out[..len].fill(0.0);
    for (i, l) in left.iter().enumerate() {
        for (j, r) in right.iter().enumerate() {
            if let Some(slot) = out.get_mut(i + j) {
                *slot += l * r;
            }
        }
    }
    len
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator so the property test needs no crate.
    struct SplitMix(u64);
    impl SplitMix {
        fn next_f64(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
        }
    }

    #[test]
    fn fa_plus_delayed_g_is_one_for_random_a_and_every_n_and_d() {
        let mut random = SplitMix(7);
        for n in 1..=MAX_N {
            for d in 1..=MAX_D {
                for _ in 0..200 {
                    let a: Vec<f64> = (0..n).map(|_| random.next_f64()).collect();
                    let split = Diophantine::solve(&a, d);
                    assert_eq!(split.f().len(), d);
                    assert_eq!(split.g().len(), n);
                    assert_eq!(split.f()[0], 1.0);
                    let mut full_a = vec![1.0];
                    full_a.extend_from_slice(&a);
                    let mut fa = [0.0; 16];
                    let fa_len = multiply(split.f(), &full_a, &mut fa);
                    let mut sum = [0.0; 16];
                    sum[..fa_len].copy_from_slice(&fa[..fa_len]);
                    for (j, g_j) in split.g().iter().enumerate() {
                        sum[d + j] += g_j;
                    }
                    let scale = 1.0 + a.iter().map(|v| v.abs()).sum::<f64>().powi(d as i32);
                    for (power, coefficient) in sum.iter().enumerate() {
                        let expected = if power == 0 { 1.0 } else { 0.0 };
                        assert!(
                            (coefficient - expected).abs() < 1e-12 * scale,
                            "n={n} d={d} a={a:?}: coefficient of q^-{power} is {coefficient}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn n2_d1_matches_hand_expansion() {
        let split = Diophantine::solve(&[-1.6, 0.6], 1);
        assert_eq!(split.f(), &[1.0]);
        assert_eq!(split.g(), &[1.6, -0.6]);
    }

    #[test]
    fn multiply_truncates_to_out() {
        let mut out = [0.0; 2];
        assert_eq!(multiply(&[1.0, 2.0], &[3.0, 4.0], &mut out), 2);
        assert_eq!(out, [3.0, 10.0]);
    }
}

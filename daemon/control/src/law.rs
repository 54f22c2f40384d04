//! The control law: u0(k) from the identified A, B, the setpoint and the
//! past. Two forms, as DESIGN.md §1 sets out:
//!
//! * `Eq3`, the paper's eq. (3) read as an operator expression,
//!   (b0 + λ)·u0(k) = ym − G·y(k) − Σ_{i≥1} (BF)_i·u0(k−i) — the default,
//!   the one that reproduces the paper;
//! * `Strict`, the exact minimiser of J = [y(k+d) − ym]² + λ·u0(k)²,
//!   u0(k) = b0·[ym − G·y(k) − Σ_{i≥1} (BF)_i·u0(k−i)] / (b0² + λ).

use super::diophantine::{Diophantine, multiply};
use super::orders::{MAX_D, MAX_M};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Law {
    #[default]
    Eq3,
    Strict,
}

impl Law {
    pub fn name(self) -> &'static str {
        match self {
            Law::Eq3 => "eq3",
            Law::Strict => "strict",
        }
    }
}

/// Everything the law reads on one tick.
#[derive(Debug, Clone, Copy)]
pub struct LawInputs<'a> {
    /// a1 … an.
    pub a: &'a [f64],
    /// b0 … bm.
    pub b: &'a [f64],
    pub delay: usize,
    pub lambda: f64,
    pub setpoint: f64,
    /// y(k), y(k−1), …: at least n entries.
    pub y_recent: &'a [f64],
    /// u0(k−1), u0(k−2), …: at least m+d−1 entries.
    pub u0_past: &'a [f64],
    /// The u0 the model says keeps the motor on a moving reference (0 for
    /// a step): λ weighs u0's departure from it, J = [y(k+d) − ym]² +
    /// λ·(u0 − u0_ff)², so the weighting no longer drags on a move.
    pub feedforward_u0: f64,
}

/// u0(k) for the chosen law.
pub fn control_input(law: Law, inputs: &LawInputs<'_>) -> f64 {
    let (drive, b0) = if inputs.delay == 1 {
        // d = 1, the paper's choice: F = 1, so G = −(a1 … an) shifted and BF = B.
        let g_y: f64 = inputs
            .a
            .iter()
            .zip(inputs.y_recent)
            .map(|(a, y)| -a * y)
            .sum();
        let past: f64 = inputs.b[1..]
            .iter()
            .zip(inputs.u0_past)
            .map(|(b, u0)| b * u0)
            .sum();
        (inputs.setpoint - g_y - past, inputs.b[0])
    } else {
        let split = Diophantine::solve(inputs.a, inputs.delay);
        let mut bf = [0.0; MAX_M + MAX_D];
        let bf_len = multiply(inputs.b, split.f(), &mut bf);
        let g_y: f64 = split
            .g()
            .iter()
            .zip(inputs.y_recent)
            .map(|(g, y)| g * y)
            .sum();
        let past: f64 = bf[1..bf_len]
            .iter()
            .zip(inputs.u0_past)
            .map(|(c, u0)| c * u0)
            .sum();
        (inputs.setpoint - g_y - past, bf[0])
    };
    match law {
        Law::Eq3 => (drive + inputs.lambda * inputs.feedforward_u0) / (b0 + inputs.lambda),
        Law::Strict => {
            (b0 * drive + inputs.lambda * inputs.feedforward_u0) / (b0 * b0 + inputs.lambda)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The d = 1 shortcut computes what the general Diophantine path does.
    #[test]
    fn the_d1_shortcut_matches_the_general_form() {
        let a = [-1.6, 0.55, 0.05];
        let b = [0.3, 0.1, -0.02];
        let y_recent = [120.0, 118.0, 115.0];
        let u0_past = [4.0, 3.0];
        let inputs = LawInputs {
            a: &a,
            b: &b,
            delay: 1,
            lambda: 1.0,
            setpoint: 200.0,
            y_recent: &y_recent,
            u0_past: &u0_past,
            feedforward_u0: 0.0,
        };
        let split = Diophantine::solve(&a, 1);
        let mut bf = [0.0; 8];
        let bf_len = multiply(&b, split.f(), &mut bf);
        let g_y: f64 = split.g().iter().zip(&y_recent).map(|(g, y)| g * y).sum();
        let past: f64 = bf[1..bf_len].iter().zip(&u0_past).map(|(c, u)| c * u).sum();
        let general = (200.0 - g_y - past) / (bf[0] + 1.0);
        assert!((control_input(Law::Eq3, &inputs) - general).abs() < 1e-12);
    }

    #[test]
    fn n2_m1_d1_equals_its_hand_expanded_form() {
        let (a1, a2, b0, b1) = (-1.7, 0.7, 0.12, 0.05);
        let (lambda, ym) = (1.0, 1000.0);
        let (y_k, y_k1, u_k1) = (400.0, 390.0, 25.0);
        let inputs = LawInputs {
            a: &[a1, a2],
            b: &[b0, b1],
            delay: 1,
            lambda,
            setpoint: ym,
            y_recent: &[y_k, y_k1],
            u0_past: &[u_k1],
            feedforward_u0: 0.0,
        };
        let expected = (ym + a1 * y_k + a2 * y_k1 - b1 * u_k1) / (b0 + lambda);
        assert!((control_input(Law::Eq3, &inputs) - expected).abs() < 1e-12);
        let strict = b0 * (ym + a1 * y_k + a2 * y_k1 - b1 * u_k1) / (b0 * b0 + lambda);
        assert!((control_input(Law::Strict, &inputs) - strict).abs() < 1e-12);
    }

    /// The strict law minimises J = (ŷ(k+d) − ym)² + λu0², where ŷ(k+d) =
    /// (BF)·u0(k) + G·y(k) is the d-step prediction of the model.
    #[test]
    fn strict_law_minimises_j() {
        let a = [-1.6, 0.55, 0.05];
        let b = [0.3, 0.1, -0.02];
        let delay = 2;
        let lambda = 1.0;
        let y_recent = [120.0, 118.0, 115.0];
        let u0_past = [4.0, 3.0, 2.5, 1.0];
        let inputs = LawInputs {
            a: &a,
            b: &b,
            delay,
            lambda,
            setpoint: 200.0,
            y_recent: &y_recent,
            u0_past: &u0_past,
            feedforward_u0: 0.0,
        };
        let split = Diophantine::solve(&a, delay);
        let mut bf = [0.0; 8];
        let bf_len = multiply(&b, split.f(), &mut bf);
        let cost = |u0: f64| {
            let mut prediction: f64 = split.g().iter().zip(&y_recent).map(|(g, y)| g * y).sum();
            prediction += bf[0] * u0;
            prediction += bf[1..bf_len]
                .iter()
                .zip(&u0_past)
                .map(|(c, u)| c * u)
                .sum::<f64>();
            (prediction - 200.0).powi(2) + lambda * u0 * u0
        };
        let best = control_input(Law::Strict, &inputs);
        for offset in [-1.0, -1e-2, -1e-4, 1e-4, 1e-2, 1.0] {
            assert!(
                cost(best) < cost(best + offset),
                "J is lower at u0 + {offset}"
            );
        }
    }

    /// With an integrating plant (A(1) = 0) the law has no offset: at rest on
    /// the setpoint with no past input, u0 = 0.
    #[test]
    fn no_offset_at_rest_on_target() {
        let inputs = LawInputs {
            a: &[-1.8, 0.8],
            b: &[0.1, 0.02],
            delay: 1,
            lambda: 1.0,
            setpoint: 1000.0,
            y_recent: &[1000.0, 1000.0],
            u0_past: &[0.0],
            feedforward_u0: 0.0,
        };
        assert!(control_input(Law::Eq3, &inputs).abs() < 1e-9);
    }
}

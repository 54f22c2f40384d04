//! Model orders n, m and the control delay d, checked once at construction.

use thiserror::Error;

pub const MAX_N: usize = 4;
pub const MAX_M: usize = 3;
pub const MAX_D: usize = 3;

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ModelOrdersError {
    #[error("model order n = {0} is not accepted: use 1 to {MAX_N}")]
    N(usize),
    #[error("model order m = {0} is not accepted: use 0 to {MAX_M}")]
    M(usize),
    #[error("control delay d = {0} is not accepted: use 1 to {MAX_D}")]
    D(usize),
}

/// deg A = n, deg B = m, delay d (in ticks).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModelOrders {
    n: usize,
    m: usize,
    d: usize,
}

impl ModelOrders {
    pub fn new(n: usize, m: usize, d: usize) -> Result<ModelOrders, ModelOrdersError> {
        if !(1..=MAX_N).contains(&n) {
            return Err(ModelOrdersError::N(n));
        }
        if m > MAX_M {
            return Err(ModelOrdersError::M(m));
        }
        if !(1..=MAX_D).contains(&d) {
            return Err(ModelOrdersError::D(d));
        }
        Ok(ModelOrders { n, m, d })
    }

    pub fn n(self) -> usize {
        self.n
    }

    pub fn m(self) -> usize {
        self.m
    }

    pub fn d(self) -> usize {
        self.d
    }

    /// Length of θ = [-a1 … -an, b0 … bm].
    pub fn theta_len(self) -> usize {
        self.n + self.m + 1
    }
}

impl Default for ModelOrders {
    /// The paper's preferred n = 2, m = 1, d = 1.
    fn default() -> Self {
        ModelOrders { n: 2, m: 1, d: 1 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_enforced() {
        assert!(ModelOrders::new(4, 3, 3).is_ok());
        assert!(ModelOrders::new(1, 0, 1).is_ok());
        assert_eq!(ModelOrders::new(0, 1, 1), Err(ModelOrdersError::N(0)));
        assert_eq!(ModelOrders::new(5, 1, 1), Err(ModelOrdersError::N(5)));
        assert_eq!(ModelOrders::new(2, 4, 1), Err(ModelOrdersError::M(4)));
        assert_eq!(ModelOrders::new(2, 1, 0), Err(ModelOrdersError::D(0)));
        assert!(ModelOrdersError::D(4).to_string().contains("use 1 to 3"));
        assert_eq!(ModelOrders::default().theta_len(), 4);
    }
}

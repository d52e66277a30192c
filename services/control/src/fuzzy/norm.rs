//! Triangular norms (fuzzy AND, implication) and conorms (fuzzy OR, aggregation).

/// A t-norm: 1 is its identity, 0 absorbs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TNorm {
    /// `min(a, b)`; as implication it clips the consequent at the firing strength.
    Minimum,
    /// `a·b`; as implication it scales the consequent by the firing strength
    /// (the "product inference" of quadral-fuzzy-formation §III).
    Product,
}

impl TNorm {
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Self::Minimum => a.min(b),
            Self::Product => a * b,
        }
    }
}

/// An s-norm: 0 is its identity, 1 absorbs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SNorm {
    /// `max(a, b)`.
    Maximum,
    /// `a + b − a·b`, the probabilistic OR; quadral-fuzzy-formation §III-C
    /// combines the linear and angular possibility degrees with it.
    AlgebraicSum,
    /// `min(1, a + b)`.
    BoundedSum,
}

impl SNorm {
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Self::Maximum => a.max(b),
            Self::AlgebraicSum => a + b - a * b,
            Self::BoundedSum => (a + b).min(1.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GRID: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];

    #[test]
    fn t_norms_have_identity_one_and_absorb_zero() {
        for norm in [TNorm::Minimum, TNorm::Product] {
            for a in GRID {
                assert_eq!(norm.apply(a, 1.0), a, "{norm:?}");
                assert_eq!(norm.apply(1.0, a), a, "{norm:?}");
                assert_eq!(norm.apply(a, 0.0), 0.0, "{norm:?}");
                for b in GRID {
                    assert_eq!(norm.apply(a, b), norm.apply(b, a), "{norm:?}");
                }
            }
        }
        assert_eq!(TNorm::Minimum.apply(0.3, 0.6), 0.3);
        assert_eq!(TNorm::Product.apply(0.5, 0.6), 0.3);
    }

    #[test]
    fn s_norms_have_identity_zero_and_absorb_one() {
        for norm in [SNorm::Maximum, SNorm::AlgebraicSum, SNorm::BoundedSum] {
            for a in GRID {
                assert_eq!(norm.apply(a, 0.0), a, "{norm:?}");
                assert_eq!(norm.apply(0.0, a), a, "{norm:?}");
                assert_eq!(norm.apply(a, 1.0), 1.0, "{norm:?}");
                for b in GRID {
                    assert_eq!(norm.apply(a, b), norm.apply(b, a), "{norm:?}");
                    // Every s-norm lies between max and the bounded sum.
                    let value = norm.apply(a, b);
                    assert!(value >= a.max(b) && value <= (a + b).min(1.0), "{norm:?}");
                }
            }
        }
        assert_eq!(SNorm::Maximum.apply(0.3, 0.6), 0.6);
        assert_eq!(SNorm::AlgebraicSum.apply(0.5, 0.5), 0.75);
        assert_eq!(SNorm::BoundedSum.apply(0.5, 0.25), 0.75);
        assert_eq!(SNorm::BoundedSum.apply(0.5, 0.75), 1.0);
    }
}

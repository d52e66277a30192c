//! Membership functions μ(x) ∈ [0, 1].

/// The shape of a fuzzy set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Membership {
    /// quadral-fuzzy-formation eq. (1), `a ≤ b ≤ c ≤ d`, `a < d`: 0 outside
    /// `[a, d]`, rising on `[a, b)`, 1 on `[b, c]`, falling on `(c, d]`. With
    /// `a = b` (or `c = d`) it is a shoulder, 1 at `x = a`: eq. (1) gives both 1
    /// (`x ∈ [b, c]`) and 0 (`x ∉ (a, d)`) there, and the plateau wins, so an
    /// open set at a universe edge is 1 on the edge (as in fuzzylite). A
    /// triangle is `b = c` ([`Membership::triangle`]).
    Trapezoid { a: f64, b: f64, c: f64, d: f64 },
    /// `exp(−(x − mean)² / 2σ²)`.
    Gaussian { mean: f64, sigma: f64 },
    /// 1 at `x = at`, 0 elsewhere: an output constant for
    /// [`CenterAverage`](super::Defuzzifier::CenterAverage) (it has no area for
    /// a centroid).
    Singleton { at: f64 },
}

impl Membership {
    pub const fn trapezoid(a: f64, b: f64, c: f64, d: f64) -> Self {
        Self::Trapezoid { a, b, c, d }
    }

    /// Eq. (1) with `b = c`: 0 at `a` and `c`, 1 at `b`.
    pub const fn triangle(a: f64, b: f64, c: f64) -> Self {
        Self::Trapezoid { a, b, c: b, d: c }
    }

    /// The degree of membership of `x` (finite).
    pub fn degree(&self, x: f64) -> f64 {
        match *self {
            // Without branches (random inputs mispredict them), and to the bit the
            // piecewise definition: the rising side is < 1 exactly on [a, b) and the
            // falling side exactly on (c, d], each ≥ 1 (or ∞, or NaN at a shoulder's
            // own edge, which `min` drops) where the other one or the plateau holds,
            // and one of them is < 0 outside [a, d].
            Self::Trapezoid { a, b, c, d } => {
                ((x - a) / (b - a)).min((d - x) / (d - c)).clamp(0.0, 1.0)
            }
            Self::Gaussian { mean, sigma } => (-(x - mean).powi(2) / (2.0 * sigma * sigma)).exp(),
            Self::Singleton { at } => {
                if x == at {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }

    /// The centre used by center-average defuzzification: the middle of the
    /// points where μ = 1 (as in the formation paper's ref. 32, Wang 1997),
    /// `(b + c) / 2` for a trapezoid.
    pub fn centre(&self) -> f64 {
        match *self {
            Self::Trapezoid { b, c, .. } => 0.5 * (b + c),
            Self::Gaussian { mean, .. } => mean,
            Self::Singleton { at } => at,
        }
    }

    /// The closed interval outside which μ = 0 (the real line for a Gaussian).
    pub fn support(&self) -> (f64, f64) {
        match *self {
            Self::Trapezoid { a, d, .. } => (a, d),
            Self::Gaussian { .. } => (f64::NEG_INFINITY, f64::INFINITY),
            Self::Singleton { at } => (at, at),
        }
    }

    pub(super) fn is_valid(&self) -> bool {
        match *self {
            Self::Trapezoid { a, b, c, d } => {
                [a, b, c, d].iter().all(|p| p.is_finite()) && a <= b && b <= c && c <= d && a < d
            }
            Self::Gaussian { mean, sigma } => mean.is_finite() && sigma.is_finite() && sigma > 0.0,
            Self::Singleton { at } => at.is_finite(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_follows_eq_1_at_every_breakpoint() {
        let mf = Membership::trapezoid(-1.0, 0.0, 1.0, 3.0);
        let expected = [
            (-1.5, 0.0),
            (-1.0, 0.0),
            (-0.25, 0.75),
            (0.0, 1.0),
            (0.5, 1.0),
            (1.0, 1.0),
            (2.5, 0.25),
            (3.0, 0.0),
            (4.0, 0.0),
        ];
        for (x, mu) in expected {
            assert_eq!(mf.degree(x), mu, "x = {x}");
        }
    }

    #[test]
    fn shoulders_are_one_on_the_open_edge() {
        // Table 1, Euclidean distance A1 and A4 on δe ∈ [0, 20].
        let left = Membership::trapezoid(0.0, 0.0, 1.0, 2.0);
        assert_eq!(left.degree(0.0), 1.0);
        assert_eq!(left.degree(1.5), 0.5);
        assert_eq!(left.degree(2.0), 0.0);
        let right = Membership::trapezoid(3.0, 5.0, 20.0, 20.0);
        assert_eq!(right.degree(3.0), 0.0);
        assert_eq!(right.degree(4.0), 0.5);
        assert_eq!(right.degree(20.0), 1.0);
        assert_eq!(right.degree(20.5), 0.0);
        // A half triangle, as the end sets of the fuzzy PD.
        let edge = Membership::trapezoid(-0.5, -0.5, -0.5, -0.25);
        assert_eq!(edge.degree(-0.5), 1.0);
        assert_eq!(edge.degree(-0.375), 0.5);
    }

    #[test]
    fn triangle_is_a_trapezoid_with_one_top_point() {
        let mf = Membership::triangle(1.0, 2.0, 4.0);
        assert_eq!(mf, Membership::trapezoid(1.0, 2.0, 2.0, 4.0));
        for (x, mu) in [(1.0, 0.0), (1.5, 0.5), (2.0, 1.0), (3.0, 0.5), (4.0, 0.0)] {
            assert_eq!(mf.degree(x), mu, "x = {x}");
        }
        assert_eq!(mf.centre(), 2.0);
    }

    #[test]
    fn gaussian_and_singleton() {
        let gauss = Membership::Gaussian {
            mean: 1.0,
            sigma: 0.5,
        };
        assert_eq!(gauss.degree(1.0), 1.0);
        assert!((gauss.degree(1.5) - (-0.5f64).exp()).abs() < 1e-15);
        assert_eq!(gauss.degree(0.5), gauss.degree(1.5));
        let singleton = Membership::Singleton { at: 0.3 };
        assert_eq!(singleton.degree(0.3), 1.0);
        assert_eq!(singleton.degree(0.300001), 0.0);
        assert_eq!(singleton.centre(), 0.3);
    }

    #[test]
    fn centre_of_a_trapezoid_is_the_middle_of_its_plateau() {
        // Table 2, ω_z A5.
        assert_eq!(
            Membership::trapezoid(0.375, 0.625, 1.0, 1.5).centre(),
            0.8125
        );
    }

    #[test]
    fn invalid_parameters_are_detected() {
        assert!(Membership::trapezoid(0.0, 0.0, 0.0, 1.0).is_valid());
        assert!(!Membership::trapezoid(1.0, 0.0, 0.0, 2.0).is_valid());
        assert!(!Membership::trapezoid(1.0, 1.0, 1.0, 1.0).is_valid());
        assert!(!Membership::trapezoid(0.0, f64::NAN, 1.0, 2.0).is_valid());
        assert!(
            !Membership::Gaussian {
                mean: 0.0,
                sigma: 0.0
            }
            .is_valid()
        );
        assert!(!Membership::Singleton { at: f64::INFINITY }.is_valid());
    }
}

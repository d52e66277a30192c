//! The virtual structure of §III: the line segment from the UGV (index 1) to
//! the UAV (index 2), with the virtual robot on the UGV's end (Fig. 3).
//!
//! Robot variables x = [h₁ᵀ h₂ᵀ] = [x₁ y₁ z₁ x₂ y₂ z₂] and formation variables
//! q = [x_f y_f z_f ρ_f α_f β_f]: [x_f y_f z_f] = h₁, ρ_f the length of the
//! segment, α_f its azimuth (counter-clockwise from world +x) and β_f its
//! elevation above the horizontal plane. z₁ is kept although the UGV's is
//! always 0 (the paper keeps it so that the same description serves two UAVs).
//!
//! The paper prints eq. (2) and (3) only as q = f(x), x = f⁻¹(q); the
//! spherical coordinates below are those that eq. (9) differentiates.

use nalgebra::{Matrix6, Vector3, Vector6};

/// Index of x_f in q.
pub const X: usize = 0;
/// Index of y_f in q.
pub const Y: usize = 1;
/// Index of z_f in q.
pub const Z: usize = 2;
/// Index of ρ_f (segment length [m]) in q.
pub const RHO: usize = 3;
/// Index of α_f (azimuth [rad], in (−π, π]) in q.
pub const ALPHA: usize = 4;
/// Index of β_f (elevation [rad], in [−π/2, π/2]) in q.
pub const BETA: usize = 5;

/// The direct transformation q = f(x), eq. (2): [x_f y_f z_f] = h₁,
/// ρ_f = |h₂ − h₁|, α_f = atan2(Δy, Δx), β_f = atan2(Δz, √(Δx² + Δy²)).
///
/// With the UAV straight above the UGV (β_f = ±π/2) the azimuth is undefined
/// (§V-B: "the UAV is in a singularity point"); `atan2(0, 0)` gives α_f = 0.
pub fn direct(h1: &Vector3<f64>, h2: &Vector3<f64>) -> Vector6<f64> {
    let d = h2 - h1;
    let horizontal = d.x.hypot(d.y);
    Vector6::new(
        h1.x,
        h1.y,
        h1.z,
        d.norm(),
        d.y.atan2(d.x),
        d.z.atan2(horizontal),
    )
}

/// The inverse transformation x = f⁻¹(q), eq. (3): h₁ = [x_f y_f z_f],
/// h₂ = h₁ + ρ_f [cos α_f cos β_f, sin α_f cos β_f, sin β_f].
pub fn inverse(q: &Vector6<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let h1 = Vector3::new(q[X], q[Y], q[Z]);
    let (sa, ca) = q[ALPHA].sin_cos();
    let (sb, cb) = q[BETA].sin_cos();
    let h2 = h1 + q[RHO] * Vector3::new(ca * cb, sa * cb, sb);
    (h1, h2)
}

/// The Jacobian of the inverse transformation, J⁻¹(q) = ∂x/∂q, eq. (8)–(9).
///
/// Checked against ∂f⁻¹/∂q of [`inverse`] (and by finite differences in the
/// tests): the printed matrix is right.
pub fn inverse_jacobian(q: &Vector6<f64>) -> Matrix6<f64> {
    let rho = q[RHO];
    let (sa, ca) = q[ALPHA].sin_cos();
    let (sb, cb) = q[BETA].sin_cos();
    #[rustfmt::skip]
    let j = Matrix6::new(
        1.0, 0.0, 0.0, 0.0,     0.0,            0.0,
        0.0, 1.0, 0.0, 0.0,     0.0,            0.0,
        0.0, 0.0, 1.0, 0.0,     0.0,            0.0,
        1.0, 0.0, 0.0, ca * cb, -rho * sa * cb, -rho * ca * sb,
        0.0, 1.0, 0.0, sa * cb, rho * ca * cb,  -rho * sa * sb,
        0.0, 0.0, 1.0, sb,      0.0,            rho * cb,
    );
    j
}

#[cfg(test)]
mod tests {
    use std::f64::consts::{FRAC_PI_2, PI};

    use super::*;

    fn robots(q: &Vector6<f64>) -> Vector6<f64> {
        let (h1, h2) = inverse(q);
        Vector6::new(h1.x, h1.y, h1.z, h2.x, h2.y, h2.z)
    }

    #[test]
    fn direct_gives_the_segment_in_spherical_coordinates() {
        let h1 = Vector3::new(1.0, 2.0, 0.0);
        let h2 = Vector3::new(1.0 - 0.3, 2.0 + 0.3 * 3f64.sqrt(), 0.6 * 3f64.sqrt());
        let q = direct(&h1, &h2);
        // Δ = 0.6·(cos 120°, sin 120°)·cos 60° horizontally, 0.6·√3 up: ρ = 1.2.
        assert!((q.fixed_rows::<3>(0) - h1).norm() < 1e-15);
        assert!((q[RHO] - 1.2).abs() < 1e-12);
        assert!((q[ALPHA] - 2.0 * PI / 3.0).abs() < 1e-12);
        assert!((q[BETA] - PI / 3.0).abs() < 1e-12);
    }

    #[test]
    fn direct_and_inverse_round_trip() {
        let qs = [
            Vector6::new(0.3, -0.2, 0.0, 1.2, 0.0, FRAC_PI_2 - 0.1),
            Vector6::new(-1.0, 0.5, 0.0, 0.75, 2.9, 4.0 * PI / 9.0),
            Vector6::new(2.0, 1.0, 0.5, 2.0, -2.0, -0.4),
            Vector6::new(0.0, 0.0, 0.0, 0.5, PI, 0.0),
        ];
        for q in qs {
            let (h1, h2) = inverse(&q);
            let back = direct(&h1, &h2);
            assert!((back - q).norm() < 1e-12, "{q} → {back}");
        }
        let pairs = [
            (Vector3::new(0.1, 0.2, 0.0), Vector3::new(-0.4, 1.0, 1.5)),
            (Vector3::new(3.0, -1.0, 0.0), Vector3::new(2.0, -2.0, -0.5)),
        ];
        for (h1, h2) in pairs {
            let (b1, b2) = inverse(&direct(&h1, &h2));
            assert!((b1 - h1).norm() < 1e-12 && (b2 - h2).norm() < 1e-12);
        }
    }

    #[test]
    fn straight_above_the_azimuth_is_zero_and_the_elevation_a_right_angle() {
        let q = direct(&Vector3::new(0.5, 0.5, 0.0), &Vector3::new(0.5, 0.5, 1.2));
        assert_eq!((q[ALPHA], q[BETA]), (0.0, FRAC_PI_2));
        assert!((q[RHO] - 1.2).abs() < 1e-15);
    }

    #[test]
    fn the_jacobian_of_eq_9_matches_central_differences_of_the_inverse() {
        let qs = [
            Vector6::new(0.3, -0.2, 0.0, 1.2, 0.0, FRAC_PI_2),
            Vector6::new(-1.0, 0.5, 0.0, 0.75, 2.9, 4.0 * PI / 9.0),
            Vector6::new(2.0, 1.0, 0.5, 2.0, -2.0, -0.4),
            Vector6::new(0.0, 0.0, 0.0, 0.5, 1.0, 0.3),
        ];
        let h = 1e-6;
        for q in qs {
            let j = inverse_jacobian(&q);
            for k in 0..6 {
                let mut dq = Vector6::zeros();
                dq[k] = h;
                let column = (robots(&(q + dq)) - robots(&(q - dq))) / (2.0 * h);
                let error = (j.column(k) - column).amax();
                assert!(error < 1e-8, "q = {q}, column {k}: {error}");
            }
        }
    }
}

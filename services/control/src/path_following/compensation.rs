//! The UAV's dynamic compensation of §IV-D, eq. (18), on the identified model
//! of the Bebop 2 behind its autopilot (eq. 1, Table I).
//!
//! In the UAV's own frame, eq. (1) is v̇ = K_u u − K_v v for v = [forward, left,
//! up, yaw rate] (the paper's f₁, f₂ are K_u, K_v rotated into the world
//! frame). Eq. (18) inverts it: u = K_u⁻¹(v̇_r + L_d(v_r − v) + K_v v), which
//! leaves the velocity error v_e = v_r − v with v̇_e = −L_d v_e.
//!
//! The output is the autopilot's normalised input u ∈ [−1, 1]⁴ (§II): ±1 is
//! the configured maximum, 5° of tilt forward/left, 1 m/s up, 100°/s of yaw
//! (counter-clockwise). Table I's constants were identified for exactly these
//! limits. Each component is clipped to [−1, 1], as the autopilot takes no
//! more.

use nalgebra::Vector4;

/// Table I: K₁ … K₈ of eq. (1), identified for the limits of §II.
pub const BEBOP_K: [f64; 8] = [0.8417, 0.1823, 0.8354, 0.1710, 3.966, 4.001, 9.8524, 4.7295];

/// Eq. (18)'s gains and the model it inverts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicCompensation {
    /// K_u = diag(K₁, K₃, K₅, K₇): acceleration per unit input.
    pub k_u: Vector4<f64>,
    /// K_v = diag(K₂, K₄, K₆, K₈): damping [1/s].
    pub k_v: Vector4<f64>,
    /// L_d: the velocity-error gains [1/s].
    pub l_d: Vector4<f64>,
}

impl DynamicCompensation {
    /// The Bebop 2 of Table I with the gains `l_d` (eq. 19: diag[2 2 1.8 5]).
    pub fn bebop(l_d: Vector4<f64>) -> Self {
        let k = BEBOP_K;
        Self {
            k_u: Vector4::new(k[0], k[2], k[4], k[6]),
            k_v: Vector4::new(k[1], k[3], k[5], k[7]),
            l_d,
        }
    }

    /// v₂ᴰ of eq. (18), clipped to the autopilot's [−1, 1] per component, from
    /// the reference's derivative `v_r_dot`, the reference `v_r` and the UAV's
    /// velocity `v`, all [forward, left, up, yaw rate] in the UAV's frame.
    pub fn normalised_input(
        &self,
        v_r_dot: &Vector4<f64>,
        v_r: &Vector4<f64>,
        v: &Vector4<f64>,
    ) -> Vector4<f64> {
        (v_r_dot + self.l_d.component_mul(&(v_r - v)) + self.k_v.component_mul(v))
            .component_div(&self.k_u)
            .map(|u| u.clamp(-1.0, 1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const L_D: Vector4<f64> = Vector4::new(2.0, 2.0, 1.8, 5.0);

    #[test]
    fn the_bebop_constants_are_table_i() {
        let c = DynamicCompensation::bebop(L_D);
        assert_eq!(c.k_u.as_slice(), &[0.8417, 0.8354, 3.966, 9.8524]);
        assert_eq!(c.k_v.as_slice(), &[0.1823, 0.1710, 4.001, 4.7295]);
        assert_eq!(c.l_d, L_D);
    }

    #[test]
    fn a_steady_reference_needs_the_input_that_holds_it() {
        let c = DynamicCompensation::bebop(L_D);
        let v = Vector4::new(0.3, -0.2, 0.1, 0.5);
        let u = c.normalised_input(&Vector4::zeros(), &v, &v);
        // v̇ = K_u u − K_v v = 0.
        assert!((c.k_u.component_mul(&u) - c.k_v.component_mul(&v)).norm() < 1e-15);
    }

    #[test]
    fn inputs_are_clipped_to_the_autopilot_s_range() {
        let c = DynamicCompensation::bebop(L_D);
        let u = c.normalised_input(
            &Vector4::new(10.0, -10.0, 0.0, 0.0),
            &Vector4::new(0.0, 0.0, 5.0, -5.0),
            &Vector4::zeros(),
        );
        assert_eq!(u, Vector4::new(1.0, -1.0, 1.0, -1.0));
    }

    /// Eq. (1) in the UAV's frame, v̇ = K_u u − K_v v, integrated by RK4 with
    /// u held over each 0.1 s control period; the reference is a smooth
    /// manoeuvre well inside the input range.
    #[test]
    fn the_compensated_velocity_error_decays_as_minus_l_d_times_itself() {
        let c = DynamicCompensation::bebop(L_D);
        let model =
            |v: &Vector4<f64>, u: &Vector4<f64>| c.k_u.component_mul(u) - c.k_v.component_mul(v);
        let reference = |t: f64| {
            let w = 0.4;
            (
                Vector4::new(
                    0.3 * (w * t).sin(),
                    0.2 * (w * t).cos(),
                    0.1 * (w * t).sin(),
                    0.3 * (w * t).cos(),
                ),
                w * Vector4::new(
                    0.3 * (w * t).cos(),
                    -0.2 * (w * t).sin(),
                    0.1 * (w * t).cos(),
                    -0.3 * (w * t).sin(),
                ),
            )
        };
        // A continuous-time check (u recomputed at every RK4 stage): v_e(t) =
        // v_e(0)·exp(−L_d t) to the integrator's accuracy.
        let v0 = Vector4::new(0.2, -0.1, 0.15, -0.3);
        let e0 = reference(0.0).0 - v0;
        let mut v = v0;
        let h = 1e-3;
        let mut max_input: f64 = 0.0;
        let mut derivative = |t: f64, v: &Vector4<f64>| {
            let (r, r_dot) = reference(t);
            let u = c.normalised_input(&r_dot, &r, v);
            max_input = max_input.max(u.amax());
            model(v, &u)
        };
        for k in 0..3000 {
            let t = f64::from(k) * h;
            let k1 = derivative(t, &v);
            let k2 = derivative(t + h / 2.0, &(v + k1 * (h / 2.0)));
            let k3 = derivative(t + h / 2.0, &(v + k2 * (h / 2.0)));
            let k4 = derivative(t + h, &(v + k3 * h));
            v += (k1 + 2.0 * k2 + 2.0 * k3 + k4) * (h / 6.0);
            let t = t + h;
            let expected = e0.component_mul(&(-L_D * t).map(f64::exp));
            let error = reference(t).0 - v;
            assert!(
                (error - expected).amax() < 1e-9,
                "t = {t}: {error} vs {expected}"
            );
        }
        assert!(max_input < 1.0, "the check needs the unsaturated case");
    }

    #[test]
    fn held_over_the_control_period_the_error_still_converges() {
        // The station holds u for 0.1 s (zero-order hold) and differences v_r:
        // not exactly −L_d v_e any more, but a 0.1 s period is short against
        // 1/L_d, so the error still vanishes.
        let c = DynamicCompensation::bebop(L_D);
        let mut v = Vector4::zeros();
        let target = Vector4::new(0.4, -0.3, 0.2, 0.5);
        for _ in 0..100 {
            let u = c.normalised_input(&Vector4::zeros(), &target, &v);
            for _ in 0..100 {
                v += (c.k_u.component_mul(&u) - c.k_v.component_mul(&v)) * 1e-3;
            }
        }
        assert!((v - target).amax() < 1e-6, "{v}");
    }
}

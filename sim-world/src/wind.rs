//! The pedestal-fan disturbance of uav-ugv-leader-follower §4.3 (Table 4.2).
//!
//! The paper's fan is a Polaris PSF 40 DAS: 400 mm propeller, 1350 rpm, 55 W, placed
//! 1 m from the takeoff point, at (−1, 0) blowing towards +x, at (0, −1) towards +y
//! ("0°") and at (−0.71, −0.71) towards the origin ("45°"). The paper gives no air
//! speeds, so the jet is modelled as a round turbulent free jet (Pope, *Turbulent
//! Flows*, §5.1; Rajaratnam, *Turbulent Jets*, ch. 2) with fan-like constants:
//!
//! * centreline speed `U_c(x) = U₀·min(1, B·D/x)` at axial distance x (self-similar
//!   far field, U_c ∝ 1/x, after a potential core of length B·D);
//! * Gaussian off-axis fall-off `U = U_c·exp(−ln 2·(r/r½)²)`, with half-velocity
//!   radius `r½(x) = D/2 + S·x` (S ≈ 0.1 is the round-jet spreading rate);
//! * nothing behind the outlet plane (x ≤ 0).
//!
//! Turbulence multiplies the local mean speed: `u = U·(ê + I·g(t))`, where g holds
//! three independent unit first-order Gauss–Markov processes (correlation time T),
//! drawn from the fan's own seeded stream. The fluctuation is uniform over the jet
//! (one gust per fan at a time), which is adequate for a body much smaller than the
//! jet's integral scale only as a first approximation; it is documented as such.
//!
//! The vehicles turn the wind into a force: the QDrone through its linear rotor drag
//! on the air-relative velocity (`QDroneParams::drag`), the Bebop through the damping
//! of its identified model (K₂, K₄, K₆).

use nalgebra::{Unit, Vector3};
use rand_chacha::ChaCha8Rng;

use crate::noise::GaussMarkov;

/// A fan's geometry and jet constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FanParams {
    /// Centre of the outlet [m].
    pub position: Vector3<f64>,
    /// Blowing direction (unit).
    pub direction: Unit<Vector3<f64>>,
    /// Mean outlet speed U₀ [m/s].
    pub outlet_speed: f64,
    /// Propeller diameter D [m].
    pub diameter: f64,
    /// Potential-core coefficient B (core length B·D).
    pub core_coefficient: f64,
    /// Spreading rate S of the half-velocity radius.
    pub spread_rate: f64,
    /// Turbulence intensity I (r.m.s. fluctuation / local mean speed).
    pub turbulence_intensity: f64,
    /// Turbulence correlation time T [s].
    pub turbulence_time: f64,
}

impl FanParams {
    /// The paper's Polaris PSF 40 DAS at maximum speed, outlet centre at `position`,
    /// blowing horizontally along `yaw` (counter-clockwise from +x).
    ///
    /// Table 4.2 gives D = 0.4 m; the rest are estimates for a 55 W, 1350 rpm
    /// household fan (the scenario file's defaults): U₀ = 4 m/s, B = 2 (a swirling fan
    /// jet decays much sooner than a nozzle jet's B ≈ 6), so 3.2 m/s on the axis 1 m
    /// away; S = 0.1; I = 0.1; T = 0.2 s.
    pub fn polaris_psf40(position: Vector3<f64>, yaw: f64) -> Self {
        Self {
            position,
            direction: Unit::new_normalize(Vector3::new(yaw.cos(), yaw.sin(), 0.0)),
            outlet_speed: 4.0,
            diameter: 0.4,
            core_coefficient: 2.0,
            spread_rate: 0.1,
            turbulence_intensity: 0.1,
            turbulence_time: 0.2,
        }
    }

    /// Mean (time-averaged) jet velocity at `p` [m/s].
    pub fn mean_velocity_at(&self, p: &Vector3<f64>) -> Vector3<f64> {
        let rel = p - self.position;
        let x = rel.dot(&self.direction);
        if x <= 0.0 {
            return Vector3::zeros();
        }
        let r2 = (rel - self.direction.into_inner() * x).norm_squared();
        let d = self.diameter;
        let centre = self.outlet_speed * (self.core_coefficient * d / x).min(1.0);
        let half = 0.5 * d + self.spread_rate * x;
        let speed = centre * (-std::f64::consts::LN_2 * r2 / (half * half)).exp();
        self.direction.into_inner() * speed
    }
}

/// A fan with its turbulence state and random stream.
#[derive(Debug, Clone)]
pub struct Fan {
    params: FanParams,
    gusts: [GaussMarkov; 3],
    gust: Vector3<f64>,
    rng: ChaCha8Rng,
}

impl Fan {
    /// A fan drawing its turbulence from `rng` (derive it with
    /// [`crate::noise::stream`] from the run seed and the fan's name).
    pub fn new(params: FanParams, mut rng: ChaCha8Rng) -> Self {
        let mut gusts = std::array::from_fn(|_| GaussMarkov::new(1.0, params.turbulence_time));
        // Draw the first (stationary) value of each process now.
        let gust = Vector3::from_fn(|i, _| gusts[i].step(0.0, &mut rng));
        Self {
            params,
            gusts,
            gust,
            rng,
        }
    }

    /// The fan's parameters.
    pub fn params(&self) -> &FanParams {
        &self.params
    }

    /// Advances the turbulence by `dt` seconds.
    pub fn advance(&mut self, dt: f64) {
        for (g, process) in self.gust.iter_mut().zip(self.gusts.iter_mut()) {
            *g = process.step(dt, &mut self.rng);
        }
    }

    /// Instantaneous wind velocity at `p`: the mean jet plus its current gust.
    pub fn velocity_at(&self, p: &Vector3<f64>) -> Vector3<f64> {
        let mean = self.params.mean_velocity_at(p);
        mean + self.gust * (self.params.turbulence_intensity * mean.norm())
    }
}

/// An outdoor wind (lidar-tree-avoidance-sdnlc flies outdoors): a steady mean
/// plus gusts, three independent first-order Gauss–Markov processes of σ and
/// correlation time τ per world axis (the vertical one a third of the
/// horizontal, as near the ground), from its own seeded stream. Uniform over the
/// site: a field much larger than the vehicle, to a first approximation.
#[derive(Debug, Clone)]
pub struct Breeze {
    mean: Vector3<f64>,
    gusts: [GaussMarkov; 3],
    gust: Vector3<f64>,
    rng: ChaCha8Rng,
}

impl Breeze {
    /// A wind of horizontal `mean` [m/s] with gusts of σ `gust_sigma` [m/s] and
    /// correlation time `gust_tau` [s] (> 0), drawing from `rng`.
    pub fn new(mean: Vector3<f64>, gust_sigma: f64, gust_tau: f64, mut rng: ChaCha8Rng) -> Self {
        let sigmas = [gust_sigma, gust_sigma, gust_sigma / 3.0];
        let mut gusts = sigmas.map(|sigma| GaussMarkov::new(sigma, gust_tau));
        let gust = Vector3::from_fn(|i, _| gusts[i].step(0.0, &mut rng));
        Self {
            mean,
            gusts,
            gust,
            rng,
        }
    }

    /// Advances the gusts by `dt` seconds.
    pub fn advance(&mut self, dt: f64) {
        for (g, process) in self.gust.iter_mut().zip(self.gusts.iter_mut()) {
            *g = process.step(dt, &mut self.rng);
        }
    }

    /// The wind velocity now, everywhere [m/s].
    pub fn velocity(&self) -> Vector3<f64> {
        self.mean + self.gust
    }
}

/// The sum of several fans' jets (zero everywhere when there are none).
pub fn wind_at(fans: &[Fan], p: &Vector3<f64>) -> Vector3<f64> {
    fans.iter().map(|f| f.velocity_at(p)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::stream;

    fn paper_fan_at_0_degrees() -> FanParams {
        FanParams::polaris_psf40(Vector3::new(-1.0, 0.0, 1.0), 0.0)
    }

    #[test]
    fn the_jet_blows_along_its_axis_at_the_core_speed_near_the_outlet() {
        let f = paper_fan_at_0_degrees();
        let v = f.mean_velocity_at(&Vector3::new(-0.9, 0.0, 1.0));
        assert!((v - Vector3::new(4.0, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn the_centreline_speed_decays_as_one_over_distance_past_the_core() {
        let f = paper_fan_at_0_degrees();
        // Takeoff point: 1 m downstream, B·D/x = 0.8.
        let at_1 = f.mean_velocity_at(&Vector3::new(0.0, 0.0, 1.0)).x;
        let at_2 = f.mean_velocity_at(&Vector3::new(1.0, 0.0, 1.0)).x;
        assert!((at_1 - 3.2).abs() < 1e-12);
        assert!((at_2 - 1.6).abs() < 1e-12);
    }

    #[test]
    fn the_speed_halves_at_the_half_velocity_radius_off_axis() {
        let f = paper_fan_at_0_degrees();
        let on = f.mean_velocity_at(&Vector3::new(0.0, 0.0, 1.0)).x;
        let half = 0.2 + 0.1;
        let off = f.mean_velocity_at(&Vector3::new(0.0, half, 1.0)).x;
        assert!((off / on - 0.5).abs() < 1e-12);
        assert!(f.mean_velocity_at(&Vector3::new(0.0, 2.0, 1.0)).norm() < 1e-6 * on);
    }

    #[test]
    fn nothing_blows_behind_the_fan() {
        let f = paper_fan_at_0_degrees();
        assert_eq!(
            f.mean_velocity_at(&Vector3::new(-1.5, 0.0, 1.0)),
            Vector3::zeros()
        );
    }

    #[test]
    fn the_45_degree_fan_blows_towards_the_takeoff_point() {
        let yaw = std::f64::consts::FRAC_PI_4;
        let f = FanParams::polaris_psf40(Vector3::new(-0.71, -0.71, 1.0), yaw);
        let v = f.mean_velocity_at(&Vector3::new(0.0, 0.0, 1.0));
        assert!((v.x - v.y).abs() < 1e-9 && v.x > 0.0);
    }

    #[test]
    fn turbulence_is_reproducible_from_the_seed_and_has_the_set_intensity() {
        let params = paper_fan_at_0_degrees();
        let p = Vector3::new(0.0, 0.0, 1.0);
        let run = |seed| {
            let mut fan = Fan::new(params, stream(seed, "fan/0"));
            (0..20_000)
                .map(|_| {
                    fan.advance(1e-3);
                    fan.velocity_at(&p).x
                })
                .collect::<Vec<_>>()
        };
        let a = run(7);
        assert_eq!(a, run(7));
        assert_ne!(a, run(8));
        let mean = a.iter().sum::<f64>() / a.len() as f64;
        let var = a.iter().map(|u| (u - mean).powi(2)).sum::<f64>() / a.len() as f64;
        // 20 s of a 0.2 s-correlated process: ~50 independent samples, loose bounds.
        let intensity = var.sqrt() / 3.2;
        assert!((0.05..0.16).contains(&intensity), "intensity {intensity}");
        assert!((mean - 3.2).abs() < 0.4, "mean {mean}");
    }

    #[test]
    fn fans_superpose() {
        let fans = [
            Fan::new(paper_fan_at_0_degrees(), stream(1, "a")),
            Fan::new(
                FanParams::polaris_psf40(Vector3::new(0.0, -1.0, 1.0), std::f64::consts::FRAC_PI_2),
                stream(1, "b"),
            ),
        ];
        let p = Vector3::new(0.0, 0.0, 1.0);
        let w = wind_at(&fans, &p);
        assert!((w - fans[0].velocity_at(&p) - fans[1].velocity_at(&p)).norm() < 1e-12);
        assert!(w.x > 0.0 && w.y > 0.0);
    }

    #[test]
    fn a_breeze_blows_its_mean_with_gusts_of_its_spread() {
        let mut breeze = Breeze::new(
            Vector3::new(2.0, 0.0, 0.0),
            0.5,
            3.0,
            stream(5, "wind/outdoor"),
        );
        let n = 20_000;
        let samples: Vec<Vector3<f64>> = (0..n)
            .map(|_| {
                breeze.advance(0.01);
                breeze.velocity()
            })
            .collect();
        let mean = samples.iter().sum::<Vector3<f64>>() / f64::from(n);
        // 200 s of 3 s gusts: the mean is within a few σ/√(200/6) of 2 m/s.
        assert!((mean.x - 2.0).abs() < 0.3 && mean.y.abs() < 0.3, "{mean}");
        let sd_y =
            (samples.iter().map(|v| (v.y - mean.y).powi(2)).sum::<f64>() / f64::from(n)).sqrt();
        assert!((0.3..0.7).contains(&sd_y), "{sd_y}");
    }
}

//! A synthetic Sweep for the tests: 360 beams at 1° against round trunks.

use nalgebra::Vector2;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::Rng;
use rand_distr::{Distribution, Normal};

use super::filter::Return;

/// A round trunk in the world.
#[derive(Debug, Clone, Copy)]
pub struct Tree {
    pub centre: Vector2<f64>,
    pub radius_m: f64,
}

/// The Sweep's range [m].
pub const SWEEP_RANGE_M: f64 = 40.0;

/// Range along a ray from `origin` in the unit direction `dir` to the nearest
/// trunk, if any within the Sweep's range.
fn raycast(origin: &Vector2<f64>, dir: &Vector2<f64>, trees: &[Tree]) -> Option<f64> {
    trees
        .iter()
        .filter_map(|tree| {
            let rel = origin - tree.centre;
            let b = dir.dot(&rel);
            let disc = b * b - (rel.norm_squared() - tree.radius_m * tree.radius_m);
            if disc < 0.0 {
                return None;
            }
            let t = -b - disc.sqrt();
            (t > 0.0).then_some(t)
        })
        .min_by(f64::total_cmp)
        .filter(|&t| t <= SWEEP_RANGE_M)
}

/// One lap from `position` with yaw `yaw`: a return per beam that hits a trunk
/// (health 200), in beam order from θ̄ = 0°. With `noise`, ranges get 1 cm σ
/// and one beam in ten that hits nothing returns a spurious point 0.5–4.5 m
/// away with a health of at most 140 (to be dropped by eq. 12).
pub fn scan(
    position: &Vector2<f64>,
    yaw: f64,
    trees: &[Tree],
    mut noise: Option<&mut ChaCha8Rng>,
) -> Vec<Return> {
    let range_noise = Normal::new(0.0, 0.01).unwrap();
    let mut lap = Vec::with_capacity(360);
    for i in 0..360 {
        let angle = f64::to_radians(f64::from(i));
        let (s, c) = (yaw + angle).sin_cos();
        let hit = raycast(position, &Vector2::new(c, s), trees);
        match (hit, noise.as_deref_mut()) {
            (Some(range), None) => lap.push(Return {
                range_m: range,
                angle_rad: angle,
                health: 200,
            }),
            (Some(range), Some(rng)) => lap.push(Return {
                range_m: range + range_noise.sample(rng),
                angle_rad: angle,
                health: 160 + (rng.next_u32() % 95) as u8,
            }),
            (None, Some(rng)) => {
                if rng.next_u32() % 10 == 0 {
                    lap.push(Return {
                        range_m: 0.5 + f64::from(rng.next_u32() % 4000) / 1000.0,
                        angle_rad: angle,
                        health: (rng.next_u32() % 141) as u8,
                    });
                }
            }
            (None, None) => {}
        }
    }
    lap
}

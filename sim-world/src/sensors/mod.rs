//! Sensor models: each takes the truth it needs as arguments (poses, a [`Scene`] of
//! solids, sim time in integer ns) plus its own seeded random stream
//! ([`crate::noise::stream`]), and never owns the world.
//!
//! Every sensor has a config with documented defaults, an exact integer-ns
//! [`Schedule`], and a `sample` that measures at the instant it is called and advances
//! the schedule. Large outputs (clouds, scans) are written into caller-provided buffers,
//! so the per-sample paths do not allocate. The World drives them as:
//!
//! ```text
//! if lidar.due(now_ns) { lidar.sample(now_ns, &pose, &scene, &mut scan); publish(&scan) }
//! ```
//!
//! [`Scene`]: crate::geometry::Scene

pub mod barometer;
pub mod battery;
pub mod depth;
pub mod gps;
pub mod imu;
pub mod lidar;
pub mod mocap;
pub mod ultrasonic;

use nalgebra::{Isometry3, Unit, Vector3};

use crate::geometry::{Ray, Scene, SceneHit};

const NS_PER_S: u128 = 1_000_000_000;

/// An invalid sensor configuration.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("invalid {sensor} config: `{field}` {requirement}")]
pub struct ConfigError {
    /// The sensor kind.
    pub sensor: &'static str,
    /// The offending field.
    pub field: &'static str,
    /// What the field must satisfy.
    pub requirement: &'static str,
}

/// Returns `Err` naming `field` unless `ok`.
fn require(
    ok: bool,
    sensor: &'static str,
    field: &'static str,
    requirement: &'static str,
) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError {
            sensor,
            field,
            requirement,
        })
    }
}

/// Sample instants of a fixed-rate sensor, exact in integer nanoseconds.
///
/// The k-th instant is `origin + ⌈k·10⁹ / rate⌉` ns, so a rate that does not divide
/// 10⁹ (120 Hz) keeps its long-run rate exactly instead of accumulating a rounded
/// period's error. When the caller's ticks are coarser than the period, the instants
/// that fell between two ticks are counted in [`Schedule::missed`], never lost silently.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Schedule {
    rate_hz: u32,
    origin_ns: u64,
    index: u64,
    missed: u64,
}

impl Schedule {
    /// A schedule at `rate_hz` (> 0) whose first instant is `origin_ns`.
    pub fn new(rate_hz: u32, origin_ns: u64) -> Self {
        assert!(rate_hz > 0, "sensor rate must be positive");
        Self {
            rate_hz,
            origin_ns,
            index: 0,
            missed: 0,
        }
    }

    /// The rate (Hz).
    pub fn rate_hz(&self) -> u32 {
        self.rate_hz
    }

    fn instant(&self, k: u64) -> u64 {
        let offset = (u128::from(k) * NS_PER_S).div_ceil(u128::from(self.rate_hz));
        self.origin_ns + u64::try_from(offset).expect("schedule beyond u64 ns")
    }

    /// The next sample instant (ns).
    pub fn next_ns(&self) -> u64 {
        self.instant(self.index)
    }

    /// Whether a sample is due at `now_ns`.
    pub fn due(&self, now_ns: u64) -> bool {
        now_ns >= self.next_ns()
    }

    /// Marks a sample taken at `now_ns`: the next instant becomes the first after
    /// `now_ns`. Due instants skipped over (ticks coarser than the period) are added to
    /// [`Schedule::missed`].
    pub fn advance(&mut self, now_ns: u64) {
        if now_ns < self.origin_ns {
            return;
        }
        let elapsed = u128::from(now_ns - self.origin_ns);
        let next = u64::try_from(elapsed * u128::from(self.rate_hz) / NS_PER_S + 1)
            .expect("schedule beyond u64 ns");
        if next > self.index + 1 {
            self.missed += next - self.index - 1;
        }
        self.index = self.index.max(next);
    }

    /// Sample instants that came due but were skipped because ticks were too coarse.
    pub fn missed(&self) -> u64 {
        self.missed
    }
}

/// Scheduling common to all sensors.
pub trait Sensor {
    /// The sensor's schedule.
    fn schedule(&self) -> &Schedule;

    /// Whether a sample is due at `now_ns`.
    fn due(&self, now_ns: u64) -> bool {
        self.schedule().due(now_ns)
    }

    /// The next sample instant (ns).
    fn next_sample_ns(&self) -> u64 {
        self.schedule().next_ns()
    }
}

/// Casts `dir` (a unit vector in the sensor frame) from a sensor whose frame in the
/// world is `sensor`, returning the world ray and its nearest hit.
fn cast_from(
    sensor: &Isometry3<f64>,
    dir: &Unit<Vector3<f64>>,
    scene: &Scene<'_>,
    max_range: f64,
) -> (Ray, Option<SceneHit>) {
    let ray = Ray::new(sensor.translation.vector.into(), sensor.rotation * *dir);
    (ray, scene.cast(&ray, max_range))
}

/// Cosine of the angle between a ray and the surface normal it hit, in `[0, 1]`.
fn incidence_cos(ray: &Ray, hit: &SceneHit) -> f64 {
    (-ray.dir.dot(&hit.hit.normal)).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count_samples(mut s: Schedule, tick_ns: u64, until_ns: u64) -> (u64, Vec<u64>) {
        let mut stamps = Vec::new();
        let mut now = 0;
        while now < until_ns {
            if s.due(now) {
                stamps.push(now);
                s.advance(now);
            }
            now += tick_ns;
        }
        (s.missed(), stamps)
    }

    #[test]
    fn sensor_rates_are_exact_over_ten_seconds_of_ns_ticks() {
        let ten_s = 10_000_000_000;
        let cases = [
            (120, 1_000_000),
            (100, 1_000_000),
            (5, 1_000_000),
            (20, 250_000),
            (120, 333_333),
        ];
        for (rate, tick) in cases {
            let (missed, stamps) = count_samples(Schedule::new(rate, 0), tick, ten_s);
            assert_eq!(
                stamps.len() as u64,
                10 * u64::from(rate),
                "{rate} Hz at {tick} ns ticks"
            );
            assert_eq!(missed, 0);
        }
    }

    #[test]
    fn schedule_instants_are_the_ceiling_of_k_periods() {
        let mut s = Schedule::new(120, 1_000);
        let mut instants = Vec::new();
        for _ in 0..1201 {
            instants.push(s.next_ns());
            let now = s.next_ns();
            s.advance(now);
        }
        assert_eq!(instants[0], 1_000);
        assert_eq!(instants[1], 1_000 + 8_333_334);
        assert_eq!(instants[3], 1_000 + 25_000_000);
        assert_eq!(instants[1200], 1_000 + 10_000_000_000);
        assert!(
            instants
                .windows(2)
                .all(|w| (8_333_333..=8_333_334).contains(&(w[1] - w[0])))
        );
        assert_eq!(s.missed(), 0);
    }

    #[test]
    fn ticks_coarser_than_the_period_count_the_missed_samples() {
        // Ticks at 0, 25, …, 975 ms: instants 0..=97 came due (10 ms apart), 40 were taken.
        let (missed, stamps) = count_samples(Schedule::new(100, 0), 25_000_000, 1_000_000_000);
        assert_eq!(stamps.len(), 40);
        assert_eq!(missed, 98 - 40);
    }

    #[test]
    fn a_schedule_is_not_due_before_its_origin() {
        let mut s = Schedule::new(10, 5_000);
        assert!(!s.due(4_999));
        s.advance(4_999);
        assert_eq!(s.next_ns(), 5_000);
        assert!(s.due(5_000));
    }
}

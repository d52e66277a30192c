//! Battery state of charge and voltage, from the electrical power the vehicle draws.
//!
//! **Model.** A LiPo pack of `cells` in series with capacity `C` and internal resistance
//! `R`: open-circuit voltage `V_oc(SoC)` from a per-cell discharge table, terminal
//! voltage `V = V_oc − I R`, and Coulomb counting `dSoC/dt = −I / (3600 C)`. The load is
//! given as electrical power `P`; the current solves `P = (V_oc − I R) I`, i.e.
//! `I = (V_oc − √(V_oc² − 4 R P)) / 2R`, limited to the pack's maximum-power point
//! `V_oc / 2R`. [`RotorcraftPower`] and [`GroundPower`] turn thrust or speed into `P`.
//!
//! The level is only exposed: uav-ugv-leader-follower §5 notes the QDrone "became
//! noticeably unstable when the battery charge fell below 70 %", and §3.2 has the leader
//! check its battery level, which is the control layer's business.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::{ConfigError, Schedule, Sensor, require};

/// Open-circuit voltage of one LiPo cell (V) at SoC 0 %, 5 %, …, 100 %: a typical
/// low-rate discharge curve (3.27 V empty, 3.84 V half, 4.20 V full).
const LIPO_OCV: [f64; 21] = [
    3.27, 3.61, 3.69, 3.71, 3.73, 3.75, 3.77, 3.79, 3.80, 3.82, 3.84, 3.85, 3.87, 3.91, 3.95, 3.98,
    4.02, 4.08, 4.11, 4.15, 4.20,
];

/// Open-circuit voltage of one LiPo cell at `soc` in `[0, 1]`, linearly interpolated.
pub fn lipo_cell_ocv(soc: f64) -> f64 {
    let x = soc.clamp(0.0, 1.0) * (LIPO_OCV.len() - 1) as f64;
    let i = (x.floor() as usize).min(LIPO_OCV.len() - 2);
    let f = x - i as f64;
    LIPO_OCV[i] + f * (LIPO_OCV[i + 1] - LIPO_OCV[i])
}

/// Battery configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct BatteryConfig {
    /// Reporting rate (Hz). Default 10.
    pub rate_hz: u32,
    /// Capacity (Ah). Default 4.0: the LiPo "capacity of 4000mA" (mAh), 35C, of
    /// lidar-tree-avoidance-sdnlc §5.
    pub capacity_ah: f64,
    /// Cells in series. Default 3 (3S, assumed: the paper does not say).
    pub cells: u32,
    /// Pack internal resistance (Ω). Default 0.03 (10 mΩ per cell, a 35C pack).
    pub internal_resistance_ohm: f64,
    /// Initial state of charge in `[0, 1]`. Default 1.
    pub initial_soc: f64,
    /// Voltage measurement noise σ (V). Default 0.01.
    pub voltage_sigma_v: f64,
}

impl Default for BatteryConfig {
    fn default() -> Self {
        Self {
            rate_hz: 10,
            capacity_ah: 4.0,
            cells: 3,
            internal_resistance_ohm: 0.03,
            initial_soc: 1.0,
            voltage_sigma_v: 0.01,
        }
    }
}

/// Electrical power of a multirotor from its total thrust, by actuator-disk momentum
/// theory: ideal induced power `T^{3/2} / √(2 ρ A)` over an overall efficiency (figure
/// of merit × motor × ESC), plus a constant avionics and payload load.
#[derive(Clone, Debug, PartialEq)]
pub struct RotorcraftPower {
    /// Total rotor disk area (m²). Default 0.203: four 10-inch propellers, as fitted to
    /// the 550 mm frame of lidar-tree-avoidance-sdnlc §5.
    pub disk_area_m2: f64,
    /// Overall efficiency from electrical to ideal induced power. Default 0.5.
    pub efficiency: f64,
    /// Constant electrical load (W). Default 7: flight controller and radio (5 W,
    /// assumed) plus the Sweep LiDAR's 5 V × 400 mA (§5).
    pub avionics_w: f64,
    /// Air density (kg/m³). Default 1.225 (ISA sea level).
    pub air_density: f64,
}

impl Default for RotorcraftPower {
    fn default() -> Self {
        Self {
            disk_area_m2: 4.0 * std::f64::consts::PI * 0.127 * 0.127,
            efficiency: 0.5,
            avionics_w: 7.0,
            air_density: 1.225,
        }
    }
}

impl RotorcraftPower {
    /// Electrical power (W) at total thrust `thrust_n` (N, clamped at 0).
    pub fn power_w(&self, thrust_n: f64) -> f64 {
        let t = thrust_n.max(0.0);
        t * t.sqrt() / (2.0 * self.air_density * self.disk_area_m2).sqrt() / self.efficiency
            + self.avionics_w
    }
}

/// Electrical power of a wheeled robot: idle load plus a term linear in speed.
#[derive(Clone, Debug, PartialEq)]
pub struct GroundPower {
    /// Power at rest (W): onboard computer and sensors. Default 6 (assumed).
    pub idle_w: f64,
    /// Extra power per m/s of speed (W·s/m). Default 20 (assumed).
    pub w_per_mps: f64,
}

impl Default for GroundPower {
    fn default() -> Self {
        Self {
            idle_w: 6.0,
            w_per_mps: 20.0,
        }
    }
}

impl GroundPower {
    /// Electrical power (W) at `speed_mps`.
    pub fn power_w(&self, speed_mps: f64) -> f64 {
        self.idle_w + self.w_per_mps * speed_mps.abs()
    }
}

/// One battery report.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatteryReading {
    /// Sim time (ns).
    pub stamp_ns: u64,
    /// State of charge in `[0, 1]`.
    pub soc: f64,
    /// Measured terminal voltage (V).
    pub voltage_v: f64,
    /// Current drawn over the last step (A).
    pub current_a: f64,
}

/// A battery pack.
#[derive(Clone, Debug)]
pub struct Battery {
    config: BatteryConfig,
    schedule: Schedule,
    rng: ChaCha8Rng,
    noise: Normal<f64>,
    soc: f64,
    current_a: f64,
    terminal_v: f64,
}

impl Battery {
    /// A pack with `config`, drawing from `rng` (e.g. `noise::stream(seed, "battery/drone-1")`).
    pub fn new(config: BatteryConfig, rng: ChaCha8Rng) -> Result<Self, ConfigError> {
        const S: &str = "battery";
        require(config.rate_hz > 0, S, "rate_hz", "must be > 0")?;
        require(config.capacity_ah > 0.0, S, "capacity_ah", "must be > 0")?;
        require(config.cells > 0, S, "cells", "must be > 0")?;
        require(
            config.internal_resistance_ohm > 0.0,
            S,
            "internal_resistance_ohm",
            "must be > 0",
        )?;
        require(
            (0.0..=1.0).contains(&config.initial_soc),
            S,
            "initial_soc",
            "must be in [0, 1]",
        )?;
        require(
            config.voltage_sigma_v >= 0.0,
            S,
            "voltage_sigma_v",
            "must be ≥ 0",
        )?;
        Ok(Self {
            schedule: Schedule::new(config.rate_hz, 0),
            noise: Normal::new(0.0, config.voltage_sigma_v).expect("validated σ"),
            soc: config.initial_soc,
            current_a: 0.0,
            terminal_v: f64::from(config.cells) * lipo_cell_ocv(config.initial_soc),
            config,
            rng,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &BatteryConfig {
        &self.config
    }

    /// State of charge in `[0, 1]`.
    pub fn soc(&self) -> f64 {
        self.soc
    }

    /// Open-circuit pack voltage (V).
    pub fn open_circuit_voltage(&self) -> f64 {
        f64::from(self.config.cells) * lipo_cell_ocv(self.soc)
    }

    /// True terminal voltage during the last step (V); the open-circuit voltage before
    /// the first step.
    pub fn terminal_voltage(&self) -> f64 {
        self.terminal_v
    }

    /// Drains the pack for `dt_ns` at electrical power `power_w` (W, ≥ 0). Call it every
    /// physics step. Returns the current drawn (A).
    pub fn step(&mut self, dt_ns: u64, power_w: f64) -> f64 {
        let (v, r) = (
            self.open_circuit_voltage(),
            self.config.internal_resistance_ohm,
        );
        let disc = v * v - 4.0 * r * power_w.max(0.0);
        let current = if self.soc > 0.0 {
            (v - disc.max(0.0).sqrt()) / (2.0 * r)
        } else {
            0.0
        };
        self.current_a = current;
        self.terminal_v = v - current * r;
        let drained = current * dt_ns as f64 * 1e-9 / 3600.0 / self.config.capacity_ah;
        self.soc = (self.soc - drained).max(0.0);
        current
    }

    /// Reports the pack's state at `now_ns`.
    pub fn sample(&mut self, now_ns: u64) -> BatteryReading {
        self.schedule.advance(now_ns);
        BatteryReading {
            stamp_ns: now_ns,
            soc: self.soc,
            voltage_v: self.terminal_voltage() + self.noise.sample(&mut self.rng),
            current_a: self.current_a,
        }
    }
}

impl Sensor for Battery {
    fn schedule(&self) -> &Schedule {
        &self.schedule
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::stream;

    const MS: u64 = 1_000_000;

    fn pack(config: BatteryConfig) -> Battery {
        Battery::new(config, stream(6, "battery/drone-1")).unwrap()
    }

    #[test]
    fn the_charge_drained_equals_the_integrated_current() {
        let mut b = pack(BatteryConfig::default());
        let mut amp_hours = 0.0;
        for _ in 0..60_000 {
            amp_hours += b.step(MS, 150.0) * 1e-3 / 3600.0;
        }
        assert!(((1.0 - b.soc()) * 4.0 - amp_hours).abs() < 1e-9);
        // 150 W at ≈ 12 V for a minute: ≈ 0.2 Ah.
        assert!((0.18..0.23).contains(&amp_hours), "{amp_hours} Ah");
    }

    #[test]
    fn current_and_voltage_satisfy_the_power_balance_under_load() {
        let mut b = pack(BatteryConfig {
            initial_soc: 0.5,
            ..Default::default()
        });
        let i = b.step(MS, 200.0);
        assert!((b.terminal_voltage() * i - 200.0).abs() < 1e-9);
        assert!(b.terminal_voltage() < b.open_circuit_voltage());
        assert!((b.open_circuit_voltage() - 3.0 * 3.84).abs() < 1e-3);
    }

    #[test]
    fn the_hovering_sweep_quad_flies_about_a_quarter_hour() {
        // 1.5 kg (lidar-tree-avoidance-sdnlc Table 1) hovering: T = m g.
        let power = RotorcraftPower::default().power_w(1.5 * 9.81);
        let mut b = pack(BatteryConfig::default());
        let mut t_ns = 0;
        let mut below_70 = None;
        while b.soc() > 0.2 {
            b.step(10 * MS, power);
            t_ns += 10 * MS;
            if below_70.is_none() && b.soc() < 0.7 {
                below_70 = Some(t_ns);
            }
        }
        let minutes = t_ns as f64 * 1e-9 / 60.0;
        assert!(
            (10.0..18.0).contains(&minutes),
            "80 % of the pack lasts {minutes} min"
        );
        // The first 30 % go slower than 3/8 of the time: the full pack's higher voltage
        // needs less current for the same power.
        let to_70 = below_70.unwrap() as f64 * 1e-9 / 60.0;
        assert!(
            (0.375..0.45).contains(&(to_70 / minutes)),
            "reaches 70 % after {to_70} min"
        );
    }

    #[test]
    fn voltage_falls_monotonically_with_charge_from_full_to_empty() {
        assert!((lipo_cell_ocv(1.0) - 4.2).abs() < 1e-12);
        assert!((lipo_cell_ocv(0.0) - 3.27).abs() < 1e-12);
        let v: Vec<f64> = (0..=100)
            .map(|k| lipo_cell_ocv(f64::from(k) / 100.0))
            .collect();
        assert!(v.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn an_empty_pack_stays_at_zero_and_a_parked_robot_still_drains() {
        let mut b = pack(BatteryConfig {
            initial_soc: 1e-6,
            ..Default::default()
        });
        for _ in 0..1_000 {
            b.step(10 * MS, 500.0);
        }
        assert_eq!(b.soc(), 0.0);
        assert_eq!(b.step(MS, 500.0), 0.0);
        let parked = GroundPower::default().power_w(0.0);
        assert!(parked > 0.0 && GroundPower::default().power_w(-0.5) > parked);
    }

    #[test]
    fn battery_reports_carry_seeded_voltage_noise() {
        let mut a = pack(BatteryConfig::default());
        let mut b = pack(BatteryConfig::default());
        let (ra, rb) = (a.sample(0), b.sample(0));
        assert_eq!(ra, rb);
        assert!((ra.voltage_v - 12.6).abs() < 0.06);
        assert_eq!(ra.soc, 1.0);
    }
}

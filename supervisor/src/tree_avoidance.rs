//! The metrics of a tree-avoidance flight (lidar-tree-avoidance-sdnlc §6):
//!
//! * the tracking errors |reference − estimate| per axis, from the autopilot's
//!   log (`tree-avoidance/<vehicle>.csv`), which the paper calls the position
//!   "measured by the GPS" (Fig. 13), and |reference − ground truth|;
//! * the translational speeds on the ground truth (Fig. 12);
//! * the change of each control signal between two periods (Fig. 14);
//! * the planner's repulsions and the delay of every lap from the companion's
//!   write to the autopilot's read (`<vehicle>-events.json`, §4.1);
//! * the smallest distance to a trunk and the final distance from the goal.
//!
//! Everything but the goal distance is taken over the mission: from the end of
//! the take-off on.

use std::path::Path;

use scenario::{Axis, Control, Scenario, Statistic, Vehicle};
use serde::Deserialize;
use serde_json::{Value, json};

use crate::checks::statistic;
use crate::truth::{self, Sample};

/// One control period of the autopilot (the columns the metrics use).
#[derive(Debug, Clone, Deserialize)]
pub struct Row {
    pub t_s: f64,
    pub phase: String,
    pub ref_x: Option<f64>,
    pub ref_y: Option<f64>,
    pub ref_z: Option<f64>,
    pub est_x: Option<f64>,
    pub est_y: Option<f64>,
    pub est_z: Option<f64>,
    pub thrust_n: f64,
    pub torque_x: f64,
    pub torque_y: f64,
    pub torque_z: f64,
}

impl Row {
    fn reference(&self) -> Option<[f64; 3]> {
        Some([self.ref_x?, self.ref_y?, self.ref_z?])
    }

    fn estimate(&self) -> Option<[f64; 3]> {
        Some([self.est_x?, self.est_y?, self.est_z?])
    }

    fn in_mission(&self) -> bool {
        self.phase == "mission"
    }
}

/// One lap the autopilot read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lap {
    pub sent_s: f64,
    pub read_s: f64,
    pub points: u64,
}

/// What the run measured of the flight.
#[derive(Debug, Clone, Default)]
pub struct Report {
    pub vehicle: String,
    pub goal: [f64; 2],
    pub reference_yaw_rad: f64,
    pub rows: Vec<Row>,
    pub laps: Vec<Lap>,
    /// The planner's events, as the autopilot logged them.
    pub events: Vec<Value>,
    pub track: Vec<Sample>,
    /// The trunks (the scene's cylinders): centre and radius.
    pub trunks: Vec<([f64; 2], f64)>,
}

/// The tree-avoidance vehicle of the scenario, if it has one.
pub fn vehicle(scenario: &Scenario) -> Option<&Vehicle> {
    scenario
        .vehicles
        .iter()
        .find(|v| matches!(v.control, Some(Control::TreeAvoidance { .. })))
}

fn read_rows(path: &Path) -> Vec<Row> {
    let Ok(mut reader) = csv::Reader::from_path(path) else {
        return Vec::new();
    };
    reader.deserialize().map_while(Result::ok).collect()
}

pub fn measure(
    scenario: &Scenario,
    vehicle: &Vehicle,
    tracks: &std::collections::BTreeMap<String, Vec<Sample>>,
    run_dir: &Path,
) -> Report {
    let Some(Control::TreeAvoidance { goal, .. }) = vehicle.control else {
        unreachable!("measured for the tree-avoidance vehicle");
    };
    let dir = run_dir.join("tree-avoidance");
    let events: Vec<Value> =
        std::fs::read_to_string(dir.join(format!("{}-events.json", vehicle.name)))
            .ok()
            .and_then(|text| serde_json::from_str::<Value>(&text).ok())
            .and_then(|log| log["events"].as_array().cloned())
            .unwrap_or_default();
    let laps = events
        .iter()
        .filter(|e| e["event"] == "lap")
        .filter_map(|e| {
            Some(Lap {
                sent_s: e["sent_s"].as_f64()?,
                read_s: e["t_s"].as_f64()?,
                points: e["points"].as_u64()?,
            })
        })
        .collect();
    Report {
        vehicle: vehicle.name.clone(),
        goal,
        reference_yaw_rad: vehicle.initial.yaw_deg.to_radians(),
        rows: read_rows(&dir.join(format!("{}.csv", vehicle.name))),
        laps,
        events: events.into_iter().filter(|e| e["event"] != "lap").collect(),
        track: tracks.get(&vehicle.name).cloned().unwrap_or_default(),
        trunks: scenario
            .world
            .obstacles
            .iter()
            .filter_map(|o| match *o {
                scenario::Obstacle::Cylinder { base, radius, .. } => Some((base, radius)),
                _ => None,
            })
            .collect(),
    }
}

fn axis_index(axis: Axis) -> Option<usize> {
    match axis {
        Axis::X => Some(0),
        Axis::Y => Some(1),
        Axis::Z => Some(2),
        Axis::Yaw => None,
    }
}

impl Report {
    fn mission(&self, from_s: f64, to_s: f64) -> impl Iterator<Item = &Row> {
        self.rows
            .iter()
            .filter(move |row| row.in_mission() && (from_s..=to_s).contains(&row.t_s))
    }

    /// The mission's window on the ground truth.
    fn mission_track(&self, from_s: f64, to_s: f64) -> &[Sample] {
        let Some(start) = self.rows.iter().find(|r| r.in_mission()).map(|r| r.t_s) else {
            return &[];
        };
        let from = start.max(from_s);
        let begin = self.track.partition_point(|s| s.t_s < from);
        let end = self.track.partition_point(|s| s.t_s <= to_s);
        &self.track[begin..end.max(begin)]
    }

    /// A statistic of |reference − estimate| on `axis` (x, y, z).
    pub fn tracking_error(
        &self,
        axis: Axis,
        stat: Statistic,
        from_s: f64,
        to_s: f64,
    ) -> Option<f64> {
        let i = axis_index(axis)?;
        let mut errors: Vec<f64> = self
            .mission(from_s, to_s)
            .filter_map(|row| Some((row.reference()?[i] - row.estimate()?[i]).abs()))
            .collect();
        statistic(stat, &mut errors)
    }

    /// A statistic of |reference − ground truth| on `axis` (yaw: against the
    /// reference heading).
    pub fn truth_error(&self, axis: Axis, stat: Statistic, from_s: f64, to_s: f64) -> Option<f64> {
        let mut errors: Vec<f64> = self
            .mission(from_s, to_s)
            .filter_map(|row| {
                let sample = truth::at(&self.track, row.t_s)?;
                Some(match axis_index(axis) {
                    Some(i) => (row.reference()?[i] - sample.position[i]).abs(),
                    None => control::wrap_angle(sample.yaw - self.reference_yaw_rad).abs(),
                })
            })
            .collect();
        statistic(stat, &mut errors)
    }

    /// The largest |ẋ|, |ẏ| or |ż| on the ground truth, by differences.
    pub fn speed_max(&self, from_s: f64, to_s: f64) -> Option<f64> {
        self.mission_track(from_s, to_s)
            .windows(2)
            .filter(|w| w[1].t_s > w[0].t_s)
            .flat_map(|w| {
                let dt = w[1].t_s - w[0].t_s;
                (0..3).map(move |i| ((w[1].position[i] - w[0].position[i]) / dt).abs())
            })
            .reduce(f64::max)
    }

    fn step_max(&self, from_s: f64, to_s: f64, signal: impl Fn(&Row) -> f64) -> Option<f64> {
        let rows: Vec<&Row> = self.mission(from_s, to_s).collect();
        rows.windows(2)
            .map(|w| (signal(w[1]) - signal(w[0])).abs())
            .reduce(f64::max)
    }

    pub fn thrust_step_max(&self, from_s: f64, to_s: f64) -> Option<f64> {
        self.step_max(from_s, to_s, |row| row.thrust_n)
    }

    pub fn torque_step_max(&self, from_s: f64, to_s: f64) -> Option<f64> {
        [
            self.step_max(from_s, to_s, |row| row.torque_x),
            self.step_max(from_s, to_s, |row| row.torque_y),
            self.step_max(from_s, to_s, |row| row.torque_z),
        ]
        .into_iter()
        .flatten()
        .reduce(f64::max)
    }

    pub fn repulsions(&self) -> usize {
        self.events
            .iter()
            .filter(|e| e["event"] == "repulsion")
            .count()
    }

    /// The delay of each obstacle report: the laps that carried points (a lap
    /// without is its end-of-lap frame alone).
    fn lap_delays(&self) -> impl Iterator<Item = f64> + '_ {
        self.laps
            .iter()
            .filter(|lap| lap.points > 0)
            .map(|lap| lap.read_s - lap.sent_s)
    }

    pub fn lap_delay_mean(&self) -> Option<f64> {
        let (sum, n) = self
            .lap_delays()
            .fold((0.0, 0usize), |(s, n), d| (s + d, n + 1));
        (n > 0).then(|| sum / n as f64)
    }

    pub fn lap_delay_max(&self) -> Option<f64> {
        self.lap_delays().reduce(f64::max)
    }

    pub fn clearance_min(&self, from_s: f64, to_s: f64) -> Option<f64> {
        self.mission_track(from_s, to_s)
            .iter()
            .flat_map(|s| {
                self.trunks.iter().map(move |(centre, radius)| {
                    (s.position[0] - centre[0]).hypot(s.position[1] - centre[1]) - radius
                })
            })
            .reduce(f64::min)
    }

    pub fn goal_distance(&self) -> Option<f64> {
        let last = self.track.last()?;
        Some((last.position[0] - self.goal[0]).hypot(last.position[1] - self.goal[1]))
    }

    pub fn to_json(&self) -> Value {
        let end = f64::INFINITY;
        let per_axis = |f: &dyn Fn(Axis, Statistic) -> Option<f64>| {
            json!({
                "x": {"mean": f(Axis::X, Statistic::Mean), "max": f(Axis::X, Statistic::Max)},
                "y": {"mean": f(Axis::Y, Statistic::Mean), "max": f(Axis::Y, Statistic::Max)},
                "z": {"mean": f(Axis::Z, Statistic::Mean), "max": f(Axis::Z, Statistic::Max)},
            })
        };
        let first_repulsion = self.events.iter().find(|e| e["event"] == "repulsion");
        json!({
            "vehicle": self.vehicle,
            "tracking_error_m": per_axis(&|a, s| self.tracking_error(a, s, 0.0, end)),
            "truth_error_m": per_axis(&|a, s| self.truth_error(a, s, 0.0, end)),
            "yaw_error_max_rad": self.truth_error(Axis::Yaw, Statistic::Max, 0.0, end),
            "speed_max_mps": self.speed_max(0.0, end),
            "thrust_step_max_n": self.thrust_step_max(0.0, end),
            "torque_step_max_nm": self.torque_step_max(0.0, end),
            "repulsions": self.repulsions(),
            "first_repulsion": first_repulsion,
            "laps_read": self.laps.len(),
            "lap_delay_mean_s": self.lap_delay_mean(),
            "lap_delay_max_s": self.lap_delay_max(),
            "goal_distance_m": self.goal_distance(),
            "clearance_min_m": self.clearance_min(0.0, end),
            "events": self.events,
        })
    }
}

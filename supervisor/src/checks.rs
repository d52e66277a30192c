//! The scenario's checks, evaluated on the run's results: each a named metric with a
//! limit, reported in `summary.json` as `{name, passed, value, limit}`.

use std::path::Path;

use scenario::{Axis, Check, Metric, Scenario, Statistic};
use serde::Serialize;
use serde_json::{Map, Value, json};

use crate::{formation, path_following, tree_avoidance, truth};

#[derive(Debug, Clone, Serialize)]
pub struct CheckResult {
    pub name: String,
    pub passed: bool,
    /// `None` when the run produced no value (e.g. no sample in the window).
    pub value: Option<f64>,
    /// The limit in words, e.g. `≤ 0.05`.
    pub limit: String,
    /// The paper's value of the same measurement, if the scenario gives it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub paper: Option<f64>,
    /// The same measurement in the compared scenario's run (`compare` checks).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compared: Option<f64>,
}

pub struct Results {
    pub sim_time_s: f64,
    pub checks: Vec<CheckResult>,
    pub metrics: Map<String, Value>,
    /// The formation's pair distances (`[formation]` runs only).
    pub formation: Option<formation::Report>,
    /// The path following's measurements (`[path_following]` runs only).
    pub path_following: Option<path_following::Report>,
    /// The tree-avoidance flight's measurements (runs with such a vehicle only).
    pub tree_avoidance: Option<tree_avoidance::Report>,
}

/// What the run measured: the world's final state, the trajectories, the restarts.
struct Measured<'a> {
    final_state: Option<Value>,
    sim_time_s: f64,
    tracks: std::collections::BTreeMap<String, Vec<truth::Sample>>,
    wall_time_s: f64,
    restarts: &'a [(String, usize)],
    scenario: &'a Scenario,
    /// The mission server's `mission/events.json`, if it wrote one.
    mission_log: Option<Value>,
    /// The formation's metrics (`[formation]` runs only).
    formation: Option<formation::Report>,
    /// The path following's measurements (`[path_following]` runs only).
    path_following: Option<path_following::Report>,
    tree_avoidance: Option<tree_avoidance::Report>,
}

impl Measured<'_> {
    /// A world counter, for one vehicle or in total.
    fn counter(&self, key: &str, vehicle: Option<&str>) -> Option<f64> {
        let state = self.final_state.as_ref()?;
        match vehicle {
            None => state["metrics"][key].as_f64(),
            Some(name) => state["vehicles"]
                .as_array()?
                .iter()
                .find(|v| v["name"] == name)?[key]
                .as_f64(),
        }
    }

    /// The ground truth of the check's vehicle (or of every vehicle) in its window.
    fn samples_in_window<'s>(&'s self, check: &Check) -> impl Iterator<Item = &'s truth::Sample> {
        let from = check.from_s.unwrap_or(0.0);
        let to = check.to_s.unwrap_or(f64::INFINITY);
        let vehicle = check.vehicle.clone();
        self.tracks
            .iter()
            .filter(move |(name, _)| vehicle.as_ref().is_none_or(|v| v == *name))
            .flat_map(|(_, track)| track)
            .filter(move |s| (from..=to).contains(&s.t_s))
    }

    /// How far each sample of the window lies outside the world bounds (0 inside),
    /// with the sim time it stands for (the tick period, taken from the track).
    fn outside_bounds(&self, check: &Check) -> Vec<(f64, f64)> {
        let bounds = &self.scenario.world.bounds;
        let tick_s = self.scenario.world.tick_period_ns() as f64 * 1e-9;
        self.samples_in_window(check)
            .map(|s| {
                let excess: f64 = (0..3)
                    .map(|a| {
                        (bounds.min[a] - s.position[a])
                            .max(s.position[a] - bounds.max[a])
                            .max(0.0)
                            .powi(2)
                    })
                    .sum::<f64>()
                    .sqrt();
                (excess, tick_s)
            })
            .collect()
    }

    /// Distances to the setpoint over the check's window.
    fn setpoint_errors(&self, check: &Check) -> Vec<f64> {
        let Some(vehicle) = check.vehicle.as_deref() else {
            return Vec::new();
        };
        let (Some(setpoint), Some(track)) = (
            truth::setpoints(self.scenario).get(vehicle).copied(),
            self.tracks.get(vehicle),
        ) else {
            return Vec::new();
        };
        let from = check.from_s.unwrap_or(0.0);
        let to = check.to_s.unwrap_or(f64::INFINITY);
        track
            .iter()
            .filter(|s| (from..=to).contains(&s.t_s))
            .map(|s| truth::distance(s, &setpoint))
            .collect()
    }

    /// The signed error of one axis over the check's window: position minus
    /// setpoint, yaw wrapped to (−π, π].
    fn axis_errors(&self, check: &Check) -> Vec<f64> {
        let (Some(vehicle), Some(axis)) = (check.vehicle.as_deref(), check.axis) else {
            return Vec::new();
        };
        let (Some(setpoint), Some(track)) = (
            truth::setpoints(self.scenario).get(vehicle).copied(),
            self.tracks.get(vehicle),
        ) else {
            return Vec::new();
        };
        let from = check.from_s.unwrap_or(0.0);
        let to = check.to_s.unwrap_or(f64::INFINITY);
        track
            .iter()
            .filter(|s| (from..=to).contains(&s.t_s))
            .map(|s| {
                let (position, yaw) = setpoint.at(s.t_s);
                match axis {
                    Axis::X => s.position[0] - position[0],
                    Axis::Y => s.position[1] - position[1],
                    Axis::Z => s.position[2] - position[2],
                    Axis::Yaw => {
                        let e = (s.yaw - yaw).rem_euclid(std::f64::consts::TAU);
                        if e > std::f64::consts::PI {
                            e - std::f64::consts::TAU
                        } else {
                            e
                        }
                    }
                }
            })
            .collect()
    }

    fn value(&self, check: &Check) -> Option<f64> {
        match check.metric {
            Metric::AxisError => statistic(check.statistic?, &mut self.axis_errors(check)),
            Metric::SetpointErrorMax => self.setpoint_errors(check).into_iter().reduce(f64::max),
            Metric::SetpointErrorRms => {
                let errors = self.setpoint_errors(check);
                (!errors.is_empty()).then(|| {
                    (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt()
                })
            }
            Metric::Contacts => self.counter("contacts", check.vehicle.as_deref()),
            Metric::HardContacts => self.counter("hard_contacts", check.vehicle.as_deref()),
            Metric::ObstacleContacts => self.counter("obstacle_contacts", check.vehicle.as_deref()),
            Metric::VehicleContacts => self.counter("vehicle_contacts", check.vehicle.as_deref()),
            Metric::GroundContacts => self.counter("ground_contacts", check.vehicle.as_deref()),
            Metric::AltitudeMax => self
                .samples_in_window(check)
                .map(|s| s.position[2])
                .reduce(f64::max),
            Metric::AltitudeMin => self
                .samples_in_window(check)
                .map(|s| s.position[2])
                .reduce(f64::min),
            Metric::OutOfBounds => {
                let outside = self.outside_bounds(check);
                (!outside.is_empty()).then(|| {
                    outside
                        .iter()
                        .filter(|(excess, _)| *excess > 0.0)
                        .map(|(_, dt)| dt)
                        .sum()
                })
            }
            Metric::OutOfBoundsMax => self
                .outside_bounds(check)
                .into_iter()
                .map(|(excess, _)| excess)
                .reduce(f64::max),
            Metric::RejectedCommands => self.counter("rejected_commands", check.vehicle.as_deref()),
            Metric::Restarts => self
                .restarts
                .iter()
                .find(|(name, _)| Some(name.as_str()) == check.process.as_deref())
                .map(|(_, n)| *n as f64),
            Metric::SimTime => Some(self.sim_time_s),
            Metric::RealTimeFactor => {
                (self.wall_time_s > 0.0).then(|| self.sim_time_s / self.wall_time_s)
            }
            Metric::MissionWaypointsReached => {
                let mut next = 0u64;
                for event in self.mission_events("waypoint_reached") {
                    if event["index"].as_u64() != Some(next) {
                        break;
                    }
                    next += 1;
                }
                self.mission_log.as_ref().map(|_| next as f64)
            }
            Metric::MissionReleaseViolations => {
                self.mission_log.as_ref()?;
                let mission = self.scenario.mission.as_ref()?;
                let follower = mission.follower.as_deref()?;
                let (leader, follower) = (
                    self.tracks.get(&mission.leader)?,
                    self.tracks.get(follower)?,
                );
                let releases: Vec<&Value> = self
                    .mission_events("waypoint_released")
                    .chain(self.mission_events("mission_end_released"))
                    .collect();
                let violations = releases
                    .iter()
                    .filter(|event| {
                        let t_s = event["t_s"].as_f64().unwrap_or(f64::NAN);
                        match (truth::at(leader, t_s), truth::at(follower, t_s)) {
                            (Some(l), Some(f)) => {
                                let apart = (l.position[0] - f.position[0])
                                    .hypot(l.position[1] - f.position[1]);
                                apart
                                    >= mission.release_distance_m + check.tolerance_m.unwrap_or(0.0)
                            }
                            _ => true,
                        }
                    })
                    .count();
                Some(violations as f64)
            }
            Metric::MissionLandingError => {
                let mission = self.scenario.mission.as_ref()?;
                let state = self.final_state.as_ref()?;
                let leader = state["vehicles"]
                    .as_array()?
                    .iter()
                    .find(|v| v["name"] == mission.leader.as_str())?;
                let p: Vec<f64> = leader["position"]
                    .as_array()?
                    .iter()
                    .filter_map(Value::as_f64)
                    .collect();
                let [x, y] = mission.landing;
                Some(((p[0] - x).powi(2) + (p[1] - y).powi(2) + p[2].powi(2)).sqrt())
            }
            Metric::MissionStalls => self
                .mission_log
                .as_ref()
                .map(|_| self.mission_events("stalled").count() as f64),
            Metric::MissionSkips => self
                .mission_log
                .as_ref()
                .map(|_| self.mission_events("skipped").count() as f64),
            Metric::MissionHoldErrorRms => {
                let mission = self.scenario.mission.as_ref()?;
                let track = self.tracks.get(&mission.leader)?;
                // Waypoint i is held until waypoint i + 1 (or the landing) is released.
                let released = |index: u64| {
                    self.mission_events("waypoint_released")
                        .find(|e| e["index"].as_u64() == Some(index))
                        .or_else(|| self.mission_events("mission_end_released").next())
                        .and_then(|e| e["t_s"].as_f64())
                        .unwrap_or(f64::INFINITY)
                };
                let mut squares = (0.0, 0usize);
                for reached in self.mission_events("waypoint_reached") {
                    let (Some(index), Some(from)) =
                        (reached["index"].as_u64(), reached["t_s"].as_f64())
                    else {
                        continue;
                    };
                    let Some(waypoint) = mission.waypoints.get(index as usize) else {
                        continue;
                    };
                    let to = released(index + 1);
                    for s in track.iter().filter(|s| s.t_s >= from && s.t_s < to) {
                        let d2: f64 = (0..3).map(|a| (s.position[a] - waypoint[a]).powi(2)).sum();
                        squares = (squares.0 + d2, squares.1 + 1);
                    }
                }
                (squares.1 > 0).then(|| (squares.0 / squares.1 as f64).sqrt())
            }
            Metric::MissionFinish => self
                .mission_events("landed")
                .last()
                .and_then(|event| event["t_s"].as_f64()),
            Metric::FormationGoalError => self.formation.as_ref()?.goal_error_m,
            Metric::FormationDistanceErrorMax => self
                .formation
                .as_ref()?
                .distance_error_max(check.vehicle.as_deref()),
            Metric::FormationSeparationMin => self.formation.as_ref()?.separation_min_m,
            Metric::FormationModeSwitches => {
                let report = self.formation.as_ref()?;
                (report.samples > 0).then_some(report.mode_switches as f64)
            }
            Metric::PathDeviationMax => {
                let (from, to) = window(check);
                self.path_following.as_ref()?.deviation_max(from, to)
            }
            Metric::PathDeviationRms => {
                let (from, to) = window(check);
                self.path_following.as_ref()?.deviation_rms(from, to)
            }
            Metric::PathFormationError => {
                let (from, to) = window(check);
                self.path_following.as_ref()?.formation_error(
                    check.component?,
                    check.statistic?,
                    from,
                    to,
                )
            }
            Metric::Touchdowns => Some(self.path_following.as_ref()?.touchdowns.len() as f64),
            Metric::TouchdownOffsetMax => self
                .path_following
                .as_ref()?
                .touchdowns
                .iter()
                .map(|t| t.offset_m)
                .reduce(f64::max),
            Metric::TouchdownSpeedMax => self
                .path_following
                .as_ref()?
                .touchdowns
                .iter()
                .map(|t| t.speed_mps)
                .reduce(f64::max),
            Metric::TouchdownAlphaErrorMax => self
                .path_following
                .as_ref()?
                .touchdowns
                .iter()
                .filter_map(|t| t.alpha_error_rad)
                .reduce(f64::max),
            Metric::PathStepsStarted => Some(self.path_following.as_ref()?.steps_started as f64),
            Metric::TreeTrackingError => {
                let (from, to) = window(check);
                self.tree_avoidance.as_ref()?.tracking_error(
                    check.axis?,
                    check.statistic?,
                    from,
                    to,
                )
            }
            Metric::TreeTruthError => {
                let (from, to) = window(check);
                self.tree_avoidance
                    .as_ref()?
                    .truth_error(check.axis?, check.statistic?, from, to)
            }
            Metric::TreeSpeedMax => {
                let (from, to) = window(check);
                self.tree_avoidance.as_ref()?.speed_max(from, to)
            }
            Metric::TreeThrustStepMax => {
                let (from, to) = window(check);
                self.tree_avoidance.as_ref()?.thrust_step_max(from, to)
            }
            Metric::TreeTorqueStepMax => {
                let (from, to) = window(check);
                self.tree_avoidance.as_ref()?.torque_step_max(from, to)
            }
            Metric::TreeRepulsions => Some(self.tree_avoidance.as_ref()?.repulsions() as f64),
            Metric::TreeLapDelayMean => self.tree_avoidance.as_ref()?.lap_delay_mean(),
            Metric::TreeLapDelayMax => self.tree_avoidance.as_ref()?.lap_delay_max(),
            Metric::TreeGoalDistance => self.tree_avoidance.as_ref()?.goal_distance(),
            Metric::TreeClearanceMin => {
                let (from, to) = window(check);
                self.tree_avoidance.as_ref()?.clearance_min(from, to)
            }
        }
    }

    /// The mission server's events of one kind, in order.
    fn mission_events(&self, kind: &'static str) -> impl Iterator<Item = &Value> {
        self.mission_log
            .as_ref()
            .and_then(|log| log["events"].as_array())
            .into_iter()
            .flatten()
            .filter(move |event| event["event"] == kind)
    }
}

/// A check's time window (s of sim time).
fn window(check: &Check) -> (f64, f64) {
    (
        check.from_s.unwrap_or(0.0),
        check.to_s.unwrap_or(f64::INFINITY),
    )
}

/// A statistic of `values` (sorted in place); `None` for no value.
pub(crate) fn statistic(statistic: Statistic, values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    let (min, max) = (values[0], values[n - 1]);
    Some(match statistic {
        Statistic::Max => max,
        Statistic::Min => min,
        Statistic::P2p => max - min,
        Statistic::Mean => values.iter().sum::<f64>() / n as f64,
        Statistic::Median if n % 2 == 1 => values[n / 2],
        Statistic::Median => 0.5 * (values[n / 2 - 1] + values[n / 2]),
        Statistic::Rmse => (values.iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt(),
    })
}

fn limit_text(check: &Check) -> String {
    let limit = match (check.min, check.max) {
        (Some(min), Some(max)) => format!("{min} ≤ value ≤ {max}"),
        (Some(min), None) => format!("≥ {min}"),
        (None, Some(max)) => format!("≤ {max}"),
        (None, None) => "no limit".into(),
    };
    match (check.tolerance_m, &check.tolerance_basis) {
        (Some(tolerance), Some(basis)) => {
            format!("{limit}, the rule + {tolerance} m tolerance ({basis})")
        }
        _ => limit,
    }
}

/// Evaluates every check of the scenario and gathers the run's metrics. The sim
/// time reached is the world's final state's, or, if the world wrote none (it was
/// killed), the later of its truth's last line and `clock_s`, the last tick the
/// supervisor saw.
pub fn evaluate(
    scenario: &Scenario,
    run_dir: &Path,
    wall_time_s: f64,
    clock_s: f64,
    restarts: &[(String, usize)],
) -> Result<Results, truth::TruthError> {
    let final_state = truth::read_final_state(run_dir);
    let sim_time_s = final_state
        .as_ref()
        .and_then(|s| s["sim_time_s"].as_f64())
        .unwrap_or_else(|| truth::last_time_s(run_dir).unwrap_or(0.0).max(clock_s));
    let tracks = if final_state.is_some() {
        truth::read_tracks(run_dir)?
    } else {
        Default::default()
    };
    let formation = scenario
        .formation
        .as_ref()
        .map(|f| formation::measure(f, &tracks, &formation::read_assignments(run_dir, f)));
    let path_following = scenario
        .path_following
        .as_ref()
        .map(|p| path_following::measure(p, &tracks, run_dir, sim_time_s));
    let tree_avoidance = tree_avoidance::vehicle(scenario)
        .map(|v| tree_avoidance::measure(scenario, v, &tracks, run_dir));
    let measured = Measured {
        final_state,
        sim_time_s,
        tracks,
        wall_time_s,
        restarts,
        scenario,
        mission_log: std::fs::read_to_string(run_dir.join("mission").join("events.json"))
            .ok()
            .and_then(|text| serde_json::from_str(&text).ok()),
        formation,
        path_following,
        tree_avoidance,
    };
    let checks = scenario
        .checks
        .iter()
        .map(|check| {
            let value = measured.value(check);
            let passed = value.is_some_and(|v| {
                check.min.is_none_or(|min| v >= min) && check.max.is_none_or(|max| v <= max)
            });
            CheckResult {
                name: check.name.clone(),
                passed,
                value,
                limit: limit_text(check),
                paper: check.paper,
                compared: None,
            }
        })
        .collect();
    let mut metrics = measured
        .final_state
        .as_ref()
        .and_then(|s| s["metrics"].as_object().cloned())
        .unwrap_or_default();
    for (name, count) in restarts {
        metrics.insert(format!("restarts.{name}"), json!(count));
    }
    for (name, track) in &measured.tracks {
        let heights = track.iter().map(|s| s.position[2]);
        if let (Some(low), Some(high)) =
            (heights.clone().reduce(f64::min), heights.reduce(f64::max))
        {
            metrics.insert(format!("altitude_min_m.{name}"), json!(low));
            metrics.insert(format!("altitude_max_m.{name}"), json!(high));
        }
    }
    let everyone = Check {
        name: String::new(),
        metric: Metric::OutOfBounds,
        vehicle: None,
        process: None,
        from_s: None,
        to_s: None,
        max: None,
        min: None,
        axis: None,
        statistic: None,
        component: None,
        paper: None,
        tolerance_m: None,
        tolerance_basis: None,
        compare: None,
    };
    for metric in [Metric::OutOfBounds, Metric::OutOfBoundsMax] {
        let check = Check {
            metric,
            ..everyone.clone()
        };
        if let Some(value) = measured.value(&check) {
            metrics.insert(metric.as_str().to_owned(), json!(value));
        }
    }
    Ok(Results {
        sim_time_s: measured.sim_time_s,
        checks,
        metrics,
        formation: measured.formation,
        path_following: measured.path_following,
        tree_avoidance: measured.tree_avoidance,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_of_an_error_signal() {
        let values = [0.3, -0.1, 0.2, -0.4];
        let of = |s| statistic(s, &mut values.clone()).unwrap();
        assert_eq!(of(Statistic::Max), 0.3);
        assert_eq!(of(Statistic::Min), -0.4);
        assert!((of(Statistic::P2p) - 0.7).abs() < 1e-12);
        assert!((of(Statistic::Mean) - 0.0).abs() < 1e-12);
        assert!((of(Statistic::Median) - 0.05).abs() < 1e-12);
        assert!((of(Statistic::Rmse) - (0.3f64 / 4.0 * 1.0).sqrt()).abs() < 1e-12);
        assert_eq!(statistic(Statistic::Max, &mut []), None);
    }
}

#[cfg(test)]
mod truth_metrics {
    use super::*;

    const SCENE: &str = r#"name = "t"
duration_s = 3.0
[world]
tick_hz = 100
bounds = { min = [-1.0, -1.0, 0.0], max = [1.0, 1.0, 2.0] }
[[vehicles]]
name = "a"
model = "qdrone"
initial = { position = [0.0, 0.0, 0.0] }
[[vehicles]]
name = "b"
model = "qdrone"
initial = { position = [0.5, 0.0, 0.0] }
"#;

    fn sample(t_s: f64, position: [f64; 3]) -> truth::Sample {
        truth::Sample {
            t_s,
            position,
            yaw: 0.0,
        }
    }

    fn check(metric: Metric, vehicle: Option<&str>, from_s: Option<f64>) -> Check {
        Check {
            name: "c".into(),
            metric,
            vehicle: vehicle.map(str::to_owned),
            process: None,
            from_s,
            to_s: None,
            max: None,
            min: None,
            axis: None,
            statistic: None,
            component: None,
            paper: None,
            tolerance_m: None,
            tolerance_basis: None,
            compare: None,
        }
    }

    #[test]
    fn altitude_and_bounds_metrics_come_from_the_ground_truth() {
        let scenario = Scenario::from_str(SCENE, "t.toml").unwrap();
        // `a` climbs to 1.5 m; `b` flies 0.3 m past x = 1 for three ticks.
        let tracks = [
            (
                "a".to_owned(),
                vec![
                    sample(0.0, [0.0; 3]),
                    sample(0.01, [0.0, 0.0, 1.5]),
                    sample(0.02, [0.0, 0.0, 1.0]),
                ],
            ),
            (
                "b".to_owned(),
                vec![
                    sample(0.0, [0.5, 0.0, 1.0]),
                    sample(0.01, [1.1, 0.0, 1.0]),
                    sample(0.02, [1.3, 0.0, 1.0]),
                    sample(0.03, [1.2, 0.0, 1.0]),
                    sample(0.04, [0.9, 0.0, 1.0]),
                ],
            ),
        ]
        .into_iter()
        .collect();
        let measured = Measured {
            sim_time_s: 0.04,
            final_state: None,
            tracks,
            wall_time_s: 1.0,
            restarts: &[],
            scenario: &scenario,
            mission_log: None,
            formation: None,
            path_following: None,
            tree_avoidance: None,
        };
        let value = |metric, vehicle, from| measured.value(&check(metric, vehicle, from));
        assert_eq!(value(Metric::AltitudeMax, Some("a"), None), Some(1.5));
        assert_eq!(value(Metric::AltitudeMin, Some("a"), Some(0.01)), Some(1.0));
        let outside = value(Metric::OutOfBounds, None, None).unwrap();
        assert!((outside - 0.03).abs() < 1e-12, "{outside}");
        assert_eq!(value(Metric::OutOfBounds, Some("a"), None), Some(0.0));
        let excursion = value(Metric::OutOfBoundsMax, Some("b"), None).unwrap();
        assert!((excursion - 0.3).abs() < 1e-12, "{excursion}");
        assert_eq!(value(Metric::MissionFinish, None, None), None);
        let flown = Measured {
            mission_log: Some(json!({ "events": [
                { "event": "takeoff_complete", "t_s": 2.0 },
                { "event": "stalled", "t_s": 17.0 },
                { "event": "skipped", "t_s": 17.0, "to": null },
                { "event": "landed", "t_s": 24.5 },
            ]})),
            ..measured
        };
        assert_eq!(
            flown.value(&check(Metric::MissionFinish, None, None)),
            Some(24.5)
        );
        assert_eq!(
            flown.value(&check(Metric::MissionStalls, None, None)),
            Some(1.0)
        );
        assert_eq!(
            flown.value(&check(Metric::MissionSkips, None, None)),
            Some(1.0)
        );
    }

    #[test]
    fn the_hold_error_measures_each_waypoint_from_its_reach_to_the_next_release() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/leader-follower.toml");
        let scenario = Scenario::from_path(&path).unwrap_or_else(|e| panic!("{e}"));
        // Waypoint 0 is (0.6, 0.3, 1.0): held 0.03 m off from 5 s to 7 s (its
        // release of waypoint 1), then flying away, which is not a hold.
        let track = vec![
            sample(4.9, [0.0, 0.0, 1.0]),
            sample(5.0, [0.63, 0.3, 1.0]),
            sample(6.0, [0.6, 0.27, 1.0]),
            sample(7.0, [0.9, 0.3, 1.0]),
        ];
        let measured = Measured {
            sim_time_s: 8.0,
            final_state: None,
            tracks: [("qdrone".to_owned(), track)].into_iter().collect(),
            wall_time_s: 1.0,
            restarts: &[],
            scenario: &scenario,
            mission_log: Some(json!({ "events": [
                { "event": "waypoint_released", "index": 0, "t_s": 3.0 },
                { "event": "waypoint_reached", "index": 0, "t_s": 5.0 },
                { "event": "waypoint_released", "index": 1, "t_s": 7.0 },
            ]})),
            formation: None,
            path_following: None,
            tree_avoidance: None,
        };
        let hold = measured
            .value(&check(Metric::MissionHoldErrorRms, None, None))
            .unwrap();
        assert!((hold - 0.03).abs() < 1e-12, "{hold}");
    }
}

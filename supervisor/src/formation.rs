//! The formation metrics of quadral-fuzzy-formation §IV (Fig. 15): every pair's
//! distance on position samples every `sample_period_s`, against the formation's
//! value for that pair, outside manoeuvres.
//!
//! The formation's value of a pair is the distance between the places the leader
//! assigned (`formation/leader.csv`: the leader's position and each worker's
//! desired position, per reference); deviations rotate the formation rigidly, so
//! that value changes only with the shape (cruiser or safe). A sample is inside a
//! manoeuvre, and not held to the value, while the formation's deviation angles
//! change (a held deviation is a rigid formation and is held to it), while a
//! worker detours around another (`formation/WORKER.csv`), and for `settle_s`
//! after either; a change of shape lasts, besides, as long as the worker whose
//! place moved farthest needs to get there at a worker's top speed. The report
//! says how many samples that left out.
//! The samples end when the leader reaches the goal: the traverse is over, and
//! what the fleet does hovering there is not the formation flight of Fig. 15.

use std::collections::BTreeMap;
use std::path::Path;

use scenario::Formation;
use serde_json::{Value, json};

use crate::truth::Sample;

/// A change of the deviation angles between two references above this is a
/// turn of the formation (degrees).
const TURNING_DEG: f64 = 0.01;

/// One reference of the leader: the formation it assigned at `t_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    pub t_s: f64,
    pub mode: String,
    /// δyaw, δpitch applied (degrees).
    pub deviation_deg: [f64; 2],
    /// The leader's controller had reached the goal.
    pub arrived: bool,
    /// Leader first, then the workers in `[formation].workers` order.
    pub places: Vec<[f64; 3]>,
}

/// Sim-time interval during which a worker detoured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detour {
    pub from_s: f64,
    pub to_s: f64,
}

/// The formation logs of a run.
#[derive(Debug, Clone, Default)]
pub struct Logs {
    pub assignments: Vec<Assignment>,
    pub detours: Vec<Detour>,
}

/// What the run measured of the formation.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    pub pairs: Vec<Pair>,
    pub mode_switches: usize,
    pub goal_error_m: Option<f64>,
    pub separation_min_m: Option<f64>,
    pub samples: usize,
    pub excluded_samples: usize,
    /// When the leader reached the goal, ending the samples (s).
    pub arrived_s: Option<f64>,
    /// Every sample: its time, the worst pair error, and whether it was held to
    /// the formation's value (outside manoeuvres).
    pub timeline: Vec<TimelineSample>,
}

/// One position sample of [`Report::timeline`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimelineSample {
    pub t_s: f64,
    /// Largest |distance − formation value| over the pairs (m); `None` before
    /// the leader's first assignment.
    pub worst_error_m: Option<f64>,
    pub held: bool,
}

/// One pair of drones.
#[derive(Debug, Clone, PartialEq)]
pub struct Pair {
    pub a: String,
    pub b: String,
    /// Distances over every sample (m), sorted.
    pub distances: Vec<f64>,
    /// |distance − formation value| over the samples outside manoeuvres (m), sorted.
    pub errors: Vec<f64>,
}

impl Pair {
    pub fn error_max(&self) -> Option<f64> {
        self.errors.last().copied()
    }
}

impl Report {
    /// `max` of the pairs' errors, of those that include `vehicle` if given.
    pub fn distance_error_max(&self, vehicle: Option<&str>) -> Option<f64> {
        self.pairs
            .iter()
            .filter(|p| vehicle.is_none_or(|v| p.a == v || p.b == v))
            .filter_map(Pair::error_max)
            .reduce(f64::max)
    }

    /// The summary's `formation` object: the box-plot figures per pair.
    pub fn to_json(&self) -> Value {
        let pairs: Vec<Value> = self
            .pairs
            .iter()
            .map(|p| {
                json!({
                    "pair": [p.a, p.b],
                    "distance_m": five_numbers(&p.distances),
                    "error_m": five_numbers(&p.errors),
                })
            })
            .collect();
        json!({
            "samples": self.samples,
            "excluded_samples": self.excluded_samples,
            "arrived_s": self.arrived_s,
            "mode_switches": self.mode_switches,
            "goal_error_m": self.goal_error_m,
            "separation_min_m": self.separation_min_m,
            "pairs": pairs,
        })
    }
}

/// min, quartiles, max of sorted values (Fig. 15's boxes); null when empty.
fn five_numbers(sorted: &[f64]) -> Value {
    if sorted.is_empty() {
        return Value::Null;
    }
    let quantile = |q: f64| {
        let position = q * (sorted.len() - 1) as f64;
        let (low, high) = (position.floor() as usize, position.ceil() as usize);
        sorted[low] + (sorted[high] - sorted[low]) * (position - low as f64)
    };
    json!({
        "min": sorted[0],
        "q1": quantile(0.25),
        "median": quantile(0.5),
        "q3": quantile(0.75),
        "max": sorted[sorted.len() - 1],
    })
}

/// Reads `RUN_DIR/formation/`: the leader's assignments and the workers' detours.
/// Missing files give empty logs (the metrics then have no value).
pub fn read_logs(run_dir: &Path, formation: &Formation) -> Logs {
    let dir = run_dir.join("formation");
    let mut logs = Logs::default();
    if let Ok(text) = std::fs::read_to_string(dir.join("leader.csv")) {
        logs.assignments = parse_assignments(&text, formation);
    }
    for worker in &formation.workers {
        if let Ok(text) = std::fs::read_to_string(dir.join(format!("{worker}.csv"))) {
            logs.detours.extend(parse_detours(&text));
        }
    }
    logs
}

/// Columns by name of a CSV header.
fn columns(header: &str) -> BTreeMap<&str, usize> {
    header.split(',').enumerate().map(|(i, h)| (h, i)).collect()
}

/// `t_s,mode,yaw_deviation_deg,pitch_deviation_deg,…,MEMBER_x,MEMBER_y,MEMBER_z…`;
/// lines that do not parse (a torn last line) are skipped.
fn parse_assignments(text: &str, formation: &Formation) -> Vec<Assignment> {
    let mut lines = text.lines();
    let columns = columns(lines.next().unwrap_or_default());
    let Some(&t) = columns.get("t_s") else {
        return Vec::new();
    };
    let (Some(&mode), Some(&yaw), Some(&pitch)) = (
        columns.get("mode"),
        columns.get("yaw_deviation_deg"),
        columns.get("pitch_deviation_deg"),
    ) else {
        return Vec::new();
    };
    let members: Option<Vec<[usize; 3]>> = formation
        .members()
        .map(|m| {
            Some([
                *columns.get(format!("{m}_x").as_str())?,
                *columns.get(format!("{m}_y").as_str())?,
                *columns.get(format!("{m}_z").as_str())?,
            ])
        })
        .collect();
    let Some(members) = members else {
        return Vec::new();
    };
    let leader_mode = columns.get("leader_mode").copied();
    lines
        .filter_map(|line| {
            let fields: Vec<&str> = line.split(',').collect();
            let number = |i: usize| fields.get(i)?.parse::<f64>().ok();
            Some(Assignment {
                t_s: number(t)?,
                mode: (*fields.get(mode)?).to_owned(),
                deviation_deg: [number(yaw)?, number(pitch)?],
                arrived: leader_mode.is_some_and(|i| fields.get(i) == Some(&"GoalReached")),
                places: members
                    .iter()
                    .map(|&[x, y, z]| Some([number(x)?, number(y)?, number(z)?]))
                    .collect::<Option<_>>()?,
            })
        })
        .collect()
}

/// `t_s,detouring,…` rows at each change; an unfinished detour lasts to the end.
fn parse_detours(text: &str) -> Vec<Detour> {
    let mut lines = text.lines();
    let columns = columns(lines.next().unwrap_or_default());
    let (Some(&t), Some(&state)) = (columns.get("t_s"), columns.get("detouring")) else {
        return Vec::new();
    };
    let mut detours = Vec::new();
    let mut started: Option<f64> = None;
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        let (Some(t_s), Some(on)) = (
            fields.get(t).and_then(|f| f.parse::<f64>().ok()),
            fields.get(state),
        ) else {
            continue;
        };
        match (*on == "1", started) {
            (true, None) => started = Some(t_s),
            (false, Some(from_s)) => {
                detours.push(Detour { from_s, to_s: t_s });
                started = None;
            }
            _ => {}
        }
    }
    if let Some(from_s) = started {
        detours.push(Detour {
            from_s,
            to_s: f64::INFINITY,
        });
    }
    detours
}

/// The formation metrics from the world's tracks and the formation logs.
pub fn measure(
    formation: &Formation,
    tracks: &BTreeMap<String, Vec<Sample>>,
    logs: &Logs,
) -> Report {
    let members: Vec<&str> = formation.members().collect();
    let member_tracks: Option<Vec<&Vec<Sample>>> = members.iter().map(|m| tracks.get(*m)).collect();
    let mode_switches = logs
        .assignments
        .windows(2)
        .filter(|w| w[0].mode != w[1].mode)
        .count();
    let goal_error_m = tracks
        .get(&formation.leader)
        .and_then(|t| t.last())
        .map(|s| distance(&s.position, &formation.goal));
    let mut pairs: Vec<Pair> = (0..members.len())
        .flat_map(|i| (i + 1..members.len()).map(move |j| (i, j)))
        .map(|(i, j)| Pair {
            a: members[i].to_owned(),
            b: members[j].to_owned(),
            distances: Vec::new(),
            errors: Vec::new(),
        })
        .collect();
    let arrived_s = logs.assignments.iter().find(|a| a.arrived).map(|a| a.t_s);
    let (mut samples, mut excluded_samples) = (0, 0);
    let mut timeline = Vec::new();
    let mut separation_min_m: Option<f64> = None;
    let top_speed_mps = worker_top_speed_mps();
    // Manoeuvre windows: turning or switched assignments and detours, each
    // extended by the settling time.
    let mut manoeuvres: Vec<(f64, f64)> = logs
        .detours
        .iter()
        .map(|d| (d.from_s, d.to_s + formation.settle_s))
        .collect();
    for (k, assignment) in logs.assignments.iter().enumerate() {
        let previous = k.checked_sub(1).map(|p| &logs.assignments[p]);
        let switched = previous.is_some_and(|p| p.mode != assignment.mode);
        let turning = previous.is_some_and(|p| {
            let [yaw, pitch] = assignment.deviation_deg;
            (yaw - p.deviation_deg[0]).abs() + (pitch - p.deviation_deg[1]).abs() > TURNING_DEG
        });
        // The change happened between the previous reference and this one.
        if let Some(previous) = previous.filter(|_| turning || switched) {
            let regroup_s = if switched {
                places_moved_m(previous, assignment) / top_speed_mps
            } else {
                0.0
            };
            manoeuvres.push((
                previous.t_s,
                assignment.t_s + regroup_s + formation.settle_s,
            ));
        }
    }
    if let Some(member_tracks) = member_tracks {
        let mut cursors = vec![0usize; member_tracks.len()];
        let end_s = member_tracks
            .iter()
            .filter_map(|t| t.last().map(|s| s.t_s))
            .fold(arrived_s.unwrap_or(f64::INFINITY), f64::min);
        let first_assignment = logs.assignments.first().map_or(f64::INFINITY, |a| a.t_s);
        let mut assignment = 0usize;
        let mut n = 0u64;
        loop {
            let t_s = n as f64 * formation.sample_period_s;
            n += 1;
            if t_s > end_s {
                break;
            }
            let positions: Vec<[f64; 3]> = member_tracks
                .iter()
                .zip(cursors.iter_mut())
                .map(|(track, cursor)| {
                    while *cursor + 1 < track.len() && track[*cursor + 1].t_s <= t_s + 1e-9 {
                        *cursor += 1;
                    }
                    track[*cursor].position
                })
                .collect();
            while assignment + 1 < logs.assignments.len()
                && logs.assignments[assignment + 1].t_s <= t_s
            {
                assignment += 1;
            }
            samples += 1;
            let held = t_s >= first_assignment
                && !manoeuvres
                    .iter()
                    .any(|&(from, to)| (from..=to).contains(&t_s));
            if !held {
                excluded_samples += 1;
            }
            let places = logs
                .assignments
                .get(assignment)
                .filter(|_| t_s >= first_assignment)
                .map(|a| &a.places);
            let mut pair = 0;
            let mut worst_error_m: Option<f64> = None;
            for i in 0..positions.len() {
                for j in i + 1..positions.len() {
                    let d = distance(&positions[i], &positions[j]);
                    separation_min_m = Some(separation_min_m.map_or(d, |m| m.min(d)));
                    pairs[pair].distances.push(d);
                    if let Some(places) = places {
                        let error = (d - distance(&places[i], &places[j])).abs();
                        worst_error_m = Some(worst_error_m.map_or(error, |w| w.max(error)));
                        if held {
                            pairs[pair].errors.push(error);
                        }
                    }
                    pair += 1;
                }
            }
            timeline.push(TimelineSample {
                t_s,
                worst_error_m,
                held,
            });
        }
    }
    for pair in &mut pairs {
        pair.distances.sort_by(f64::total_cmp);
        pair.errors.sort_by(f64::total_cmp);
    }
    Report {
        pairs,
        mode_switches,
        goal_error_m,
        separation_min_m,
        samples,
        excluded_samples,
        arrived_s,
        timeline,
    }
}

/// The workers' top forward speed (m/s): §III-B's v_x at its largest δe.
fn worker_top_speed_mps() -> f64 {
    let mut forward = control::fuzzy::formation::worker_forward_speed();
    let (_, farthest) = forward.inputs()[0].range();
    let mut speed = [0.0];
    forward
        .evaluate(&[farthest], &mut speed)
        .expect("a finite input");
    speed[0]
}

/// How far the workers' places moved relative to the leader from one
/// assignment to the next, the largest (m).
fn places_moved_m(before: &Assignment, after: &Assignment) -> f64 {
    let relative = |a: &Assignment, i: usize| {
        let (place, leader) = (a.places[i], a.places[0]);
        [0, 1, 2].map(|axis| place[axis] - leader[axis])
    };
    (1..after.places.len().min(before.places.len()))
        .map(|i| distance(&relative(before, i), &relative(after, i)))
        .fold(0.0, f64::max)
}

fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q) * (p - q))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn formation() -> Formation {
        Formation {
            leader: "l".into(),
            workers: vec!["a".into(), "b".into()],
            goal: [10.0, 0.0, 1.0],
            goal_tolerance_m: 0.3,
            spacing_m: 1.0,
            arc_deg: 90.0,
            security_cube_half_m: 1.0,
            line_spacing_m: 1.0,
            reference_rate_hz: 10.0,
            sample_period_s: 0.2,
            settle_s: 1.0,
        }
    }

    /// Leader moving along x at 1 m/s; `a` 1 m behind-left, `b` 1 m
    /// behind-right, with `b` pushed out by `b_offset(t)` in y.
    fn tracks(b_offset: impl Fn(f64) -> f64) -> BTreeMap<String, Vec<Sample>> {
        let at = |t_s: f64, position: [f64; 3]| Sample {
            t_s,
            position,
            yaw: 0.0,
        };
        let ts: Vec<f64> = (0..=100).map(|k| k as f64 * 0.1).collect();
        BTreeMap::from([
            (
                "l".into(),
                ts.iter().map(|&t| at(t, [t, 0.0, 1.0])).collect(),
            ),
            (
                "a".into(),
                ts.iter().map(|&t| at(t, [t - 1.0, 1.0, 1.0])).collect(),
            ),
            (
                "b".into(),
                ts.iter()
                    .map(|&t| at(t, [t - 1.0, -1.0 - b_offset(t), 1.0]))
                    .collect(),
            ),
        ])
    }

    fn assignment(t_s: f64, mode: &str, deviation_yaw_deg: f64) -> Assignment {
        Assignment {
            t_s,
            mode: mode.into(),
            deviation_deg: [deviation_yaw_deg, 0.0],
            arrived: false,
            places: vec![
                [t_s, 0.0, 1.0],
                [t_s - 1.0, 1.0, 1.0],
                [t_s - 1.0, -1.0, 1.0],
            ],
        }
    }

    fn steady(until_s: f64) -> Vec<Assignment> {
        (0..=(until_s * 10.0) as usize)
            .map(|k| assignment(k as f64 * 0.1, "cruiser", 0.0))
            .collect()
    }

    #[test]
    fn a_held_formation_has_no_error_and_every_pair_is_reported() {
        let logs = Logs {
            assignments: steady(10.0),
            detours: Vec::new(),
        };
        let report = measure(&formation(), &tracks(|_| 0.0), &logs);
        assert_eq!(report.pairs.len(), 3);
        assert_eq!(report.samples, 51);
        assert_eq!(report.excluded_samples, 0);
        assert!(report.distance_error_max(None).unwrap() < 1e-9);
        assert!((report.separation_min_m.unwrap() - 2f64.sqrt()).abs() < 1e-9);
        assert!((report.goal_error_m.unwrap() - 0.0).abs() < 1e-9);
        let json = report.to_json();
        assert!(
            (json["pairs"][1]["distance_m"]["median"].as_f64().unwrap() - 2f64.sqrt()).abs() < 1e-9
        );
    }

    #[test]
    fn a_worker_out_of_place_is_measured_and_only_its_pairs_carry_it() {
        let logs = Logs {
            assignments: steady(10.0),
            detours: Vec::new(),
        };
        let report = measure(
            &formation(),
            &tracks(|t| if t > 5.0 { 0.3 } else { 0.0 }),
            &logs,
        );
        let b_error = report.distance_error_max(Some("b")).unwrap();
        assert!(b_error > 0.25, "{b_error}");
        assert!(
            report.distance_error_max(Some("a")).unwrap() > 0.25,
            "a–b pair"
        );
        let pair = |x: &str, y: &str| report.pairs.iter().find(|p| p.a == x && p.b == y).unwrap();
        assert!(pair("l", "a").error_max().unwrap() < 1e-9);
    }

    #[test]
    fn errors_inside_a_manoeuvre_and_its_settling_time_are_left_out() {
        // b is out of place from 4 to 6 s, while the formation turned (4–5 s)
        // and the 1 s settling time after; the deviation is held after that.
        let mut assignments = steady(10.0);
        for a in assignments.iter_mut().filter(|a| a.t_s >= 4.0) {
            a.deviation_deg[0] = 10.0 * (a.t_s - 4.0).min(1.0);
        }
        let logs = Logs {
            assignments,
            detours: Vec::new(),
        };
        let out = |t: f64| if (4.0..=5.9).contains(&t) { 0.5 } else { 0.0 };
        let report = measure(&formation(), &tracks(out), &logs);
        assert!(report.distance_error_max(None).unwrap() < 1e-9);
        assert!(report.excluded_samples >= 10 && report.excluded_samples <= 12);
        // The same error during a detour is also left out; without either, seen.
        let logs = Logs {
            assignments: steady(10.0),
            detours: vec![Detour {
                from_s: 4.0,
                to_s: 5.0,
            }],
        };
        assert!(
            measure(&formation(), &tracks(out), &logs)
                .distance_error_max(None)
                .unwrap()
                < 1e-9
        );
        let logs = Logs {
            assignments: steady(10.0),
            detours: Vec::new(),
        };
        assert!(
            measure(&formation(), &tracks(out), &logs)
                .distance_error_max(None)
                .unwrap()
                > 0.4
        );
    }

    #[test]
    fn a_held_deviation_is_a_rigid_formation_and_held_to_it() {
        // Turned to 20° at 2 s and held: from 3 s on (the 1 s settling time),
        // b out of place from 5 s on counts.
        let mut assignments = steady(10.0);
        for a in assignments.iter_mut().filter(|a| a.t_s >= 2.0) {
            a.deviation_deg[0] = 20.0;
        }
        let logs = Logs {
            assignments,
            detours: Vec::new(),
        };
        let report = measure(
            &formation(),
            &tracks(|t| if t > 5.0 { 0.5 } else { 0.0 }),
            &logs,
        );
        assert!(report.distance_error_max(None).unwrap() > 0.4);
        assert!(report.excluded_samples <= 7, "{}", report.excluded_samples);
    }

    #[test]
    fn a_change_of_shape_lasts_as_long_as_the_farthest_worker_needs() {
        // At 2 s b's place jumps 2 m further back: at the workers' top speed
        // (0.6775 m/s) about 3 s, then the 1 s settling time.
        let mut assignments = steady(10.0);
        for a in assignments.iter_mut().filter(|a| a.t_s >= 2.0) {
            a.mode = "safe".into();
            a.places[2][0] -= 2.0;
        }
        let logs = Logs {
            assignments,
            detours: Vec::new(),
        };
        // b is away from its new place from 2 s until 5 s, inside the window.
        let out = |t: f64| {
            if t > 5.0 {
                0.0
            } else {
                0.0_f64.max(t - 2.0) * 0.6
            }
        };
        let tracks = {
            let mut tracks = tracks(|_| 0.0);
            for s in tracks.get_mut("b").unwrap() {
                s.position[0] -= if s.t_s >= 2.0 {
                    2.0 - out(s.t_s).min(2.0)
                } else {
                    0.0
                };
            }
            tracks
        };
        let report = measure(&formation(), &tracks, &logs);
        assert!(report.distance_error_max(None).unwrap() < 1e-9);
        let regroup = 2.0 / worker_top_speed_mps();
        assert!((regroup - 2.0 / 0.6775).abs() < 1e-3, "{regroup}");
        let excluded = (regroup + 1.0 + 0.1) / 0.2;
        assert!(
            (report.excluded_samples as f64 - excluded).abs() <= 1.5,
            "{} vs {excluded}",
            report.excluded_samples
        );
    }

    #[test]
    fn the_samples_end_when_the_leader_reaches_the_goal() {
        let mut assignments = steady(10.0);
        for a in assignments.iter_mut().filter(|a| a.t_s >= 6.0) {
            a.arrived = true;
        }
        let logs = Logs {
            assignments,
            detours: Vec::new(),
        };
        let out = |t: f64| if t > 7.0 { 0.5 } else { 0.0 };
        let report = measure(&formation(), &tracks(out), &logs);
        assert!((report.arrived_s.unwrap() - 6.0).abs() < 1e-9);
        assert_eq!(report.samples, 31);
        assert!(report.distance_error_max(None).unwrap() < 1e-9);
    }

    #[test]
    fn mode_switches_are_counted_and_logs_parse_by_column_name() {
        let text = "t_s,mode,yaw_deviation_deg,pitch_deviation_deg,leader_mode,l_x,l_y,l_z,a_x,a_y,a_z,b_x,b_y,b_z\n\
                    0.0,cruiser,0,0,Position,0,0,1,-1,1,1,-1,-1,1\n\
                    0.1,safe,0,0,Position,0,0,1,-1,0,1,-2,0,1\n\
                    0.2,safe,5,0,Avoidance,0,0,1,-1,0,1,-2,0,1\n\
                    0.3,cruiser,0,0,GoalReached,0,0,1,-1,1,1,-1,-1,1\n\
                    0.4,cru";
        let assignments = parse_assignments(text, &formation());
        assert_eq!(assignments.len(), 4, "the torn last line is skipped");
        assert_eq!(assignments[2].deviation_deg, [5.0, 0.0]);
        assert!(assignments[3].arrived && !assignments[2].arrived);
        assert_eq!(assignments[1].places[2], [-2.0, 0.0, 1.0]);
        let logs = Logs {
            assignments,
            detours: Vec::new(),
        };
        assert_eq!(
            measure(&formation(), &tracks(|_| 0.0), &logs).mode_switches,
            2
        );
        let detours = parse_detours("t_s,detouring,neighbour\n1.0,1,a\n2.0,0,\n3.0,1,l\n");
        assert_eq!(
            detours,
            vec![
                Detour {
                    from_s: 1.0,
                    to_s: 2.0
                },
                Detour {
                    from_s: 3.0,
                    to_s: f64::INFINITY
                }
            ]
        );
    }
}

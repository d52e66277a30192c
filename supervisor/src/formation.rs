//! The formation metrics of quadral-fuzzy-formation §IV (Fig. 15), as the paper
//! measures them: every drone's position (the world's truth) every
//! `sample_period_s`, from the leader's first reference (the formation is formed:
//! the scenarios start the workers on their places) until the leader reaches the
//! goal; for every pair, |distance − the pair's nominal distance in the current
//! shape|.
//!
//! The nominal distances are those of the shapes the leader flies (§III-D.1–2,
//! Fig. 12): the cruiser arc and the safe line of `control::formation::geometry`
//! with the scenario's `[formation]` parameters. A deviation rotates the whole
//! formation about the leader (eq. 5–8), which keeps every distance, so the
//! formation's swings and tilts around obstacles are held to the same values,
//! as are the workers' self-preservation detours (§III-C).
//!
//! The only samples left out are a regroup after a switch between the cruiser
//! and the line: from the switch for as long as the worker farthest from its new
//! place needs to get there at a worker's top speed, plus `settle_s` (≤ 2 s).
//! The report lists each regroup, with its samples.
//! What the fleet does hovering at the goal is not the traverse of Fig. 15.

use std::collections::BTreeMap;
use std::path::Path;

use control::formation::geometry::{CruiserShape, LineShape, Shape};
use control::formation::maintenance::FormationMode;
use scenario::Formation;
use serde_json::{Value, json};

use crate::truth::Sample;

/// Tolerance of sim-time comparisons between the sample grid, the truth and
/// the references (s).
const TIME_EPS_S: f64 = 1e-9;

/// One reference of the leader (`formation/leader.csv`): the shape it flew and
/// the places it assigned at `t_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    pub t_s: f64,
    pub mode: FormationMode,
    /// The leader's controller had reached the goal.
    pub arrived: bool,
    /// Leader first, then the workers in `[formation].workers` order.
    pub places: Vec<[f64; 3]>,
}

/// A regroup after a change of shape, whose samples are left out.
#[derive(Debug, Clone, PartialEq)]
pub struct Regroup {
    /// The first reference in the new shape (s).
    pub switch_s: f64,
    pub to: FormationMode,
    /// The worker farthest from its new place at the switch, and how far (m).
    pub farthest_worker: String,
    pub farthest_m: f64,
    /// `switch_s` + `farthest_m` at the workers' top speed + `settle_s`.
    pub until_s: f64,
    /// Samples inside `[switch_s, until_s]`.
    pub samples: usize,
}

/// What the run measured of the formation.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Leader first, then the workers.
    pub members: Vec<String>,
    pub pairs: Vec<Pair>,
    pub mode_switches: usize,
    pub goal_error_m: Option<f64>,
    pub separation_min_m: Option<f64>,
    /// Samples from the first reference to the arrival.
    pub samples: usize,
    /// Of those, inside a regroup (the union of [`Report::regroups`]).
    pub left_out_samples: usize,
    pub regroups: Vec<Regroup>,
    pub first_formed_s: Option<f64>,
    /// When the leader reached the goal, ending the samples (s).
    pub arrived_s: Option<f64>,
    pub timeline: Vec<TimelineSample>,
}

/// One position sample of [`Report::timeline`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimelineSample {
    pub t_s: f64,
    /// Largest |distance − nominal| over the pairs (m).
    pub worst_error_m: f64,
    /// Outside every regroup: its errors count.
    pub counted: bool,
}

/// One pair of drones, indices into [`Report::members`].
#[derive(Debug, Clone, PartialEq)]
pub struct Pair {
    pub a: usize,
    pub b: usize,
    /// Distances over every sample (m), sorted.
    pub distances: Vec<f64>,
    /// |distance − nominal| over the counted samples (m), sorted.
    pub errors: Vec<f64>,
}

impl Report {
    fn pairs_of<'a>(&'a self, member: Option<&'a str>) -> impl Iterator<Item = &'a Pair> + 'a {
        self.pairs.iter().filter(move |p| {
            member.is_none_or(|m| self.members[p.a] == m || self.members[p.b] == m)
        })
    }

    /// Largest counted error of the pairs, of those `vehicle` is in if given.
    pub fn distance_error_max(&self, vehicle: Option<&str>) -> Option<f64> {
        self.pairs_of(vehicle)
            .filter_map(|p| p.errors.last().copied())
            .reduce(f64::max)
    }

    /// Fig. 15's box of a reference drone: its counted errors to every other
    /// drone, sorted.
    pub fn reference_errors(&self, member: &str) -> Vec<f64> {
        let mut errors: Vec<f64> = self
            .pairs_of(Some(member))
            .flat_map(|p| p.errors.iter().copied())
            .collect();
        errors.sort_by(f64::total_cmp);
        errors
    }

    /// The summary's `formation` object.
    pub fn to_json(&self) -> Value {
        let pairs: Vec<Value> = self
            .pairs
            .iter()
            .map(|p| {
                json!({
                    "pair": [self.members[p.a], self.members[p.b]],
                    "distance_m": five_numbers(&p.distances),
                    "error_m": five_numbers(&p.errors),
                })
            })
            .collect();
        let by_reference: Vec<Value> = self
            .members
            .iter()
            .map(|m| json!({ "drone": m, "error_m": five_numbers(&self.reference_errors(m)) }))
            .collect();
        let left_out: Vec<Value> = self
            .regroups
            .iter()
            .map(|r| {
                json!({
                    "reason": format!("regroup into the {} formation", mode_name(r.to)),
                    "from_s": r.switch_s,
                    "until_s": r.until_s,
                    "farthest_worker": r.farthest_worker,
                    "farthest_m": r.farthest_m,
                    "samples": r.samples,
                })
            })
            .collect();
        json!({
            "samples": self.samples,
            "counted_samples": self.samples - self.left_out_samples,
            "left_out_samples": self.left_out_samples,
            "left_out": left_out,
            "first_formed_s": self.first_formed_s,
            "arrived_s": self.arrived_s,
            "mode_switches": self.mode_switches,
            "goal_error_m": self.goal_error_m,
            "separation_min_m": self.separation_min_m,
            "by_reference": by_reference,
            "pairs": pairs,
        })
    }
}

/// The five numbers of Fig. 15's boxes of sorted values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiveNumbers {
    pub min: f64,
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    pub max: f64,
}

impl FiveNumbers {
    /// Linear-interpolated quartiles of sorted values; `None` when empty.
    pub fn of(sorted: &[f64]) -> Option<Self> {
        let (&min, &max) = (sorted.first()?, sorted.last()?);
        let quantile = |q: f64| {
            let position = q * (sorted.len() - 1) as f64;
            let (low, high) = (position.floor() as usize, position.ceil() as usize);
            sorted[low] + (sorted[high] - sorted[low]) * (position - low as f64)
        };
        Some(Self {
            min,
            q1: quantile(0.25),
            median: quantile(0.5),
            q3: quantile(0.75),
            max,
        })
    }
}

/// min, quartiles, max and count of sorted values; null when empty.
fn five_numbers(sorted: &[f64]) -> Value {
    FiveNumbers::of(sorted).map_or(Value::Null, |f| {
        json!({
            "min": f.min,
            "q1": f.q1,
            "median": f.median,
            "q3": f.q3,
            "max": f.max,
            "count": sorted.len(),
        })
    })
}

fn mode_name(mode: FormationMode) -> &'static str {
    match mode {
        FormationMode::Cruiser => "cruiser",
        FormationMode::Safe => "safe",
    }
}

/// Reads `RUN_DIR/formation/leader.csv`, the leader's references; a missing
/// file gives none (the metrics then have no value).
pub fn read_assignments(run_dir: &Path, formation: &Formation) -> Vec<Assignment> {
    std::fs::read_to_string(run_dir.join("formation").join("leader.csv"))
        .map(|text| parse_assignments(&text, formation))
        .unwrap_or_default()
}

/// Columns by name of a CSV header.
fn columns(header: &str) -> BTreeMap<&str, usize> {
    header.split(',').enumerate().map(|(i, h)| (h, i)).collect()
}

/// `t_s,mode,…,leader_mode,MEMBER_x,MEMBER_y,MEMBER_z…`; lines that do not
/// parse (a torn last line) are skipped.
fn parse_assignments(text: &str, formation: &Formation) -> Vec<Assignment> {
    let mut lines = text.lines();
    let columns = columns(lines.next().unwrap_or_default());
    let (Some(&t), Some(&mode)) = (columns.get("t_s"), columns.get("mode")) else {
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
                mode: match *fields.get(mode)? {
                    "cruiser" => FormationMode::Cruiser,
                    "safe" => FormationMode::Safe,
                    _ => return None,
                },
                arrived: leader_mode.is_some_and(|i| fields.get(i) == Some(&"GoalReached")),
                places: members
                    .iter()
                    .map(|&[x, y, z]| Some([number(x)?, number(y)?, number(z)?]))
                    .collect::<Option<_>>()?,
            })
        })
        .collect()
}

/// Every pair's nominal distance in each shape, from the displacements `Vd[i]`
/// the leader flies (Fig. 12) with the scenario's parameters.
struct Nominal {
    cruiser: Vec<Vec<f64>>,
    line: Vec<Vec<f64>>,
}

impl Nominal {
    fn new(formation: &Formation) -> Self {
        let distances = |shape: Shape| {
            // The leader at the origin of its frame, then the workers.
            let mut places = vec![[0.0; 3]; formation.workers.len() + 1];
            shape.displacements(&mut places[1..]);
            places
                .iter()
                .map(|p| places.iter().map(|q| distance(p, q)).collect())
                .collect()
        };
        Self {
            cruiser: distances(Shape::Cruiser(CruiserShape {
                distance_m: formation.spacing_m,
                spread_rad: formation.arc_deg.to_radians(),
            })),
            line: distances(Shape::Line(LineShape {
                spacing_m: formation.line_spacing_m,
            })),
        }
    }

    fn distance(&self, mode: FormationMode, a: usize, b: usize) -> f64 {
        match mode {
            FormationMode::Cruiser => self.cruiser[a][b],
            FormationMode::Safe => self.line[a][b],
        }
    }
}

/// A track's position at `t_s`: its last sample at or before it (the first
/// before the track starts).
fn position_at(track: &[Sample], t_s: f64) -> [f64; 3] {
    let next = track.partition_point(|s| s.t_s <= t_s + TIME_EPS_S);
    track[next.saturating_sub(1)].position
}

/// The regroups after the shape switches of `assignments` (`tracks` leader
/// first, then the workers).
fn regroups(
    formation: &Formation,
    tracks: &[&Vec<Sample>],
    assignments: &[Assignment],
    top_speed_mps: f64,
) -> Vec<Regroup> {
    assignments
        .windows(2)
        .filter(|w| w[0].mode != w[1].mode)
        .filter_map(|w| {
            let switch = &w[1];
            let (worker, farthest_m) = formation
                .workers
                .iter()
                .enumerate()
                .map(|(i, name)| {
                    let at = position_at(tracks[i + 1], switch.t_s);
                    (name, distance(&at, &switch.places[i + 1]))
                })
                .max_by(|a, b| a.1.total_cmp(&b.1))?;
            Some(Regroup {
                switch_s: switch.t_s,
                to: switch.mode,
                farthest_worker: worker.clone(),
                farthest_m,
                until_s: switch.t_s + farthest_m / top_speed_mps + formation.settle_s,
                samples: 0,
            })
        })
        .collect()
}

/// The formation metrics from the world's tracks and the leader's references.
pub fn measure(
    formation: &Formation,
    tracks: &BTreeMap<String, Vec<Sample>>,
    assignments: &[Assignment],
) -> Report {
    let members: Vec<String> = formation.members().map(str::to_owned).collect();
    let mut pairs: Vec<Pair> = (0..members.len())
        .flat_map(|a| (a + 1..members.len()).map(move |b| (a, b)))
        .map(|(a, b)| Pair {
            a,
            b,
            distances: Vec::new(),
            errors: Vec::new(),
        })
        .collect();
    let mut report = Report {
        members,
        pairs: Vec::new(),
        mode_switches: assignments
            .windows(2)
            .filter(|w| w[0].mode != w[1].mode)
            .count(),
        goal_error_m: tracks
            .get(&formation.leader)
            .and_then(|t| t.last())
            .map(|s| distance(&s.position, &formation.goal)),
        separation_min_m: None,
        samples: 0,
        left_out_samples: 0,
        regroups: Vec::new(),
        first_formed_s: assignments.first().map(|a| a.t_s),
        arrived_s: assignments.iter().find(|a| a.arrived).map(|a| a.t_s),
        timeline: Vec::new(),
    };
    let member_tracks: Option<Vec<&Vec<Sample>>> = report
        .members
        .iter()
        .map(|m| tracks.get(m).filter(|t| !t.is_empty()))
        .collect();
    if let (Some(member_tracks), Some(first_s)) = (member_tracks, report.first_formed_s) {
        let nominal = Nominal::new(formation);
        report.regroups = regroups(
            formation,
            &member_tracks,
            assignments,
            worker_top_speed_mps(),
        );
        let end_s = member_tracks
            .iter()
            .filter_map(|t| t.last().map(|s| s.t_s))
            .fold(report.arrived_s.unwrap_or(f64::INFINITY), f64::min);
        let period = formation.sample_period_s;
        let mut assignment = 0;
        // The sample times are multiples of the period, from the first reference.
        let mut n = (first_s / period - TIME_EPS_S).ceil() as u64;
        loop {
            let t_s = n as f64 * period;
            n += 1;
            if t_s > end_s + TIME_EPS_S {
                break;
            }
            while assignment + 1 < assignments.len()
                && assignments[assignment + 1].t_s <= t_s + TIME_EPS_S
            {
                assignment += 1;
            }
            let mode = assignments[assignment].mode;
            let positions: Vec<[f64; 3]> =
                member_tracks.iter().map(|t| position_at(t, t_s)).collect();
            let mut counted = true;
            for regroup in &mut report.regroups {
                if (regroup.switch_s - TIME_EPS_S..=regroup.until_s + TIME_EPS_S).contains(&t_s) {
                    regroup.samples += 1;
                    counted = false;
                }
            }
            report.samples += 1;
            report.left_out_samples += usize::from(!counted);
            let mut worst_error_m: f64 = 0.0;
            for pair in &mut pairs {
                let d = distance(&positions[pair.a], &positions[pair.b]);
                report.separation_min_m = Some(report.separation_min_m.map_or(d, |m| m.min(d)));
                pair.distances.push(d);
                let error = (d - nominal.distance(mode, pair.a, pair.b)).abs();
                worst_error_m = worst_error_m.max(error);
                if counted {
                    pair.errors.push(error);
                }
            }
            report.timeline.push(TimelineSample {
                t_s,
                worst_error_m,
                counted,
            });
        }
    }
    for pair in &mut pairs {
        pair.distances.sort_by(f64::total_cmp);
        pair.errors.sort_by(f64::total_cmp);
    }
    report.pairs = pairs;
    report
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

fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q) * (p - q))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use control::formation::geometry::{Deviation, HeadingFrame, desired_positions};

    use super::*;

    /// A leader and two workers: a cruiser of 1 m radius over a 90° arc (the
    /// workers √2 m apart), a line of 1 m spacing.
    fn formation() -> Formation {
        Formation {
            leader: "l".into(),
            workers: vec!["a".into(), "b".into()],
            goal: [100.0, 0.0, 1.0],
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

    const H: f64 = std::f64::consts::FRAC_1_SQRT_2;
    /// The cruiser's displacements: `a` behind-left, `b` behind-right.
    const CRUISER: [[f64; 3]; 2] = [[-H, H, 0.0], [-H, -H, 0.0]];

    /// 10 s of tracks at 100 Hz: the leader along x at 1 m/s, each worker at
    /// `place(worker, t)` from the leader.
    fn tracks(place: impl Fn(usize, f64) -> [f64; 3]) -> BTreeMap<String, Vec<Sample>> {
        let ts: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.01).collect();
        let track = |member: usize| {
            ts.iter()
                .map(|&t| {
                    let offset = if member == 0 {
                        [0.0; 3]
                    } else {
                        place(member - 1, t)
                    };
                    Sample {
                        t_s: t,
                        position: [t + offset[0], offset[1], 1.0 + offset[2]],
                        yaw: 0.0,
                    }
                })
                .collect()
        };
        BTreeMap::from([
            ("l".into(), track(0)),
            ("a".into(), track(1)),
            ("b".into(), track(2)),
        ])
    }

    /// The leader's references every 0.1 s in `mode(t)`, the workers' places
    /// those of `place`.
    fn references(
        mode: impl Fn(f64) -> FormationMode,
        place: impl Fn(usize, f64) -> [f64; 3],
    ) -> Vec<Assignment> {
        (0..=100)
            .map(|k| {
                let t_s = k as f64 * 0.1;
                let at = |o: [f64; 3]| [t_s + o[0], o[1], 1.0 + o[2]];
                Assignment {
                    t_s,
                    mode: mode(t_s),
                    arrived: false,
                    places: vec![at([0.0; 3]), at(place(0, t_s)), at(place(1, t_s))],
                }
            })
            .collect()
    }

    fn cruiser(_: f64) -> FormationMode {
        FormationMode::Cruiser
    }

    fn in_place(worker: usize, _: f64) -> [f64; 3] {
        CRUISER[worker]
    }

    #[test]
    fn a_formation_in_place_scores_zero_and_every_pair_is_reported() {
        let report = measure(
            &formation(),
            &tracks(in_place),
            &references(cruiser, in_place),
        );
        assert_eq!(report.members, ["l", "a", "b"]);
        assert_eq!(report.pairs.len(), 3);
        assert_eq!((report.samples, report.left_out_samples), (51, 0));
        assert!(report.distance_error_max(None).unwrap() < 1e-9);
        assert!((report.separation_min_m.unwrap() - 1.0).abs() < 1e-9);
        let json = report.to_json();
        assert_eq!(json["counted_samples"], 51);
        assert_eq!(json["by_reference"][0]["drone"], "l");
        // The leader's box: its two pairs, every sample.
        assert_eq!(json["by_reference"][0]["error_m"]["count"], 102);
        assert!(
            (json["pairs"][2]["distance_m"]["median"].as_f64().unwrap() - 2f64.sqrt()).abs() < 1e-9
        );
    }

    #[test]
    fn a_rotation_of_the_whole_formation_about_the_leader_scores_zero() {
        // The formation swings 60° about the leader and 30° up, and back
        // (eq. 5–8), workers on their rotated places: distances are kept.
        let rotated = |worker: usize, t: f64| {
            let yaw = 60f64.to_radians() * (std::f64::consts::PI * t / 10.0).sin();
            let pitch = 30f64.to_radians() * (std::f64::consts::PI * t / 5.0).sin();
            let deviation = Deviation {
                roll_rad: 0.0,
                pitch_rad: pitch,
                yaw_rad: yaw,
            };
            let mut places = [[0.0; 3]; 2];
            desired_positions(&HeadingFrame::default(), &deviation, &CRUISER, &mut places);
            places[worker]
        };
        let report = measure(
            &formation(),
            &tracks(rotated),
            &references(cruiser, rotated),
        );
        assert!(report.distance_error_max(None).unwrap() < 1e-9);
        assert_eq!(report.left_out_samples, 0);
    }

    #[test]
    fn a_worker_off_its_place_is_measured_on_its_pairs_only() {
        // b 0.3 m farther from the leader than its place for 1 s, 3.9 to 4.9 s.
        let off = |worker: usize, t: f64| {
            let scale = if worker == 1 && (3.9..4.9).contains(&t) {
                1.3
            } else {
                1.0
            };
            CRUISER[worker].map(|c| c * scale)
        };
        let report = measure(&formation(), &tracks(off), &references(cruiser, in_place));
        let leader_b = report.pairs.iter().find(|p| (p.a, p.b) == (0, 2)).unwrap();
        assert!((leader_b.errors.last().unwrap() - 0.3).abs() < 1e-9);
        // 4.0, 4.2, …, 4.8 s.
        assert_eq!(leader_b.errors.iter().filter(|e| **e > 0.29).count(), 5);
        assert!((report.distance_error_max(None).unwrap() - 0.3).abs() < 1e-9);
        assert!((report.distance_error_max(Some("a")).unwrap() - 0.3).abs() > 0.01);
        let leader_a = report.pairs.iter().find(|p| (p.a, p.b) == (0, 1)).unwrap();
        assert!(leader_a.errors.last().unwrap() < &1e-9);
        assert_eq!(report.reference_errors("a").len(), 2 * 51);
    }

    #[test]
    fn a_regroup_after_a_change_of_shape_is_left_out_and_counted() {
        // At 2 s the leader switches to the line (a 1 m, b 2 m behind it): b is
        // 1.47 m from its new place, at the workers' top speed (0.6775 m/s)
        // 2.17 s, plus the 1 s settling time.
        let safe = |t: f64| {
            if t >= 2.0 {
                FormationMode::Safe
            } else {
                FormationMode::Cruiser
            }
        };
        let line = |worker: usize, t: f64| {
            if t >= 2.0 {
                [-(worker as f64) - 1.0, 0.0, 0.0]
            } else {
                CRUISER[worker]
            }
        };
        // The workers get there only after 4 s, then hold the line.
        let late = |worker: usize, t: f64| line(worker, if t < 4.0 { 0.0 } else { t });
        let report = measure(&formation(), &tracks(late), &references(safe, line));
        assert_eq!(report.mode_switches, 1);
        let [regroup] = report.regroups.as_slice() else {
            panic!("{:?}", report.regroups);
        };
        let farthest = (CRUISER[1][0] + 2.0).hypot(CRUISER[1][1]);
        assert_eq!(regroup.farthest_worker, "b");
        assert!((regroup.farthest_m - farthest).abs() < 1e-9);
        let until = 2.0 + farthest / worker_top_speed_mps() + 1.0;
        assert!((regroup.until_s - until).abs() < 1e-9);
        // Samples 2.0 … 5.0 s (until ≈ 5.17 s) left out, every one counted once.
        assert_eq!(regroup.samples, 16);
        assert_eq!(report.left_out_samples, 16);
        assert_eq!(report.samples, 51);
        let left_out: Vec<f64> = report
            .timeline
            .iter()
            .filter(|s| !s.counted)
            .map(|s| s.t_s)
            .collect();
        assert!((left_out[0] - 2.0).abs() < 1e-9 && (left_out[15] - 5.0).abs() < 1e-9);
        // Inside, the workers were out of the line; outside, held to it: zero.
        assert!(
            report
                .timeline
                .iter()
                .any(|s| !s.counted && s.worst_error_m > 0.5)
        );
        assert!(report.distance_error_max(None).unwrap() < 1e-9);
        assert_eq!(report.to_json()["left_out"][0]["samples"], 16);
        // A worker still out of the line after the window is measured.
        let later = |worker: usize, t: f64| line(worker, if t < 6.0 { 0.0 } else { t });
        let report = measure(&formation(), &tracks(later), &references(safe, line));
        assert!(report.distance_error_max(None).unwrap() > 0.5);
        assert_eq!(report.left_out_samples, 16);
    }

    #[test]
    fn the_samples_run_from_the_first_reference_to_the_arrival() {
        let mut references = references(cruiser, in_place);
        references.retain(|a| a.t_s >= 0.95);
        for a in references.iter_mut().filter(|a| a.t_s >= 6.0) {
            a.arrived = true;
        }
        let off = |worker: usize, t: f64| {
            CRUISER[worker].map(|c| {
                if !(0.9..=7.0).contains(&t) {
                    2.0 * c
                } else {
                    c
                }
            })
        };
        let report = measure(&formation(), &tracks(off), &references);
        assert_eq!(report.first_formed_s, Some(1.0));
        assert!((report.arrived_s.unwrap() - 6.0).abs() < 1e-9);
        // 1.0, 1.2, …, 6.0 s.
        assert_eq!(report.samples, 26);
        assert!(report.distance_error_max(None).unwrap() < 1e-9);
    }

    #[test]
    fn references_parse_by_column_name() {
        let text = "t_s,mode,yaw_deviation_deg,pitch_deviation_deg,leader_mode,l_x,l_y,l_z,a_x,a_y,a_z,b_x,b_y,b_z\n\
                    0.0,cruiser,0,0,Position,0,0,1,-1,1,1,-1,-1,1\n\
                    0.1,safe,0,0,Position,0,0,1,-1,0,1,-2,0,1\n\
                    0.2,turning,0,0,Position,0,0,1,-1,0,1,-2,0,1\n\
                    0.3,cruiser,0,0,GoalReached,0,0,1,-1,1,1,-1,-1,1\n\
                    0.4,cru";
        let assignments = parse_assignments(text, &formation());
        assert_eq!(assignments.len(), 3, "an unknown mode, a torn line");
        assert_eq!(assignments[1].mode, FormationMode::Safe);
        assert!(assignments[2].arrived && !assignments[1].arrived);
        assert_eq!(assignments[1].places[2], [-2.0, 0.0, 1.0]);
    }

    #[test]
    fn five_numbers_interpolate_the_quartiles() {
        let f = FiveNumbers::of(&[0.0, 1.0, 2.0, 3.0, 4.0, 5.0]).unwrap();
        assert_eq!(
            (f.min, f.q1, f.median, f.q3, f.max),
            (0.0, 1.25, 2.5, 3.75, 5.0)
        );
        assert_eq!(FiveNumbers::of(&[]), None);
    }
}

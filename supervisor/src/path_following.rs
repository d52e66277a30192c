//! The metrics of a `[path_following]` run (ugv-uav-path-following-landing §V):
//!
//! * the path deviation ñ on the world's ground truth: the distance of the
//!   ground robot's control point from the path (from its nearest branch,
//!   `PathTracker::distance`);
//! * the formation errors q̃ as the ground station computed them each control
//!   period (`path-following/station.csv`, the paper's Figs. 7, 11, 15), without
//!   the periods with the drone landed;
//! * each touchdown of the drone on the ground robot (`world/contacts.csv`): the
//!   horizontal offset of the two centres, the vertical speed, and α̃ in the
//!   station's last control period before the contact (the landing line of
//!   Figs. 7, 11, 15);
//! * the intervals the drone rode the ground robot.

use std::path::Path;

use control::path_following::path::{FigureEight, PathTracker};
use control::path_following::pioneer::{CONTROL_POINT_M, control_point};
use nalgebra::{Vector2, Vector3};
use scenario::{FormationComponent, PathFollowing, Statistic};
use serde_json::{Value, json};

use crate::truth::{self, Sample};

/// One control period of the ground station.
#[derive(Debug, Clone, PartialEq)]
pub struct StationRow {
    pub t_s: f64,
    pub phase: String,
    /// q̃ = q_d − q (α̃ wrapped).
    pub error: [f64; 6],
    /// V_d and the estimated |ψ̇₁| (eq. 20).
    pub desired_speed_mps: f64,
    pub ugv_yaw_rate_radps: f64,
}

impl StationRow {
    /// Whether the drone sits on the ground robot, where the shape means nothing.
    fn landed(&self) -> bool {
        self.phase == "landed" || self.phase == "done"
    }
}

/// A touchdown of the drone on the ground robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touchdown {
    pub t_s: f64,
    /// Horizontal distance between the drone's and the robot's centres (m).
    pub offset_m: f64,
    /// Vertical speed relative to the robot (m/s).
    pub speed_mps: f64,
    /// |α̃| in the station's last control period before the contact (rad).
    pub alpha_error_rad: Option<f64>,
}

/// What the run measured of the path following.
#[derive(Debug, Clone, Default)]
pub struct Report {
    /// (t, ñ) on the ground truth, every world tick.
    pub deviation: Vec<(f64, f64)>,
    pub station: Vec<StationRow>,
    pub touchdowns: Vec<Touchdown>,
    /// Sim-time intervals with the drone resting on the robot.
    pub rides: Vec<(f64, f64)>,
    pub steps_started: usize,
}

fn read_station(path: &Path) -> Vec<StationRow> {
    let Ok(mut reader) = csv::Reader::from_path(path) else {
        return Vec::new();
    };
    let Ok(headers) = reader.headers().cloned() else {
        return Vec::new();
    };
    let column = |name: &str| headers.iter().position(|h| h == name);
    let columns = [
        "x_err",
        "y_err",
        "z_err",
        "rho_err",
        "alpha_err",
        "beta_err",
    ]
    .map(column);
    let (Some(t), Some(phase), Some(v_d), Some(rate)) = (
        column("t_s"),
        column("phase"),
        column("v_d_mps"),
        column("ugv_yaw_rate_radps"),
    ) else {
        return Vec::new();
    };
    let number =
        |record: &csv::StringRecord, i: usize| record.get(i).and_then(|v| v.parse::<f64>().ok());
    reader
        .records()
        .map_while(Result::ok)
        .filter_map(|record| {
            let mut error = [0.0; 6];
            for (e, c) in error.iter_mut().zip(columns) {
                *e = number(&record, c?)?;
            }
            Some(StationRow {
                t_s: number(&record, t)?,
                phase: record.get(phase)?.to_owned(),
                error,
                desired_speed_mps: number(&record, v_d)?,
                ugv_yaw_rate_radps: number(&record, rate)?,
            })
        })
        .collect()
}

/// The begin and end times of the contacts between two bodies, in order.
fn contacts_between(path: &Path, a: &str, b: &str) -> Vec<(String, f64, f64)> {
    let Ok(mut reader) = csv::Reader::from_path(path) else {
        return Vec::new();
    };
    reader
        .records()
        .map_while(Result::ok)
        .filter(|r| {
            let pair = (r.get(2).unwrap_or(""), r.get(3).unwrap_or(""));
            pair == (a, b) || pair == (b, a)
        })
        .filter_map(|r| {
            Some((
                r.get(1)?.to_owned(),
                r.get(0)?.parse().ok()?,
                r.get(7)?.parse().ok()?,
            ))
        })
        .collect()
}

fn events(path: &Path) -> Vec<Value> {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|text| serde_json::from_str::<Value>(&text).ok())
        .and_then(|log| log["events"].as_array().cloned())
        .unwrap_or_default()
}

/// Measures the run in `run_dir`.
pub fn measure(
    mission: &PathFollowing,
    tracks: &std::collections::BTreeMap<String, Vec<Sample>>,
    run_dir: &Path,
    run_end_s: f64,
) -> Report {
    let path = FigureEight {
        x_amplitude_m: mission.path.x_amplitude_m,
        y_amplitude_m: mission.path.y_amplitude_m,
        period: mission.path.period,
    };
    let tracker = PathTracker::new(path);
    let deviation = tracks
        .get(&mission.ugv)
        .into_iter()
        .flatten()
        .map(|s| {
            let centre = Vector2::new(s.position[0], s.position[1]);
            let point = control_point(&centre, s.yaw, CONTROL_POINT_M);
            (
                s.t_s,
                tracker.distance(&Vector3::new(point.x, point.y, 0.0)),
            )
        })
        .collect();
    let out = run_dir.join("path-following");
    let station = read_station(&out.join("station.csv"));
    let events = events(&out.join("events.json"));
    // The landing line of Figs. 7, 11, 15: the last control period before contact.
    let alpha_at = |t_s: f64| {
        station
            .iter()
            .take_while(|row| row.t_s < t_s)
            .last()
            .map(|row| row.error[FormationComponent::Alpha.index()].abs())
    };
    let contacts = contacts_between(
        &run_dir.join("world").join("contacts.csv"),
        &mission.uav,
        &mission.ugv,
    );
    let mut touchdowns = Vec::new();
    let mut rides = Vec::new();
    let mut ride_start = None;
    // A drone placed on the robot at the start rests there from the first tick:
    // a ride, not a touchdown.
    let first_tick_s = tracks
        .get(&mission.ugv)
        .and_then(|t| t.get(1))
        .map_or(0.0, |s| s.t_s);
    for (phase, t_s, speed_mps) in contacts {
        if phase == "begin" && t_s <= first_tick_s {
            ride_start = Some(t_s);
        } else if phase == "begin" {
            let offset_m = match (
                tracks.get(&mission.uav).and_then(|t| truth::at(t, t_s)),
                tracks.get(&mission.ugv).and_then(|t| truth::at(t, t_s)),
            ) {
                (Some(a), Some(b)) => {
                    (a.position[0] - b.position[0]).hypot(a.position[1] - b.position[1])
                }
                _ => f64::NAN,
            };
            touchdowns.push(Touchdown {
                t_s,
                offset_m,
                speed_mps,
                alpha_error_rad: alpha_at(t_s),
            });
            ride_start = Some(t_s);
        } else if let Some(start) = ride_start.take() {
            rides.push((start, t_s));
        }
    }
    if let Some(start) = ride_start {
        rides.push((start, run_end_s));
    }
    Report {
        deviation,
        station,
        touchdowns,
        rides,
        steps_started: events
            .iter()
            .filter(|e| e["event"] == "step_started")
            .count(),
    }
}

fn rms(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    (n > 0).then(|| (sum / n as f64).sqrt())
}

impl Report {
    fn deviations(&self, from_s: f64, to_s: f64) -> impl Iterator<Item = f64> + '_ {
        self.deviation
            .iter()
            .filter(move |(t, _)| (from_s..=to_s).contains(t))
            .map(|(_, n)| *n)
    }

    /// Largest ñ over the window.
    pub fn deviation_max(&self, from_s: f64, to_s: f64) -> Option<f64> {
        self.deviations(from_s, to_s).reduce(f64::max)
    }

    /// RMS of ñ over the window.
    pub fn deviation_rms(&self, from_s: f64, to_s: f64) -> Option<f64> {
        rms(self.deviations(from_s, to_s))
    }

    /// A statistic of |q̃_component| over the window's flying periods.
    pub fn formation_error(
        &self,
        component: FormationComponent,
        statistic: Statistic,
        from_s: f64,
        to_s: f64,
    ) -> Option<f64> {
        let values = self
            .station
            .iter()
            .filter(|row| !row.landed() && (from_s..=to_s).contains(&row.t_s))
            .map(|row| row.error[component.index()].abs());
        match statistic {
            Statistic::Max => values.reduce(f64::max),
            Statistic::Rmse => rms(values),
            Statistic::Mean => {
                let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
                (n > 0).then(|| sum / n as f64)
            }
            // Validation admits only the three above for a magnitude.
            _ => None,
        }
    }

    pub fn to_json(&self) -> Value {
        let end = f64::INFINITY;
        let components = [
            FormationComponent::X,
            FormationComponent::Y,
            FormationComponent::Z,
            FormationComponent::Rho,
            FormationComponent::Alpha,
            FormationComponent::Beta,
        ];
        let errors: serde_json::Map<String, Value> = components
            .iter()
            .map(|&c| {
                (
                    c.as_str().to_owned(),
                    json!({
                        "rms": self.formation_error(c, Statistic::Rmse, 0.0, end),
                        "max": self.formation_error(c, Statistic::Max, 0.0, end),
                    }),
                )
            })
            .collect();
        // α̃ is meaningless while the drone is above the robot (β = π/2, §V-B):
        // apart, over the landings only.
        let landing: Vec<f64> = self
            .station
            .iter()
            .filter(|row| row.phase == "approach" || row.phase == "touchdown")
            .map(|row| row.error[FormationComponent::Alpha.index()].abs())
            .collect();
        json!({
            "path_deviation_m": {
                "rms": self.deviation_rms(0.0, end),
                "max": self.deviation_max(0.0, end),
            },
            "formation_errors": errors,
            "alpha_error_landing_rad": {
                "rms": rms(landing.iter().copied()),
                "max": landing.iter().copied().reduce(f64::max),
            },
            "touchdowns": self.touchdowns.iter().map(|t| json!({
                "t_s": t.t_s,
                "offset_m": t.offset_m,
                "speed_mps": t.speed_mps,
                "alpha_error_rad": t.alpha_error_rad,
            })).collect::<Vec<_>>(),
            "rides": self.rides.iter().map(|(a, b)| json!([a, b])).collect::<Vec<_>>(),
            "steps_started": self.steps_started,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t_s: f64, position: [f64; 3], yaw: f64) -> Sample {
        Sample { t_s, position, yaw }
    }

    fn mission() -> PathFollowing {
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../scenarios/path-following/landing-moving-ugv.toml"),
        )
        .expect("the shipped scenario");
        scenario::Scenario::from_str(&text, "t.toml")
            .expect("it loads")
            .path_following
            .expect("it has a [path_following]")
    }

    #[test]
    fn touchdowns_rides_and_errors_come_from_the_run_s_files() {
        let dir = std::env::temp_dir().join(format!("fleetlab-pf-{}", std::process::id()));
        for sub in ["world", "path-following"] {
            std::fs::create_dir_all(dir.join(sub)).unwrap();
        }
        // Resting from the start, off at 1 s, down again at 3.05 s 0.03 m off centre.
        std::fs::write(
            dir.join("world/contacts.csv"),
            "t_s,phase,body_a,body_b,x,y,z,speed_mps,hard\n\
             0.001,begin,pioneer,bebop,0,0,0.237,0,false\n\
             1.0,end,pioneer,bebop,0,0,0.237,0,false\n\
             3.05,begin,bebop,pioneer,0,0,0.237,0.3,false\n\
             2.0,begin,bebop,ground,0,0,0,0.1,false\n",
        )
        .unwrap();
        let header = "t_s,step,phase,x_err,y_err,z_err,rho_err,alpha_err,beta_err,v_d_mps,ugv_yaw_rate_radps";
        std::fs::write(
            dir.join("path-following/station.csv"),
            format!(
                "{header}\n0,0,navigate,0.1,0,0,0.5,3.0,0,0.5,0\n\
                 2.9,2,touchdown,0.01,0,0,0.2,-0.2,0.1,0.5,0.3\n\
                 3.0,2,touchdown,0.01,0,0,0.1,-0.05,0.1,0.5,0.3\n\
                 3.1,2,landed,0,0,0,0,0,0,0.5,0.3\n"
            ),
        )
        .unwrap();
        std::fs::write(
            dir.join("path-following/events.json"),
            r#"{"events": [{"event": "step_started", "step": 0, "t_s": 0.0},
                          {"event": "step_started", "step": 1, "t_s": 2.0}]}"#,
        )
        .unwrap();
        // The robot's control point on the path at the origin, then 0.1 m off it.
        let yaw: f64 = 0.6435;
        let back = CONTROL_POINT_M;
        let pioneer = vec![
            sample(0.0, [-back * yaw.cos(), -back * yaw.sin(), 0.0], yaw),
            sample(0.01, [-back * yaw.cos(), -back * yaw.sin(), 0.0], yaw),
            sample(3.05, [0.0, 0.0, 0.0], 0.0),
        ];
        let bebop = vec![
            sample(0.0, [0.0, 0.0, 0.237], yaw),
            sample(3.05, [0.03, 0.0, 0.237], 0.0),
        ];
        let tracks = [("pioneer".to_owned(), pioneer), ("bebop".to_owned(), bebop)]
            .into_iter()
            .collect();
        let report = measure(&mission(), &tracks, &dir, 10.0);
        std::fs::remove_dir_all(&dir).unwrap();

        assert_eq!(report.touchdowns.len(), 1, "{:?}", report.touchdowns);
        let touchdown = report.touchdowns[0];
        assert_eq!(touchdown.t_s, 3.05);
        assert!((touchdown.offset_m - 0.03).abs() < 1e-12);
        assert_eq!(touchdown.speed_mps, 0.3);
        // The last period before the contact: 3.0 s.
        assert_eq!(touchdown.alpha_error_rad, Some(0.05));
        assert_eq!(report.rides, vec![(0.001, 1.0), (3.05, 10.0)]);
        assert_eq!(report.steps_started, 2);
        // Landed periods are left out of the shape errors.
        let rho = |s| report.formation_error(FormationComponent::Rho, s, 0.0, 10.0);
        assert_eq!(rho(Statistic::Max), Some(0.5));
        assert!((rho(Statistic::Mean).unwrap() - 0.8 / 3.0).abs() < 1e-12);
        assert_eq!(rho(Statistic::P2p), None);
        // ñ: 0 on the path at the start; the last sample's control point is
        // (0.15, 0), whose distance from the figure eight is under 0.15 m.
        assert!(report.deviation_max(0.0, 0.02).unwrap() < 1e-6);
        let last = report.deviation_max(3.0, 4.0).unwrap();
        assert!(last > 0.05 && last < 0.15, "{last}");
    }
}

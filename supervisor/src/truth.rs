//! The world's ground truth of a run (`world/truth.csv` and `world/final_state.json`),
//! as results read it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use scenario::Scenario;

/// One vehicle's position at one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t_s: f64,
    pub position: [f64; 3],
    /// Heading (rad).
    pub yaw: f64,
}

#[derive(Debug, thiserror::Error)]
#[error("{path}: {detail}")]
pub struct TruthError {
    pub path: PathBuf,
    pub detail: String,
}

/// Every vehicle's trajectory, by name.
pub fn read_tracks(run_dir: &Path) -> Result<BTreeMap<String, Vec<Sample>>, TruthError> {
    let path = run_dir.join("world").join("truth.csv");
    let fail = |detail: String| TruthError {
        path: path.clone(),
        detail,
    };
    let text = std::fs::read_to_string(&path).map_err(|e| fail(e.to_string()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| fail(format!("no column {name:?}")))
    };
    let (t, vehicle) = (column("t_s")?, column("vehicle")?);
    let xyz = [column("x")?, column("y")?, column("z")?];
    let yaw = column("yaw")?;
    let mut tracks: BTreeMap<String, Vec<Sample>> = BTreeMap::new();
    for (index, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        let number = |i: usize| -> Result<f64, TruthError> {
            fields.get(i).and_then(|f| f.parse().ok()).ok_or_else(|| {
                fail(format!(
                    "line {}: not a number in column {}",
                    index + 2,
                    i + 1
                ))
            })
        };
        let sample = Sample {
            t_s: number(t)?,
            position: [number(xyz[0])?, number(xyz[1])?, number(xyz[2])?],
            yaw: number(yaw)?,
        };
        let name = fields.get(vehicle).copied().unwrap_or_default().to_owned();
        tracks.entry(name).or_default().push(sample);
    }
    Ok(tracks)
}

/// The sim time of the last complete line of `world/truth.csv` (a world killed
/// mid-write leaves a partial one), if any.
pub fn last_time_s(run_dir: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(run_dir.join("world").join("truth.csv")).ok()?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next()?.split(',').collect();
    let t = header.iter().position(|h| *h == "t_s")?;
    lines.rev().find_map(|line| {
        let fields: Vec<&str> = line.split(',').collect();
        (fields.len() == header.len())
            .then(|| fields[t].parse().ok())
            .flatten()
    })
}

/// The sample of `track` at sim time `t_s`: the first at or after it.
pub fn at(track: &[Sample], t_s: f64) -> Option<&Sample> {
    let index = track.partition_point(|s| s.t_s < t_s - 1e-9);
    track.get(index)
}

/// The world's final record (`sim_time_s`, per-vehicle states and counters, metrics).
pub fn read_final_state(run_dir: &Path) -> Option<serde_json::Value> {
    let text = std::fs::read_to_string(run_dir.join("world").join("final_state.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// A vehicle's position-hold setpoint: fixed, or oscillating over time.
#[derive(Debug, Clone, Copy)]
pub struct Setpoint {
    position: [f64; 3],
    yaw_rad: f64,
    moving: Option<control::reference::MovingTarget>,
}

impl Setpoint {
    /// The setpoint's position and heading (rad) at sim time `t_s`.
    pub fn at(&self, t_s: f64) -> ([f64; 3], f64) {
        match &self.moving {
            None => (self.position, self.yaw_rad),
            Some(moving) => {
                let target = moving.at(t_s);
                (target.position_m.into(), target.yaw_rad)
            }
        }
    }
}

/// The position-hold setpoint of each vehicle that has one.
pub fn setpoints(scenario: &Scenario) -> BTreeMap<&str, Setpoint> {
    scenario
        .vehicles
        .iter()
        .filter_map(|v| match v.control? {
            scenario::Control::PositionHold {
                setpoint,
                yaw_deg,
                oscillation,
                ..
            } => Some((
                v.name.as_str(),
                Setpoint {
                    position: setpoint,
                    yaw_rad: yaw_deg.to_radians(),
                    moving: oscillation.map(|o| o.moving_target(setpoint, yaw_deg)),
                },
            )),
            scenario::Control::Mission { .. }
            | scenario::Control::Formation {}
            | scenario::Control::Station {}
            | scenario::Control::TreeAvoidance { .. } => None,
        })
        .collect()
}

/// Euclidean distance of a sample from its setpoint at the sample's time.
pub fn distance(sample: &Sample, setpoint: &Setpoint) -> f64 {
    let (setpoint, _) = setpoint.at(sample.t_s);
    (0..3)
        .map(|axis| (sample.position[axis] - setpoint[axis]).powi(2))
        .sum::<f64>()
        .sqrt()
}

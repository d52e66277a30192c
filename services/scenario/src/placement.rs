//! Where things are: a vehicle may not start inside an obstacle, inside another
//! vehicle or below the floor, and where `world.obstacle_gap_m` is set, obstacles
//! keep that gap. Checked once the rest of the scenario is valid (a resolved
//! scenario's drawn starts and obstacles included).

use crate::generate::Footprint;
use crate::validate::Violation;
use crate::{Obstacle, Scenario};

/// Two starts closer than this in every direction are the same place (m): no two
/// of fleetlab's vehicles fit in a 10 cm cube.
const SAME_PLACE_M: f64 = 0.1;

pub(crate) fn validate(scenario: &Scenario) -> Vec<Violation> {
    let mut out = obstacle_gaps(scenario);
    for (i, vehicle) in scenario.vehicles.iter().enumerate() {
        let field = format!("vehicles[{i}].initial.position");
        let p = vehicle.initial.position;
        if p[2] < 0.0 {
            out.push(Violation {
                field,
                message: format!("starts below the floor (z = {} < 0)", p[2]),
            });
            continue;
        }
        if let Some((k, _)) = scenario
            .world
            .obstacles
            .iter()
            .enumerate()
            .find(|(_, o)| contains(o, p))
        {
            out.push(Violation {
                field,
                message: format!("{:?} starts inside world.obstacles[{k}]", vehicle.name),
            });
            continue;
        }
        if let Some(j) = scenario.vehicles[..i].iter().position(|other| {
            let q = other.initial.position;
            (0..3).all(|a| (p[a] - q[a]).abs() < SAME_PLACE_M)
        }) {
            out.push(Violation {
                field,
                message: format!(
                    "{:?} starts where vehicles[{j}] ({:?}) does (within {SAME_PLACE_M} m)",
                    vehicle.name, scenario.vehicles[j].name
                ),
            });
        }
    }
    out
}

/// With `world.obstacle_gap_m` set, each obstacle against those before it: two
/// whose heights overlap must be that far apart in x-y, and never touch (a gap of 0
/// forbids overlap and contact, as the generator's `min_gap_m` does).
fn obstacle_gaps(scenario: &Scenario) -> Vec<Violation> {
    let Some(gap) = scenario.world.obstacle_gap_m else {
        return Vec::new();
    };
    let obstacles = &scenario.world.obstacles;
    let footprints: Vec<Footprint> = obstacles.iter().map(Footprint::of).collect();
    let mut out = Vec::new();
    for j in 1..obstacles.len() {
        let (bottom, top) = heights(&obstacles[j]);
        let clash = (0..j).find_map(|i| {
            let (other_bottom, other_top) = heights(&obstacles[i]);
            let clearance = footprints[j].clearance(&footprints[i]);
            (bottom < other_top && other_bottom < top && clearance < gap.max(f64::MIN_POSITIVE))
                .then_some((i, clearance))
        });
        if let Some((i, clearance)) = clash {
            out.push(Violation {
                field: format!("world.obstacles[{j}]"),
                message: format!(
                    "{} world.obstacles[{i}] ({clearance:.3} m apart in x-y), and world.obstacle_gap_m = {gap} m",
                    if clearance > 0.0 { "stands too close to" } else { "touches or overlaps" }
                ),
            });
        }
    }
    out
}

/// The obstacle's lowest and highest z.
fn heights(obstacle: &Obstacle) -> (f64, f64) {
    match *obstacle {
        Obstacle::Box { center, size, .. } => {
            (center[2] - size[2] / 2.0, center[2] + size[2] / 2.0)
        }
        Obstacle::Cylinder { height, .. } | Obstacle::Wall { height, .. } => (0.0, height),
        Obstacle::Sphere { center, radius } => (center[2] - radius, center[2] + radius),
    }
}

/// Whether `p` lies strictly inside the obstacle (on its top is outside: a drone
/// may start on a box).
fn contains(obstacle: &Obstacle, p: [f64; 3]) -> bool {
    if let Obstacle::Sphere { center, radius } = *obstacle {
        let d = (0..3)
            .map(|a| (p[a] - center[a]).powi(2))
            .sum::<f64>()
            .sqrt();
        return d < radius;
    }
    let (bottom, top) = heights(obstacle);
    p[2] > bottom && p[2] < top && Footprint::of(obstacle).distance_to_point([p[0], p[1]]) < 0.0
}

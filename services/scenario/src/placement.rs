//! Where things start: a vehicle may not start inside an obstacle, inside another
//! vehicle or below the floor. Checked once the rest of the scenario is valid (a
//! resolved scenario's drawn starts included).

use crate::generate::Footprint;
use crate::validate::Violation;
use crate::{Obstacle, Scenario};

/// Two starts closer than this in every direction are the same place (m): no two
/// of fleetlab's vehicles fit in a 10 cm cube.
const SAME_PLACE_M: f64 = 0.1;

pub(crate) fn validate(scenario: &Scenario) -> Vec<Violation> {
    let mut out = Vec::new();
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

/// Whether `p` lies strictly inside the obstacle (on its top is outside: a drone
/// may start on a box).
fn contains(obstacle: &Obstacle, p: [f64; 3]) -> bool {
    let (bottom, top) = match *obstacle {
        Obstacle::Box { center, size, .. } => {
            (center[2] - size[2] / 2.0, center[2] + size[2] / 2.0)
        }
        Obstacle::Cylinder { height, .. } | Obstacle::Wall { height, .. } => (0.0, height),
        Obstacle::Sphere { center, radius } => {
            let d = (0..3)
                .map(|a| (p[a] - center[a]).powi(2))
                .sum::<f64>()
                .sqrt();
            return d < radius;
        }
    };
    p[2] > bottom && p[2] < top && Footprint::of(obstacle).distance_to_point([p[0], p[1]]) < 0.0
}

//! Floor footprints (x-y) of obstacles and the clearance between two of them: what
//! the scene generator needs to keep gaps and keep-out zones.

use crate::Obstacle;

/// An obstacle seen from above.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Footprint {
    /// A rectangle: centre, half extents along its own axes, rotation about z (rad).
    Rect {
        center: [f64; 2],
        half: [f64; 2],
        yaw: f64,
    },
    Circle {
        center: [f64; 2],
        radius: f64,
    },
}

impl Footprint {
    pub fn of(obstacle: &Obstacle) -> Self {
        match *obstacle {
            Obstacle::Box {
                center,
                size,
                yaw_deg,
            } => Self::Rect {
                center: [center[0], center[1]],
                half: [size[0] / 2.0, size[1] / 2.0],
                yaw: yaw_deg.to_radians(),
            },
            Obstacle::Cylinder { base, radius, .. } => Self::Circle {
                center: base,
                radius,
            },
            Obstacle::Wall {
                from,
                to,
                thickness,
                ..
            } => {
                let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
                Self::Rect {
                    center: [(from[0] + to[0]) / 2.0, (from[1] + to[1]) / 2.0],
                    half: [dx.hypot(dy) / 2.0, thickness / 2.0],
                    yaw: dy.atan2(dx),
                }
            }
            Obstacle::Sphere { center, radius } => Self::Circle {
                center: [center[0], center[1]],
                radius,
            },
        }
    }

    /// The corners of a rectangle, counter-clockwise; a circle has none.
    pub(crate) fn corners(&self) -> Vec<[f64; 2]> {
        match *self {
            Self::Rect { center, half, yaw } => {
                let (s, c) = yaw.sin_cos();
                [[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]]
                    .iter()
                    .map(|[u, v]| {
                        let (x, y) = (u * half[0], v * half[1]);
                        [center[0] + c * x - s * y, center[1] + s * x + c * y]
                    })
                    .collect()
            }
            Self::Circle { .. } => Vec::new(),
        }
    }

    /// Signed distance from `point` to the footprint's edge: negative inside.
    pub fn distance_to_point(&self, point: [f64; 2]) -> f64 {
        match *self {
            Self::Circle { center, radius } => {
                (point[0] - center[0]).hypot(point[1] - center[1]) - radius
            }
            Self::Rect { center, half, yaw } => {
                // Into the rectangle's frame, then the box distance.
                let (s, c) = yaw.sin_cos();
                let (dx, dy) = (point[0] - center[0], point[1] - center[1]);
                let local = [c * dx + s * dy, -s * dx + c * dy];
                let q = [local[0].abs() - half[0], local[1].abs() - half[1]];
                let outside = q[0].max(0.0).hypot(q[1].max(0.0));
                outside + q[0].max(q[1]).min(0.0)
            }
        }
    }

    /// Clearance between two footprints: 0 when they touch or overlap.
    pub fn clearance(&self, other: &Self) -> f64 {
        match (self, other) {
            (Self::Circle { center, radius }, shape) | (shape, Self::Circle { center, radius }) => {
                (shape.distance_to_point(*center) - radius).max(0.0)
            }
            (a, b) => {
                let (ca, cb) = (a.corners(), b.corners());
                if ca.iter().any(|p| b.distance_to_point(*p) <= 0.0)
                    || cb.iter().any(|p| a.distance_to_point(*p) <= 0.0)
                    || edges_cross(&ca, &cb)
                {
                    return 0.0;
                }
                // Apart: the nearest pair is a corner of one against an edge of the other.
                let nearest = |corners: &[[f64; 2]], shape: &Self| {
                    corners
                        .iter()
                        .map(|p| shape.distance_to_point(*p))
                        .fold(f64::INFINITY, f64::min)
                };
                nearest(&ca, b).min(nearest(&cb, a))
            }
        }
    }
}

/// Whether an edge of polygon `a` crosses an edge of polygon `b`.
fn edges_cross(a: &[[f64; 2]], b: &[[f64; 2]]) -> bool {
    let edges = |p: &[[f64; 2]]| {
        (0..p.len())
            .map(|i| (p[i], p[(i + 1) % p.len()]))
            .collect::<Vec<_>>()
    };
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    edges(a).iter().any(|&(p1, p2)| {
        edges(b).iter().any(|&(q1, q2)| {
            let (d1, d2) = (cross(q1, q2, p1), cross(q1, q2, p2));
            let (d3, d4) = (cross(p1, p2, q1), cross(p1, p2, q2));
            d1 * d2 < 0.0 && d3 * d4 < 0.0
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(center: [f64; 2], half: [f64; 2], yaw_deg: f64) -> Footprint {
        Footprint::Rect {
            center,
            half,
            yaw: yaw_deg.to_radians(),
        }
    }

    #[test]
    fn point_distances_are_signed() {
        let r = rect([0.0, 0.0], [1.0, 0.5], 0.0);
        assert!((r.distance_to_point([2.0, 0.0]) - 1.0).abs() < 1e-12);
        assert!((r.distance_to_point([0.0, 0.0]) + 0.5).abs() < 1e-12);
        assert!((r.distance_to_point([4.0, 4.5]) - 5.0).abs() < 1e-12);
        let turned = rect([0.0, 0.0], [1.0, 0.5], 90.0);
        assert!((turned.distance_to_point([0.0, 2.0]) - 1.0).abs() < 1e-12);
        let c = Footprint::Circle {
            center: [1.0, 1.0],
            radius: 0.5,
        };
        assert!((c.distance_to_point([1.0, 3.0]) - 1.5).abs() < 1e-12);
    }

    #[test]
    fn clearances_between_shapes() {
        let a = rect([0.0, 0.0], [1.0, 1.0], 0.0);
        let b = rect([3.0, 0.0], [1.0, 1.0], 0.0);
        assert!((a.clearance(&b) - 1.0).abs() < 1e-12);
        // A 45° square whose corner points at `a` from 0.5 m away.
        let d = 2f64.sqrt();
        let c = rect([1.5 + d, 0.0], [1.0, 1.0], 45.0);
        assert!((a.clearance(&c) - 0.5).abs() < 1e-9, "{}", a.clearance(&c));
        // Crossing bars with no corner inside the other: a plus sign.
        let bar = rect([0.0, 0.0], [3.0, 0.1], 0.0);
        let post = rect([0.0, 0.0], [0.1, 3.0], 0.0);
        assert_eq!(bar.clearance(&post), 0.0);
        let circle = Footprint::Circle {
            center: [0.0, 2.5],
            radius: 1.0,
        };
        assert!((a.clearance(&circle) - 0.5).abs() < 1e-12);
        assert_eq!(circle.clearance(&a), a.clearance(&circle));
    }

    #[test]
    fn a_wall_is_a_rectangle_along_its_centre_line() {
        let wall = Footprint::of(&Obstacle::Wall {
            from: [0.0, 0.0],
            to: [0.0, 4.0],
            height: 1.0,
            thickness: 0.2,
        });
        assert!((wall.distance_to_point([0.0, 2.0]) + 0.1).abs() < 1e-12);
        assert!((wall.distance_to_point([1.1, 2.0]) - 1.0).abs() < 1e-12);
        assert!((wall.distance_to_point([0.0, 5.0]) - 1.0).abs() < 1e-12);
    }
}

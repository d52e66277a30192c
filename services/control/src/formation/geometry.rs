//! Formation shapes and the placement of the workers around the leader
//! (quadral-fuzzy-formation §III-D, eq. 4–8, Fig. 12).
//!
//! A shape is the displacement `Vd[i]` of every worker `i` from the leader,
//! in the leader's [`HeadingFrame`] (x forward, y left, z up). The desired
//! position of worker `i` is
//!
//! ```text
//! Wdp[i] = Lp + Rz(ψ + δyaw) · Ry(δpitch) · Rx(δroll) · Vd[i]
//! ```
//!
//! with `ψ` the leader's yaw: the rotations of eq. 5 (about x by
//! `δroll + Lw.x`), eq. 6 (about z by `δyaw + Lw.z`) and eq. 7 (about y by
//! `δpitch + Lw.y`), then the translation of eq. 8. The printed equations
//! have typos; this module uses the proper right-handed rotations they mean:
//!
//! * eq. 4 repeats `Vd.x` and `Lp.x` in both rows: it is `Rz(Lw.z)·Vd + Lp`;
//! * eq. 6 is a rotation about z written with x/z components: about z mixes
//!   x and y;
//! * eq. 7 is a rotation about y written with x/y components: about y mixes
//!   x and z;
//! * the text adds `δroll` to "`Lw.z`"; eq. 5 adds it to `Lw.x`.
//!
//! **Order.** The paper applies x, then z, then y. We apply x, y, then z:
//! the crate's ZYX attitude `Rz·Ry·Rx` with the angles (`ψ + δyaw`, `δpitch`,
//! `δroll`). The two agree whenever `δyaw` or `δpitch` is zero. They differ
//! when both act: in the paper's order a yaw deviation that carries a worker
//! past abeam of the leader (75° does, on a 90° arc) makes a positive pitch
//! *lower* that worker, against §III-D.3's "if δpitch is positive, the
//! workers move up"; in ours the height change comes from `δpitch` (and
//! `δroll`) alone and the swing from `δyaw` alone, whatever the other.
//!
//! **The leader's attitude.** The paper adds the leader's roll and pitch
//! (`Lw.x`, `Lw.y`) to `δroll` and `δpitch`. A multirotor rolls and pitches
//! to accelerate, so that would swing the workers up and down with every
//! speed change, metres at the ends of a formation. Only the leader's yaw is
//! used: the deviations act in the leader's level heading frame.
//!
//! **Signs.** Rotations are counter-clockwise positive about their axes
//! (REP 103). With zero deviation a worker keeps its `Vd` in the leader's
//! frame (one behind stays behind when the leader turns). For workers behind
//! the leader, which both of the paper's shapes have: a positive `δyaw`
//! (counter-clockwise) swings them to the right, and a positive `δpitch`
//! (nose down, tail up) lifts them, as §III-D.3 says of both. Every rotation
//! keeps each worker's distance to the leader.

use nalgebra::{Rotation3, Vector3};

use crate::wavefront::{ParamError, positive};

/// A level frame at a vehicle: origin at its position, x along its heading,
/// y to its left, z up (its body frame without roll and pitch).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HeadingFrame {
    /// Position in the world [m].
    pub origin: [f64; 3],
    /// Heading, counter-clockwise from the world's +x [rad].
    pub yaw_rad: f64,
}

impl HeadingFrame {
    /// A world point in this frame.
    pub fn to_local(&self, world: [f64; 3]) -> [f64; 3] {
        let (sin, cos) = self.yaw_rad.sin_cos();
        let [dx, dy, dz] = [
            world[0] - self.origin[0],
            world[1] - self.origin[1],
            world[2] - self.origin[2],
        ];
        [cos * dx + sin * dy, -sin * dx + cos * dy, dz]
    }

    /// A point of this frame in the world.
    pub fn to_world(&self, local: [f64; 3]) -> [f64; 3] {
        let (sin, cos) = self.yaw_rad.sin_cos();
        [
            self.origin[0] + cos * local[0] - sin * local[1],
            self.origin[1] + sin * local[0] + cos * local[1],
            self.origin[2] + local[2],
        ]
    }
}

/// The deviation angles added to the formation (§III-D.3) [rad].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Deviation {
    /// `δroll`, about the leader's x axis (eq. 5); the paper uses it in safe
    /// mode only.
    pub roll_rad: f64,
    /// `δpitch`, about the leader's y axis (eq. 7); positive lifts the workers
    /// behind the leader.
    pub pitch_rad: f64,
    /// `δyaw`, about the vertical (eq. 6); positive swings the workers behind
    /// the leader to its right.
    pub yaw_rad: f64,
}

impl Deviation {
    /// No deviation.
    pub const ZERO: Self = Self {
        roll_rad: 0.0,
        pitch_rad: 0.0,
        yaw_rad: 0.0,
    };

    /// The rotation from the shape's frame to the world's axes,
    /// `Rz(ψ + δyaw)·Ry(δpitch)·Rx(δroll)` (eq. 5–7, see the module doc).
    pub fn rotation(&self, leader_yaw_rad: f64) -> Rotation3<f64> {
        Rotation3::from_euler_angles(self.roll_rad, self.pitch_rad, leader_yaw_rad + self.yaw_rad)
    }
}

/// The cruiser formation of Fig. 12.A: every worker at the same distance from
/// the leader, on an arc behind it.
///
/// The paper's four-drone fleet has "a worker drone just behind the leader,
/// one on its left and the other on the right" in "the back line", all at
/// "the same Euclidean distance from the leader" (§IV). Points at one distance
/// from the leader lie on a circle, so for `N` workers the back line is an arc
/// of that radius centred straight behind the leader, spanning `spread_rad`,
/// the workers equally spaced along it: worker 0 at its left end, worker
/// `N − 1` at its right end, a single worker straight behind. All fly at the
/// leader's height (eq. 4: `Wdp.z = Lp.z`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CruiserShape {
    /// Distance of every worker from the leader [m], > 0; 1.5.
    pub distance_m: f64,
    /// Angle the arc spans, seen from the leader [rad], in `[0, π]` (π puts
    /// the end workers abeam of the leader, never ahead of it, where its
    /// sensor looks); π/2.
    pub spread_rad: f64,
}

impl Default for CruiserShape {
    fn default() -> Self {
        Self {
            distance_m: 1.5,
            spread_rad: std::f64::consts::FRAC_PI_2,
        }
    }
}

impl CruiserShape {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("distance_m", self.distance_m)?;
        if !(0.0..=std::f64::consts::PI).contains(&self.spread_rad) {
            return Err(ParamError::new("spread_rad", self.spread_rad, "in [0, π]"));
        }
        Ok(())
    }

    /// Distance between neighbouring workers for `workers` workers [m]
    /// (infinite for fewer than two).
    pub fn neighbour_spacing_m(&self, workers: usize) -> f64 {
        if workers < 2 {
            return f64::INFINITY;
        }
        2.0 * self.distance_m * (self.spread_rad / (2.0 * (workers - 1) as f64)).sin()
    }
}

/// The safe formation of Fig. 12.B (line mode): the workers in single file
/// straight behind the leader, so that every drone passes through the space
/// the leader passed (§III-D.2). The paper's "predefined order" is not given;
/// the line takes the cruiser arc's workers from its middle outwards (the one
/// straight behind the leader first, then alternately left and right of it,
/// the left first on a tie), so that going from one shape to the other no
/// worker crosses another's way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineShape {
    /// Gap between consecutive drones along the line, the leader included [m],
    /// > 0; 1.0.
    pub spacing_m: f64,
}

impl Default for LineShape {
    fn default() -> Self {
        Self { spacing_m: 1.0 }
    }
}

/// A formation shape of §III-D: the displacements `Vd[i]` it gives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// Fig. 12.A.
    Cruiser(CruiserShape),
    /// Fig. 12.B.
    Line(LineShape),
}

impl Shape {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ParamError> {
        match self {
            Self::Cruiser(cruiser) => cruiser.validate(),
            Self::Line(line) => positive("spacing_m", line.spacing_m),
        }
    }

    /// Writes `Vd[i]` for `displacements.len()` workers, in the leader's
    /// heading frame [m].
    pub fn displacements(&self, displacements: &mut [[f64; 3]]) {
        let workers = displacements.len();
        for (i, vd) in displacements.iter_mut().enumerate() {
            *vd = match self {
                Self::Cruiser(cruiser) => {
                    let bearing = if workers < 2 {
                        std::f64::consts::PI
                    } else {
                        let step = cruiser.spread_rad / (workers - 1) as f64;
                        std::f64::consts::PI - cruiser.spread_rad / 2.0 + step * i as f64
                    };
                    let (sin, cos) = bearing.sin_cos();
                    [cruiser.distance_m * cos, cruiser.distance_m * sin, 0.0]
                }
                Self::Line(line) => [
                    -line.spacing_m * (line_slot(i, workers) + 1) as f64,
                    0.0,
                    0.0,
                ],
            };
        }
    }
}

/// Worker `i`'s place in the line of `workers`: arc middle first, then
/// outwards, left before right (see [`LineShape`]).
fn line_slot(i: usize, workers: usize) -> usize {
    // Twice the distance from the arc's middle, an integer for any count.
    let off_middle = |k: usize| (2 * k).abs_diff(workers - 1);
    (0..workers)
        .filter(|&k| (off_middle(k), k) < (off_middle(i), i))
        .count()
}

/// The desired world positions `Wdp[i]` of the workers (eq. 5–8): each
/// `Vd[i]` rotated by [`Deviation::rotation`] at the leader's heading, then
/// translated to the leader's position.
///
/// # Panics
///
/// If `displacements` and `positions` differ in length.
pub fn desired_positions(
    leader: &HeadingFrame,
    deviation: &Deviation,
    displacements: &[[f64; 3]],
    positions: &mut [[f64; 3]],
) {
    assert_eq!(
        displacements.len(),
        positions.len(),
        "one desired position per displacement"
    );
    let rotation = deviation.rotation(leader.yaw_rad);
    let origin = Vector3::from(leader.origin);
    for (vd, wdp) in displacements.iter().zip(positions) {
        *wdp = (rotation * Vector3::from(*vd) + origin).into();
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::{FRAC_PI_2, PI};

    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::{Rng, SeedableRng};

    use super::*;

    fn norm(v: [f64; 3]) -> f64 {
        Vector3::from(v).norm()
    }

    fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
        (Vector3::from(a) - Vector3::from(b)).norm()
    }

    fn shape<const N: usize>(shape: Shape) -> [[f64; 3]; N] {
        let mut vd = [[f64::NAN; 3]; N];
        shape.displacements(&mut vd);
        vd
    }

    fn place<const N: usize>(
        leader: &HeadingFrame,
        deviation: &Deviation,
        vd: &[[f64; 3]; N],
    ) -> [[f64; 3]; N] {
        let mut wdp = [[f64::NAN; 3]; N];
        desired_positions(leader, deviation, vd, &mut wdp);
        wdp
    }

    fn assert_close(a: [f64; 3], b: [f64; 3]) {
        assert!(distance(a, b) < 1e-12, "{a:?} vs {b:?}");
    }

    /// A uniform draw in `[lo, hi)`.
    fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn cruiser_of_three_is_the_papers_back_line() {
        let vd = shape::<3>(Shape::Cruiser(CruiserShape::default()));
        // Left, behind, right of the leader, all 1.5 m away.
        assert_close(vd[1], [-1.5, 0.0, 0.0]);
        assert!(vd[0][0] < 0.0 && vd[0][1] > 0.0 && vd[2][1] < 0.0);
        assert_close(vd[0], [vd[2][0], -vd[2][1], 0.0]);
        for v in vd {
            assert!((norm(v) - 1.5).abs() < 1e-12);
        }
        let spacing = CruiserShape::default().neighbour_spacing_m(3);
        assert!((distance(vd[0], vd[1]) - spacing).abs() < 1e-12);
        assert!((distance(vd[1], vd[2]) - spacing).abs() < 1e-12);
    }

    #[test]
    fn cruiser_of_eight_spans_the_arc_equally_spaced() {
        let cruiser = CruiserShape {
            distance_m: 3.0,
            spread_rad: PI,
        };
        let vd = shape::<8>(Shape::Cruiser(cruiser));
        assert_close(vd[0], [0.0, 3.0, 0.0]);
        assert_close(vd[7], [0.0, -3.0, 0.0]);
        let spacing = cruiser.neighbour_spacing_m(8);
        for pair in vd.windows(2) {
            assert!((distance(pair[0], pair[1]) - spacing).abs() < 1e-12);
            // Left to right.
            assert!(pair[0][1] > pair[1][1]);
        }
        for v in vd {
            assert!((norm(v) - 3.0).abs() < 1e-12 && v[0] <= 1e-12 && v[2] == 0.0);
        }
        let [single] = shape::<1>(Shape::Cruiser(cruiser));
        assert_close(single, [-3.0, 0.0, 0.0]);
    }

    #[test]
    fn line_is_single_file_behind_the_leader_from_the_arcs_middle_outwards() {
        let vd = shape::<3>(Shape::Line(LineShape { spacing_m: 0.75 }));
        // Middle first, then left, then right.
        assert_eq!(vd, [[-1.5, 0.0, 0.0], [-0.75, 0.0, 0.0], [-2.25, 0.0, 0.0]]);
        let slots: Vec<usize> = (0..6).map(|i| line_slot(i, 6)).collect();
        assert_eq!(slots, [4, 2, 0, 1, 3, 5]);
        assert_eq!(line_slot(0, 1), 0);
    }

    #[test]
    fn invalid_shapes_are_rejected() {
        let cruiser = |distance_m, spread_rad| {
            Shape::Cruiser(CruiserShape {
                distance_m,
                spread_rad,
            })
            .validate()
        };
        assert!(cruiser(1.0, PI).is_ok() && cruiser(1.0, 0.0).is_ok());
        assert_eq!(cruiser(0.0, 1.0).unwrap_err().field, "distance_m");
        assert_eq!(cruiser(1.0, 3.2).unwrap_err().field, "spread_rad");
        assert_eq!(cruiser(1.0, f64::NAN).unwrap_err().field, "spread_rad");
        let line = Shape::Line(LineShape {
            spacing_m: f64::INFINITY,
        });
        assert_eq!(line.validate().unwrap_err().field, "spacing_m");
    }

    #[test]
    fn zero_deviation_is_the_shape_turned_with_the_leader() {
        let vd = shape::<3>(Shape::Cruiser(CruiserShape::default()));
        let leader = HeadingFrame {
            origin: [4.0, -2.0, 1.5],
            yaw_rad: FRAC_PI_2,
        };
        let wdp = place(&leader, &Deviation::ZERO, &vd);
        // Facing +y: behind is −y, the leader's left is −x.
        assert_close(wdp[1], [4.0, -3.5, 1.5]);
        assert!(wdp[0][0] < 4.0 && wdp[2][0] > 4.0);
        for (v, w) in vd.iter().zip(wdp) {
            assert_close(leader.to_local(w), *v);
            assert_close(leader.to_world(*v), w);
        }
    }

    #[test]
    fn rotating_then_translating_keeps_every_distance_to_the_leader() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let vd = shape::<8>(Shape::Cruiser(CruiserShape {
            distance_m: 2.0,
            spread_rad: 2.5,
        }));
        let mut pairwise = [[0.0; 8]; 8];
        for (i, row) in pairwise.iter_mut().enumerate() {
            for (j, d) in row.iter_mut().enumerate() {
                *d = distance(vd[i], vd[j]);
            }
        }
        for _ in 0..500 {
            let mut angle = || uniform(&mut rng, -PI, PI);
            let leader = HeadingFrame {
                origin: [angle() * 10.0, angle() * 10.0, angle() + 4.0],
                yaw_rad: angle(),
            };
            let deviation = Deviation {
                roll_rad: angle(),
                pitch_rad: angle(),
                yaw_rad: angle(),
            };
            let wdp = place(&leader, &deviation, &vd);
            for (i, w) in wdp.iter().enumerate() {
                assert!((distance(*w, leader.origin) - 2.0).abs() < 1e-12);
                for (j, other) in wdp.iter().enumerate() {
                    assert!((distance(*w, *other) - pairwise[i][j]).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn positive_yaw_deviation_swings_the_workers_right_and_pitch_lifts_them() {
        let vd = shape::<3>(Shape::Cruiser(CruiserShape::default()));
        for yaw in [0.0, 1.0, -2.5] {
            let leader = HeadingFrame {
                origin: [1.0, 2.0, 3.0],
                yaw_rad: yaw,
            };
            let local =
                |deviation: Deviation| place(&leader, &deviation, &vd).map(|w| leader.to_local(w));
            let right = local(Deviation {
                yaw_rad: 0.3,
                ..Deviation::ZERO
            });
            let left = local(Deviation {
                yaw_rad: -0.3,
                ..Deviation::ZERO
            });
            let up = local(Deviation {
                pitch_rad: 0.3,
                ..Deviation::ZERO
            });
            let down = local(Deviation {
                pitch_rad: -0.3,
                ..Deviation::ZERO
            });
            for i in 0..3 {
                assert!(right[i][1] < vd[i][1] && left[i][1] > vd[i][1], "{yaw} {i}");
                assert!(up[i][2] > 0.0 && down[i][2] < 0.0, "{yaw} {i}");
                assert!((right[i][2]).abs() < 1e-12 && (up[i][1] - vd[i][1]).abs() < 1e-12);
            }
            // 90° of roll stands the back line on its side, the left worker on top.
            let rolled = local(Deviation {
                roll_rad: FRAC_PI_2,
                ..Deviation::ZERO
            });
            assert_close(rolled[0], [vd[0][0], 0.0, vd[0][1]]);
        }
    }

    /// eq. 5, 6, 7 in the paper's order with `Lw = 0`, component by component.
    fn paper_order(deviation: &Deviation, v: [f64; 3]) -> [f64; 3] {
        let (r, p, y) = (deviation.roll_rad, deviation.pitch_rad, deviation.yaw_rad);
        let x1 = [
            v[0],
            v[1] * r.cos() - v[2] * r.sin(),
            v[1] * r.sin() + v[2] * r.cos(),
        ];
        let x2 = [
            x1[0] * y.cos() - x1[1] * y.sin(),
            x1[0] * y.sin() + x1[1] * y.cos(),
            x1[2],
        ];
        [
            x2[0] * p.cos() + x2[2] * p.sin(),
            x2[1],
            -x2[0] * p.sin() + x2[2] * p.cos(),
        ]
    }

    #[test]
    fn the_rotation_is_the_papers_when_yaw_or_pitch_deviation_is_zero() {
        let v = [-1.0, 0.5, 0.25];
        let ours = |deviation: Deviation| -> [f64; 3] {
            (deviation.rotation(0.0) * Vector3::from(v)).into()
        };
        for deviation in [
            Deviation {
                roll_rad: 0.4,
                pitch_rad: -0.7,
                yaw_rad: 0.0,
            },
            Deviation {
                roll_rad: 0.4,
                pitch_rad: 0.0,
                yaw_rad: 1.1,
            },
        ] {
            assert_close(ours(deviation), paper_order(&deviation, v));
        }
        // Both: the left worker of the arc swung 75° left passes abeam, and
        // the paper's order lowers it for a positive pitch; ours lifts it.
        let vd = shape::<3>(Shape::Cruiser(CruiserShape::default()));
        let both = Deviation {
            roll_rad: 0.0,
            pitch_rad: 0.5,
            yaw_rad: -75f64.to_radians(),
        };
        assert!(paper_order(&both, vd[0])[2] < 0.0);
        let lifted: [f64; 3] = (both.rotation(0.0) * Vector3::from(vd[0])).into();
        assert!(lifted[2] > 0.0);
    }

    #[test]
    fn pitch_alone_sets_the_height_and_yaw_alone_the_swing() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let vd = shape::<8>(Shape::Cruiser(CruiserShape {
            distance_m: 2.0,
            spread_rad: PI,
        }));
        for _ in 0..200 {
            let pitch_rad = uniform(&mut rng, 0.05, 1.5);
            let yaw_rad = uniform(&mut rng, -PI, PI);
            let leader = HeadingFrame {
                origin: [1.0, 2.0, 3.0],
                yaw_rad: uniform(&mut rng, -PI, PI),
            };
            let pitched = Deviation {
                roll_rad: 0.0,
                pitch_rad,
                yaw_rad: 0.0,
            };
            let both = Deviation { yaw_rad, ..pitched };
            let a = place(&leader, &pitched, &vd);
            let b = place(&leader, &both, &vd);
            for ((v, a), b) in vd.iter().zip(a).zip(b) {
                let (a, b) = (leader.to_local(a), leader.to_local(b));
                // Lifted if behind (the arc's ends are abeam), whatever the yaw.
                assert!(a[2] > 0.0 || v[0].abs() < 1e-12, "{v:?}");
                assert!((a[2] - b[2]).abs() < 1e-12);
                // The yaw turns the horizontal part about the leader.
                let angle = b[1].atan2(b[0]) - a[1].atan2(a[0]);
                assert!(crate::wrap_angle(angle - yaw_rad).abs() < 1e-9);
            }
        }
    }

    #[test]
    #[should_panic(expected = "one desired position per displacement")]
    fn mismatched_buffers_panic() {
        desired_positions(
            &HeadingFrame::default(),
            &Deviation::ZERO,
            &[[0.0; 3]; 2],
            &mut [[0.0; 3]; 3],
        );
    }
}

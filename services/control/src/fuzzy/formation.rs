//! The leader's fuzzy systems of quadral-fuzzy-formation §III-A: position
//! control (Tables 1–2) and obstacle avoidance (Table 3), both with product
//! inference and center-average defuzzification as §III states. (Its §II also
//! cites min/max/centroid "as recommended by" its ref. 32; §III is the specific one.)
//!
//! The paper prints the sets but not the rule bases, which it shows only as
//! the surfaces of Figs. 4–5. The rule tables below, `[row term][column term]`
//! → output term, 0-based (0 is A1), are ours, drawn from the text; each says
//! what it encodes.
//!
//! Frames (REP 103): `δa` is the bearing of the goal minus the heading,
//! wrapped, counter-clockwise positive (Algorithm 1, reading lines 7–8 inside
//! the `if` of line 5, the only reading that gives a consistent sign), and
//! `δz = D_p(z) − R_p(z)` (eq. 3). `δy`, `δz` of an obstacle are its offset
//! in the leader's body frame (FLU): Table 3's "Right" is `δy < 0`.
//!
//! The worker systems of §III-B are not built: the paper gives their sets only
//! as "the same as Fig. 4" on rescaled universes without saying how the sets
//! scale, and only two example rules per output, one of which (`δz ∈ A1 ⇒
//! v_z ∈ A5`) contradicts eq. 3 and the stated sign of `v_z`.

use super::{FuzzySystem, Inference, Membership, Variable};

const A: &[&str] = &["A1", "A2", "A3", "A4", "A5"];

/// One variable of Tables 1–3: its universe and its eq. (1) sets
/// `[a, b, c, d]`, in term order.
struct SetTable {
    name: &'static str,
    range: (f64, f64),
    terms: &'static [&'static str],
    sets: &'static [[f64; 4]],
}

impl SetTable {
    fn variable(&self) -> Variable {
        let (min, max) = self.range;
        self.sets.iter().zip(self.terms).fold(
            Variable::new(self.name, min, max),
            |variable, (&[a, b, c, d], &term)| {
                variable.term(term, Membership::trapezoid(a, b, c, d))
            },
        )
    }
}

/// Table 1, δe [m].
const DISTANCE: SetTable = SetTable {
    name: "distance",
    range: (0.0, 20.0),
    terms: A,
    sets: &[
        [0.0, 0.0, 1.0, 2.0],
        [1.0, 2.0, 2.0, 3.0],
        [2.0, 3.0, 3.0, 5.0],
        [3.0, 5.0, 20.0, 20.0],
    ],
};
/// Table 1, δa [deg]. A2 is printed `(90, 50, 50, 0)`, which violates
/// `a ≤ b ≤ c ≤ d`: its signs were lost, it mirrors A4.
const BEARING_ERROR: SetTable = SetTable {
    name: "bearing_error",
    range: (-180.0, 180.0),
    terms: A,
    sets: &[
        [-180.0, -180.0, -100.0, -50.0],
        [-90.0, -50.0, -50.0, 0.0],
        [-50.0, 0.0, 0.0, 50.0],
        [0.0, 50.0, 50.0, 90.0],
        [50.0, 100.0, 180.0, 180.0],
    ],
};
/// Table 1, δz [m].
const HEIGHT_ERROR: SetTable = SetTable {
    name: "height_error",
    range: (-20.0, 20.0),
    terms: A,
    sets: &[
        [-20.0, -20.0, -5.0, -2.0],
        [-4.0, -2.0, -2.0, 0.0],
        [-2.0, 0.0, 0.0, 2.0],
        [0.0, 2.0, 2.0, 4.0],
        [2.0, 5.0, 20.0, 20.0],
    ],
};
/// Table 2, v_x [m/s], as printed (A4's `b = 0.355` included).
const FORWARD_SPEED: SetTable = SetTable {
    name: "forward_speed",
    range: (0.0, 1.0),
    terms: A,
    sets: &[
        [-0.15, -0.05, 0.05, 0.15],
        [0.05, 0.15, 0.15, 0.25],
        [0.15, 0.25, 0.25, 0.35],
        [0.25, 0.355, 1.0, 1.5],
    ],
};
/// Table 2, ω_z [rad/s].
const TURN_RATE: SetTable = SetTable {
    name: "turn_rate",
    range: (-1.0, 1.0),
    terms: A,
    sets: &[
        [-1.5, -1.0, -0.75, -0.375],
        [-0.625, -0.375, -0.375, 0.0],
        [-0.375, 0.0, 0.0, 0.375],
        [0.0, 0.375, 0.375, 0.625],
        [0.375, 0.625, 1.0, 1.5],
    ],
};
/// Table 2, v_z [m/s].
const CLIMB_RATE: SetTable = SetTable {
    name: "climb_rate",
    range: (-1.0, 1.0),
    terms: A,
    sets: &[
        [-1.5, -1.0, -0.35, -0.2],
        [-0.4, -0.2, -0.2, 0.0],
        [-0.2, 0.0, 0.0, 0.2],
        [0.0, 0.2, 0.2, 0.4],
        [0.2, 0.4, 1.0, 1.5],
    ],
};

/// v_x over `[δe][δa]`: speed grows with distance when aligned, one set slower
/// at ±50°, and stops at large angles ("the drone must first correct its
/// orientation", §III-A.1).
pub const FORWARD_SPEED_RULES: [[usize; 5]; 4] = [
    [0, 0, 0, 0, 0],
    [0, 0, 1, 0, 0],
    [0, 1, 2, 1, 0],
    [0, 2, 3, 2, 0],
];
/// ω_z over `[δe][δa]`: turn towards the goal, gently once within ~1 m.
pub const TURN_RATE_RULES: [[usize; 5]; 4] = [
    [1, 1, 2, 3, 3],
    [0, 1, 2, 3, 4],
    [0, 1, 2, 3, 4],
    [0, 1, 2, 3, 4],
];
/// v_z over `[δe][δz]`: climb towards the goal, gently once within ~1 m.
pub const CLIMB_RATE_RULES: [[usize; 5]; 4] = TURN_RATE_RULES;

/// The leader's position control (§III-A.1): inputs `[δe m, δa deg, δz m]`,
/// outputs `[v_x m/s, ω_z rad/s, v_z m/s]`, three rule bases (60 rules).
pub fn leader_position() -> FuzzySystem {
    FuzzySystem::builder(Inference::PRODUCT_CENTER_AVERAGE)
        .input(DISTANCE.variable())
        .input(BEARING_ERROR.variable())
        .input(HEIGHT_ERROR.variable())
        .output(FORWARD_SPEED.variable())
        .output(TURN_RATE.variable())
        .output(CLIMB_RATE.variable())
        .rule_table(&[0, 1], 0, FORWARD_SPEED_RULES.as_flattened())
        .rule_table(&[0, 1], 1, TURN_RATE_RULES.as_flattened())
        .rule_table(&[0, 2], 2, CLIMB_RATE_RULES.as_flattened())
        .build()
        .expect("Tables 1-2 form a valid system")
}

/// Table 3, δe of the closest obstacle [m] on `[0, 5]`. As printed the sets
/// span `[−2.5, 2.5]` (Close is 0 on all of `[0, 5]`); evidently they were laid
/// out on a centred universe, so we shift them by +2.5 m onto the stated one.
const OBSTACLE_DISTANCE: SetTable = SetTable {
    name: "distance",
    range: (0.0, 5.0),
    terms: &["close", "far", "so_far"],
    sets: &shifted(
        [
            [-2.5, -2.0, -0.2, 0.0],
            [-0.2, 0.0, 0.0, 0.2],
            [0.0, 0.2, 2.0, 2.5],
        ],
        2.5,
    ),
};
/// Table 3, δy [m], as printed.
const OBSTACLE_LATERAL: SetTable = SetTable {
    name: "lateral_offset",
    range: (-2.0, 2.0),
    terms: &["right", "face", "left"],
    sets: &[
        [-2.5, -2.0, -0.8, 0.0],
        [-0.8, 0.0, 0.0, 0.8],
        [0.0, 0.8, 2.0, 2.5],
    ],
};
/// Table 3, δz [m] on `[−2, 2]`. As printed Front peaks at the top edge (2 m)
/// and Above lies beyond it; shifted by −2 m, Front is level with the leader
/// and Below/Above nearly mirror each other.
const OBSTACLE_VERTICAL: SetTable = SetTable {
    name: "vertical_offset",
    range: (-2.0, 2.0),
    terms: &["below", "front", "above"],
    sets: &shifted(
        [
            [-1.5, -1.0, 0.5, 2.0],
            [0.5, 2.0, 2.0, 3.5],
            [2.0, 3.5, 5.5, 6.0],
        ],
        -2.0,
    ),
};
/// Table 3, the linear velocities v_y, v_z [m/s]. The paper gives no universe;
/// we use v_z's `[−1, 1]` of Table 2 (it only sets the no-rule-fired output).
const DODGE_SPEED_SETS: &[[f64; 4]] = &[
    [-1.5, -1.3, -0.6, -0.3],
    [-0.6, -0.3, -0.3, 0.0],
    [-0.3, 0.0, 0.0, 0.3],
    [0.0, 0.3, 0.3, 0.6],
    [0.3, 0.6, 1.3, 1.5],
];
const LATERAL_SPEED: SetTable = SetTable {
    name: "lateral_speed",
    range: (-1.0, 1.0),
    terms: A,
    sets: DODGE_SPEED_SETS,
};
const VERTICAL_SPEED: SetTable = SetTable {
    name: "vertical_speed",
    ..LATERAL_SPEED
};

/// v_y over `[δe][δy]`: slide away from a close obstacle, fast and to the left
/// when it is dead ahead; gently left when it is far and dead ahead; not at
/// all when it is so far.
pub const DODGE_LATERAL_RULES: [[usize; 3]; 3] = [[3, 4, 1], [2, 3, 2], [2, 2, 2]];
/// v_z over `[δe][δz]`: the same vertically, climbing over an obstacle level
/// with the leader.
pub const DODGE_VERTICAL_RULES: [[usize; 3]; 3] = DODGE_LATERAL_RULES;

/// The leader's obstacle avoidance (§III-A.2, Table 3): inputs
/// `[δe m, δy m, δz m]` of the closest obstacle, outputs `[v_y m/s, v_z m/s]`.
pub fn leader_obstacle_avoidance() -> FuzzySystem {
    FuzzySystem::builder(Inference::PRODUCT_CENTER_AVERAGE)
        .input(OBSTACLE_DISTANCE.variable())
        .input(OBSTACLE_LATERAL.variable())
        .input(OBSTACLE_VERTICAL.variable())
        .output(LATERAL_SPEED.variable())
        .output(VERTICAL_SPEED.variable())
        .rule_table(&[0, 1], 0, DODGE_LATERAL_RULES.as_flattened())
        .rule_table(&[0, 2], 1, DODGE_VERTICAL_RULES.as_flattened())
        .build()
        .expect("Table 3 forms a valid system")
}

const fn shifted<const N: usize>(mut sets: [[f64; 4]; N], offset: f64) -> [[f64; 4]; N] {
    let mut set = 0;
    while set < N {
        let mut point = 0;
        while point < 4 {
            sets[set][point] += offset;
            point += 1;
        }
        set += 1;
    }
    sets
}

#[cfg(test)]
mod tests {
    use super::*;

    fn evaluate<const N: usize>(system: &mut FuzzySystem, inputs: [f64; 3]) -> [f64; N] {
        let mut outputs = [0.0; N];
        system.evaluate(&inputs, &mut outputs).unwrap();
        outputs
    }

    #[test]
    fn every_input_value_fires_some_set() {
        for system in [leader_position(), leader_obstacle_avoidance()] {
            for input in system.inputs() {
                let (min, max) = input.range();
                for step in 0..=200 {
                    let x = min + (max - min) * step as f64 / 200.0;
                    let total: f64 = input.terms().iter().map(|t| t.membership.degree(x)).sum();
                    // Table 3's shifted δe is 0 at contact and at 5 m.
                    let edge = input.name() == "distance" && (x == 0.0 || x == 5.0);
                    assert!(total > 0.0 || edge, "{}: {x}", input.name());
                }
            }
        }
    }

    #[test]
    fn leader_turns_and_climbs_towards_the_goal_and_slows_when_misaligned() {
        let mut leader = leader_position();
        let [vx, wz, vz] = evaluate(&mut leader, [10.0, 0.0, 0.0]);
        assert!(vx > 0.5 && wz.abs() < 1e-12 && vz.abs() < 1e-12);
        let [misaligned, left, _] = evaluate(&mut leader, [10.0, 70.0, 0.0]);
        assert!(misaligned < vx && left > 0.0);
        let [stopped, right, _] = evaluate(&mut leader, [10.0, -150.0, 0.0]);
        assert!(stopped.abs() < 1e-12 && right < -0.5);
        let [_, _, up] = evaluate(&mut leader, [10.0, 0.0, 3.0]);
        let [_, _, down] = evaluate(&mut leader, [10.0, 0.0, -3.0]);
        assert!(up > 0.0 && down < 0.0);
    }

    #[test]
    fn leader_dodges_away_from_a_close_obstacle() {
        let mut avoid = leader_obstacle_avoidance();
        let [left, up] = evaluate(&mut avoid, [1.0, 0.0, 0.0]);
        assert!(left > 0.5 && up > 0.5, "{left} {up}");
        let [from_left, from_above] = evaluate(&mut avoid, [1.0, 1.5, 1.5]);
        assert!(from_left < 0.0 && from_above < 0.0);
        let [idle_y, idle_z] = evaluate(&mut avoid, [4.0, 0.3, -0.4]);
        assert!(idle_y.abs() < 1e-12 && idle_z.abs() < 1e-12);
    }
}

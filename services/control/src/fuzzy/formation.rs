//! The fuzzy systems of quadral-fuzzy-formation §III, all with product
//! inference and center-average defuzzification as §III states. (Its §II also
//! cites min/max/centroid "as recommended by" its ref. 32; §III is the specific one.)
//!
//! * the leader's position control (Tables 1–2) and obstacle avoidance
//!   (Table 3), §III-A: [`leader_position`], [`leader_obstacle_avoidance`];
//! * the workers' three independent position controllers, §III-B:
//!   [`worker_forward_speed`], [`worker_climb_rate`], [`worker_turn_rate`];
//! * the self-preservation possibility systems, §III-C:
//!   [`self_preservation_linear`], [`self_preservation_angular`];
//! * the formation's deviation from obstacles, §III-D.3:
//!   [`formation_deviation`].
//!
//! The paper prints the sets but not the rule bases, which it shows only as
//! the surfaces of Figs. 4, 5, 8 and 13 and a few example rules. The rule
//! tables below, `[row term][column term]` → output term, 0-based (0 is A1),
//! are ours, drawn from the text; each says what it encodes.
//!
//! Frames (REP 103): `δa` is the bearing of the goal minus the heading,
//! wrapped, counter-clockwise positive (Algorithm 1, reading lines 7–8 inside
//! the `if` of line 5, the only reading that gives a consistent sign; see
//! [`crate::formation::errors`]), and `δz = D_p(z) − R_p(z)` (eq. 3). `δy`,
//! `δz` of an obstacle are its offset in the leader's body frame (FLU):
//! Table 3's "Right" is `δy < 0`.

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

    /// The same sets stretched linearly onto `factor` × the universe (every
    /// breakpoint times `factor`): the workers' "same sets" on "expanded" or
    /// "narrowed" universes of §III-B.
    fn scaled_variable(&self, factor: f64) -> Variable {
        let (min, max) = self.range;
        self.sets.iter().zip(self.terms).fold(
            Variable::new(self.name, factor * min, factor * max),
            |variable, (&set, &term)| {
                let [a, b, c, d] = set.map(|point| factor * point);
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
/// v_z over `[δe][δz]`: climb away from a close obstacle below, descend from
/// one above; none for one level with the leader, which the lateral rules
/// dodge (climbing over it too would send the formation over every column
/// and wall it meets, and out of any passage between walls).
pub const DODGE_VERTICAL_RULES: [[usize; 3]; 3] = [[3, 2, 1], [2, 2, 2], [2, 2, 2]];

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

/// δe → v_x of the worker (§III-B): "if very close (A1) then very slow (A1)",
/// "if far (A3) then fast (A3)"; one output set per distance set.
pub const WORKER_FORWARD_RULES: [usize; 4] = [0, 1, 2, 3];
/// δz → v_z of the worker (§III-B), one output set per height-error set, so
/// that it climbs towards its desired height. The paper's example "very down
/// (δz ∈ A1) ⇒ positive and very fast (v_z ∈ A5)" holds only for δz = own −
/// desired height; with eq. 3's δz = desired − own (A1: the desired point far
/// below) the same intent is A1 ⇒ A1, descend fast. Its other example, A3 ⇒
/// A3, holds either way.
pub const WORKER_CLIMB_RULES: [usize; 5] = [0, 1, 2, 3, 4];
/// δa → ω_z of the worker (§III-B), one output set per bearing-error set, so
/// that it turns towards its desired position. The paper's example "very high
/// and positive (A5) ⇒ very fast to the right (ω_z ∈ A1)" (its antecedent
/// printed as δz, a typo for the angular error δa) is the turn towards
/// the point in a clockwise-positive reading of δa; with δa and ω_z both
/// counter-clockwise (REP 103), the point on the left (A5) needs the fast
/// left turn A5. A3 ⇒ A3 holds either way.
pub const WORKER_TURN_RULES: [usize; 5] = [0, 1, 2, 3, 4];

/// Table 1 δe on the worker's `[0, 1]` m (§III-B: "narrowed" from `[0, 20]`),
/// every breakpoint scaled by 1/20.
const WORKER_DISTANCE_SCALE: f64 = 1.0 / 20.0;
/// Table 1 δz on the worker's `[−5, 5]` m, scaled by 1/4.
const WORKER_HEIGHT_SCALE: f64 = 5.0 / 20.0;
/// Table 2 v_z and ω_z on the worker's `[−4, 4]` ("expanded" from `[−1, 1]`).
const WORKER_RATE_SCALE: f64 = 4.0;

/// The worker's forward speed (§III-B, Fig. 6): input δe [m] on `[0, 1]`,
/// output v_x [m/s] on `[0, 1]`. The sets are those of Tables 1–2 ("the same
/// given in Figure 4") stretched linearly onto the worker's universes: δe's
/// by 1/20 (A1 up to 5 cm, A4 from 25 cm on), v_x's unchanged (at most
/// 0.6775 m/s, the centre of A4). v_x is 0 within 5 cm (A1 alone, centred on
/// 0): there the worker stops.
pub fn worker_forward_speed() -> FuzzySystem {
    FuzzySystem::builder(Inference::PRODUCT_CENTER_AVERAGE)
        .input(DISTANCE.scaled_variable(WORKER_DISTANCE_SCALE))
        .output(FORWARD_SPEED.variable())
        .rule_table(&[0], 0, &WORKER_FORWARD_RULES)
        .build()
        .expect("Tables 1-2 form a valid system")
}

/// The worker's climb rate (§III-B): input δz [m] on `[−5, 5]` (Table 1's
/// sets × 1/4), output v_z [m/s] on `[−4, 4]` (Table 2's × 4).
pub fn worker_climb_rate() -> FuzzySystem {
    FuzzySystem::builder(Inference::PRODUCT_CENTER_AVERAGE)
        .input(HEIGHT_ERROR.scaled_variable(WORKER_HEIGHT_SCALE))
        .output(CLIMB_RATE.scaled_variable(WORKER_RATE_SCALE))
        .rule_table(&[0], 0, &WORKER_CLIMB_RULES)
        .build()
        .expect("Tables 1-2 form a valid system")
}

/// The worker's turn rate (§III-B): input δa [deg] on `[−180, 180]` (Table 1
/// as is), output ω_z [rad/s] on `[−4, 4]` (Table 2's sets × 4).
pub fn worker_turn_rate() -> FuzzySystem {
    FuzzySystem::builder(Inference::PRODUCT_CENTER_AVERAGE)
        .input(BEARING_ERROR.variable())
        .output(TURN_RATE.scaled_variable(WORKER_RATE_SCALE))
        .rule_table(&[0], 0, &WORKER_TURN_RULES)
        .build()
        .expect("Tables 1-2 form a valid system")
}

/// The self-preservation possibility degree (§III-C) on `[0, 1]`: very low,
/// low, high, very high. The paper names the terms but gives no sets: four
/// equally spaced triangles (centres 0, ⅓, ⅔, 1).
const POSSIBILITY_TERMS: &[&str] = &["VL", "L", "H", "VH"];
const VL: usize = 0;
const L: usize = 1;
const H: usize = 2;
const VH: usize = 3;

/// Self-preservation's linear velocity v_x [m/s] on `[−1, 1]`: "the input
/// membership sets are the same given above ... linear velocity [is] given in
/// Figure 5.D", i.e. Table 3's linear-velocity sets, on the stated universe.
const SELF_FORWARD_SPEED: SetTable = SetTable {
    name: "forward_speed",
    ..LATERAL_SPEED
};

/// Possibility of reaching a point by moving along x, over `[δa][v_x]`, for a
/// point at "close" distance: fast forward (v_x A5) reaches the front (δa A3)
/// very likely, the front sides (A2, A4, around ±50°) likely; forward (A4)
/// one degree less; backward (A2, A1) reaches what is behind (δa A1, A5,
/// beyond ±100°) likely, fast backward very likely; hovering (A3) reaches
/// nothing by linear motion.
pub const LINEAR_CLOSE_RULES: [[usize; 5]; 5] = [
    [VH, H, VL, VL, VL],
    [VL, VL, VL, L, H],
    [VL, VL, VL, H, VH],
    [VL, VL, VL, L, H],
    [VH, H, VL, VL, VL],
];
/// Possibility of reaching a point by turning, over `[δa][ω_z]`, for a point
/// at "close" distance: "a high left angular error has a higher degree of
/// possibility if the angular velocity is high on the left" (§III-C). Fast
/// left (ω_z A5) brings the front-left (δa A4) ahead very likely, the far
/// left (A5) likely; left (A4) one degree less; any turn leaves the front (A3)
/// low; no turn (A3) adds nothing; mirrored for the right. Table 2's ω_z sets
/// are not symmetric (A1 is 1 on `[−1, −0.75]`, A5 on `[0.625, 1]`), so
/// neither is the surface.
pub const ANGULAR_CLOSE_RULES: [[usize; 5]; 5] = [
    [H, L, VL, VL, VL],
    [VH, H, VL, VL, VL],
    [L, L, VL, L, L],
    [VL, VL, VL, H, VH],
    [VL, VL, VL, L, H],
];

/// A full `[δe][δa][velocity]` table from the "close" one: a "far" point is one
/// degree less possible, a "so far" one very low.
const fn by_distance(close: [[usize; 5]; 5]) -> [[[usize; 5]; 5]; 3] {
    let mut table = [[[VL; 5]; 5]; 3];
    let mut row = 0;
    while row < 5 {
        let mut column = 0;
        while column < 5 {
            let degree = close[row][column];
            table[0][row][column] = degree;
            table[1][row][column] = degree.saturating_sub(1);
            column += 1;
        }
        row += 1;
    }
    table
}

/// [`LINEAR_CLOSE_RULES`] over Table 3's δe: `[δe][δa][v_x]`.
pub const LINEAR_RULES: [[[usize; 5]; 5]; 3] = by_distance(LINEAR_CLOSE_RULES);
/// [`ANGULAR_CLOSE_RULES`] over Table 3's δe: `[δe][δa][ω_z]`.
pub const ANGULAR_RULES: [[[usize; 5]; 5]; 3] = by_distance(ANGULAR_CLOSE_RULES);

/// Self-preservation's fuzzy linear motion system (§III-C, Fig. 8.A–B):
/// inputs `[δe m, δa deg, v_x m/s]` of a point `P` of the security cube, the
/// drone's forward speed on `[−1, 1]`; output the possibility of the drone
/// moving towards `P` on `[0, 1]`. Sets: δe of Table 3 (Fig. 5.D), δa of
/// Table 1 (Fig. 4), v_x of Table 3's linear velocities (Fig. 5.D); no
/// universe differs, none is rescaled. 75 rules.
pub fn self_preservation_linear() -> FuzzySystem {
    FuzzySystem::builder(Inference::PRODUCT_CENTER_AVERAGE)
        .input(OBSTACLE_DISTANCE.variable())
        .input(BEARING_ERROR.variable())
        .input(SELF_FORWARD_SPEED.variable())
        .output(Variable::uniform(
            "possibility",
            0.0,
            1.0,
            POSSIBILITY_TERMS,
        ))
        .rule_table(&[0, 1, 2], 0, LINEAR_RULES.as_flattened().as_flattened())
        .build()
        .expect("Tables 1 and 3 form a valid system")
}

/// Self-preservation's fuzzy angular motion system (§III-C, Fig. 8.C–D):
/// inputs `[δe m, δa deg, ω_z rad/s]` (δe of Table 3, δa of Table 1, ω_z of
/// Table 2 on its own `[−1, 1]`: "angular velocity [is] given in Figure 4"),
/// output the possibility on `[0, 1]`. 75 rules.
pub fn self_preservation_angular() -> FuzzySystem {
    FuzzySystem::builder(Inference::PRODUCT_CENTER_AVERAGE)
        .input(OBSTACLE_DISTANCE.variable())
        .input(BEARING_ERROR.variable())
        .input(TURN_RATE.variable())
        .output(Variable::uniform(
            "possibility",
            0.0,
            1.0,
            POSSIBILITY_TERMS,
        ))
        .rule_table(&[0, 1, 2], 0, ANGULAR_RULES.as_flattened().as_flattened())
        .build()
        .expect("Tables 1-3 form a valid system")
}

/// δyaw over `[δe][δy]` (Right, Face, Left). A positive δyaw swings the
/// workers behind the leader to its right (§III-D.3; counter-clockwise about
/// z, [`crate::formation::geometry`]), so an obstacle on the left gives
/// δyaw > 0 and one on the right δyaw < 0: the formation swings away from it.
/// One dead ahead is passed on the left by the leader
/// ([`DODGE_LATERAL_RULES`]), so it ends on the leader's right and the
/// formation swings left, after it. Close: 75°; Far: 75° for an obstacle dead
/// ahead only; So far: none ("the closer the obstacle, the higher the angular
/// deviation"). ±150° (A1, A5) is not used: it would carry the workers behind
/// the leader past its side to ahead of it, towards the obstacle.
pub const YAW_DEVIATION_RULES: [[usize; 3]; 3] = [[1, 1, 3], [2, 1, 2], [2, 2, 2]];
/// δpitch over `[δe][δz]` (Below, Front, Above). A positive δpitch lifts the
/// workers behind the leader, so a close obstacle below gives δpitch > 0 and
/// one above δpitch < 0, 75°; one level with the leader is left to δyaw (the
/// leader dodges it sideways, [`DODGE_VERTICAL_RULES`]).
pub const PITCH_DEVIATION_RULES: [[usize; 3]; 3] = [[3, 2, 1], [2, 2, 2], [2, 2, 2]];

/// The deviation-obstacles system of the formation (§III-D.3, Fig. 13):
/// inputs `[δe m, δy m, δz m]` of the closest obstacle with the universes
/// and sets of Table 3 (as [`leader_obstacle_avoidance`]), outputs
/// `[δyaw deg, δpitch deg]` on `[−150°, 150°]` with five equally spaced
/// triangles A1..A5 (centres −150°, −75°, 0°, 75°, 150°).
pub fn formation_deviation() -> FuzzySystem {
    let deviation = |name| Variable::uniform(name, -150.0, 150.0, A);
    FuzzySystem::builder(Inference::PRODUCT_CENTER_AVERAGE)
        .input(OBSTACLE_DISTANCE.variable())
        .input(OBSTACLE_LATERAL.variable())
        .input(OBSTACLE_VERTICAL.variable())
        .output(deviation("yaw_deviation_deg"))
        .output(deviation("pitch_deviation_deg"))
        .rule_table(&[0, 1], 0, YAW_DEVIATION_RULES.as_flattened())
        .rule_table(&[0, 2], 1, PITCH_DEVIATION_RULES.as_flattened())
        .build()
        .expect("Table 3 and the deviation sets form a valid system")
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

    fn evaluate_one(system: &mut FuzzySystem, inputs: &[f64]) -> f64 {
        let mut output = [0.0];
        system.evaluate(inputs, &mut output).unwrap();
        output[0]
    }

    #[test]
    fn every_input_value_fires_some_set() {
        for system in [
            leader_position(),
            leader_obstacle_avoidance(),
            worker_forward_speed(),
            worker_climb_rate(),
            worker_turn_rate(),
            self_preservation_linear(),
            self_preservation_angular(),
            formation_deviation(),
        ] {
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
        let [left, level] = evaluate(&mut avoid, [1.0, 0.0, 0.0]);
        assert!(left > 0.5 && level.abs() < 1e-12, "{left} {level}");
        let [from_left, from_above] = evaluate(&mut avoid, [1.0, 1.5, 1.5]);
        assert!(from_left < 0.0 && from_above < 0.0);
        let [_, from_below] = evaluate(&mut avoid, [1.0, 0.0, -1.5]);
        assert!(from_below > 0.0);
        let [idle_y, idle_z] = evaluate(&mut avoid, [4.0, 0.3, -0.4]);
        assert!(idle_y.abs() < 1e-12 && idle_z.abs() < 1e-12);
    }

    #[test]
    fn worker_sets_are_tables_1_2_stretched_onto_the_worker_universes() {
        let assert_set = |variable: &Variable, term: usize, expected: [f64; 4]| {
            let Membership::Trapezoid { a, b, c, d } = variable.terms()[term].membership else {
                panic!("a trapezoid");
            };
            for (got, want) in [a, b, c, d].into_iter().zip(expected) {
                assert!(
                    (got - want).abs() < 1e-12,
                    "{}: {got} vs {want}",
                    variable.name()
                );
            }
        };
        let (forward, climb, turn) = (
            worker_forward_speed(),
            worker_climb_rate(),
            worker_turn_rate(),
        );
        assert_eq!(forward.inputs()[0].range(), (0.0, 1.0));
        assert_set(&forward.inputs()[0], 3, [0.15, 0.25, 1.0, 1.0]);
        assert_eq!(forward.outputs()[0], FORWARD_SPEED.variable());
        assert_eq!(climb.inputs()[0].range(), (-5.0, 5.0));
        assert_set(&climb.inputs()[0], 0, [-5.0, -5.0, -1.25, -0.5]);
        assert_eq!(climb.outputs()[0].range(), (-4.0, 4.0));
        assert_set(&climb.outputs()[0], 0, [-6.0, -4.0, -1.4, -0.8]);
        assert_eq!(turn.inputs()[0], BEARING_ERROR.variable());
        assert_eq!(turn.outputs()[0].range(), (-4.0, 4.0));
        assert_set(&turn.outputs()[0], 4, [1.5, 2.5, 4.0, 6.0]);
    }

    #[test]
    fn worker_speeds_up_with_distance_and_climbs_and_turns_towards_the_goal() {
        let mut forward = worker_forward_speed();
        let mut climb = worker_climb_rate();
        let mut turn = worker_turn_rate();
        assert_eq!(evaluate_one(&mut forward, &[0.0]), 0.0);
        assert_eq!(evaluate_one(&mut forward, &[1.0]), 0.6775);
        let mut previous = 0.0;
        for step in 0..=100 {
            let x = f64::from(step) / 100.0;
            let vx = evaluate_one(&mut forward, &[x]);
            assert!(vx >= previous, "δe {x}: {vx} < {previous}");
            previous = vx;
            let (dz, da) = (10.0 * x - 5.0, 360.0 * x - 180.0);
            let vz = evaluate_one(&mut climb, &[dz]);
            let wz = evaluate_one(&mut turn, &[da]);
            assert!(
                vz * dz > 0.0 || (dz.abs() < 1e-12 && vz.abs() < 1e-12),
                "δz {dz}: {vz}"
            );
            assert!(
                wz * da > 0.0 || (da.abs() < 1e-12 && wz.abs() < 1e-12),
                "δa {da}: {wz}"
            );
        }
        assert_eq!(evaluate_one(&mut climb, &[-5.0]), -2.7);
        assert_eq!(evaluate_one(&mut turn, &[180.0]), 3.25);
    }

    #[test]
    fn linear_possibility_follows_the_direction_of_motion() {
        let mut linear = self_preservation_linear();
        let mut at =
            |distance, bearing, speed| evaluate_one(&mut linear, &[distance, bearing, speed]);
        assert_eq!(at(1.0, 0.0, 1.0), 1.0, "fast forward, dead ahead");
        assert!((at(1.0, 50.0, 1.0) - 2.0 / 3.0).abs() < 1e-12, "front left");
        assert_eq!(at(1.0, 180.0, 1.0), 0.0, "behind");
        assert_eq!(at(1.0, 0.0, 0.0), 0.0, "hovering");
        assert_eq!(at(1.0, -150.0, -1.0), 1.0, "fast backward, behind");
        assert_eq!(at(1.0, 0.0, -1.0), 0.0);
        assert!(at(1.0, 0.0, 0.3) < at(1.0, 0.0, 1.0));
        assert!(at(2.5, 0.0, 1.0) < at(1.0, 0.0, 1.0), "far");
        assert_eq!(at(4.0, 0.0, 1.0), 0.0, "so far");
    }

    #[test]
    fn angular_possibility_follows_the_turn() {
        let mut angular = self_preservation_angular();
        let mut at = |bearing, rate| evaluate_one(&mut angular, &[1.0, bearing, rate]);
        assert_eq!(at(50.0, 1.0), 1.0, "fast left, front left");
        assert!(
            (at(150.0, 1.0) - 2.0 / 3.0).abs() < 1e-12,
            "fast left, far left"
        );
        assert_eq!(at(-50.0, 1.0), 0.0, "fast left, front right");
        assert_eq!(at(-50.0, -1.0), 1.0, "fast right, front right");
        assert_eq!(at(50.0, 0.0), 0.0, "no turn");
        assert!(at(50.0, 0.375) < at(50.0, 1.0));
    }

    #[test]
    fn formation_deviates_away_from_the_obstacle_more_when_closer() {
        let mut deviation = formation_deviation();
        let [from_left, _] = evaluate(&mut deviation, [1.0, 1.5, 0.0]);
        let [from_right, _] = evaluate(&mut deviation, [1.0, -1.5, 0.0]);
        let [ahead, level] = evaluate(&mut deviation, [1.0, 0.0, 0.0]);
        assert!(
            from_left > 0.0 && from_right < 0.0,
            "{from_left} {from_right}"
        );
        assert!(
            ahead < 0.0 && level.abs() < 1e-12,
            "ahead: swing left, after the leader, and no pitch for a level one"
        );
        let [_, from_above] = evaluate(&mut deviation, [1.0, 0.0, 1.5]);
        let [_, from_below] = evaluate(&mut deviation, [1.0, 0.0, -1.5]);
        assert!(from_above < 0.0 && from_below > 0.0);
        // Obstacles fully in one set (in between, sets of opposite sign mix).
        for offset in [-1.5, 0.0, 1.5] {
            let mut previous = [f64::INFINITY; 2];
            for step in 0..=45 {
                let distance = 0.5 + 0.1 * f64::from(step);
                let angles = evaluate(&mut deviation, [distance, offset, offset]).map(f64::abs);
                assert!(
                    angles[0] <= previous[0] && angles[1] <= previous[1],
                    "{distance} m {offset} m"
                );
                previous = angles;
            }
        }
        let [side_far, _] = evaluate(&mut deviation, [2.5, 1.5, 0.0]);
        assert!(side_far < from_left, "{side_far}");
        assert_eq!(evaluate(&mut deviation, [4.0, 0.0, 0.0]), [0.0, 0.0]);
    }
}

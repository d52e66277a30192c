#!/usr/bin/env python3
"""Golden values for the fuzzy engine of `services/control/src/fuzzy/`.

Builds the same systems as the Rust constructors in two reference libraries,
transcribed here from the papers independently of the Rust code, and writes
inputs -> outputs on grids (edges and corners included) plus seeded random
points, one CSV per system, next to this script:

* fuzzy_pd_xy.csv, fuzzy_pd_scaled.csv: the fuzzy PD of uav-ugv-leader-follower
  Table 3.2 (Mamdani min/max, centroid), X/Y ranges and a made-up set of ranges
  that checks the parameterisation. Columns `fuzzylite` (pyfuzzylite Centroid,
  midpoint rule, 1000 samples: the Rust engine's exact discretisation) and
  `skfuzzy` (scikit-fuzzy on a 6001-point output universe, piecewise-linear
  centroid: an independent discretisation).
* leader_position.csv, leader_obstacle_avoidance.csv: quadral-fuzzy-formation
  Tables 1-3 with product inference and center average (pyfuzzylite
  WeightedAverage over Constant terms at the set centres, grouped by sum).
* worker_forward_speed.csv, worker_climb_rate.csv, worker_turn_rate.csv: the
  workers' systems of §III-B, Tables 1-2 scaled onto their universes.
* self_preservation_linear.csv, self_preservation_angular.csv: §III-C.
* formation_deviation.csv: the deviation-obstacles system of §III-D.3.

The rule bases of quadral-fuzzy-formation are not printed in the paper:
FORWARD_RULES etc. repeat the Rust crate's design, so those files check the
engine and the transcription of the sets, not the rules.

Regenerate (from the repository root; scikit-fuzzy also needs scipy, networkx
and packaging):

    python3 -m pip install --user pyfuzzylite==8.0.6 scikit-fuzzy==0.5.0 \
        scipy networkx packaging
    python3 services/control/testdata/fuzzy/make_golden.py

Generated with pyfuzzylite 8.0.6, scikit-fuzzy 0.5.0, numpy 1.26.4, scipy
1.17.1 (the script checks the first two). pyfuzzylite is GPL-3: it only
produces these numbers, no code of it is vendored.
"""

import itertools
from pathlib import Path

import fuzzylite as fl
import numpy as np
import skfuzzy
import skfuzzy.control as ctrl

HERE = Path(__file__).resolve().parent
VERSIONS = {"pyfuzzylite": "8.0.6", "scikit-fuzzy": "0.5.0"}
CENTROID_RESOLUTION = 1000
RNG = np.random.default_rng(20261213)

# --- uav-ugv-leader-follower §3.6 -------------------------------------------

PD_TERMS = ["NL", "NM", "NS", "Z", "PS", "PM", "PL"]
# Table 3.2 as printed: one row per E-dot, one column per E.
TABLE_3_2 = """
NL: Z  PS PS PM PM PL PL
NM: NS Z  PS PS PM PL PL
NS: NS NS Z  PS PS PM PM
Z:  NM NS NS Z  PS PS PM
PS: NM NM NS NS Z  PS PS
PM: NL NL NM NS NS Z  PS
PL: NL NL NM NM NS NS Z
"""


def pd_rules():
    """(e term, e-dot term, output term) of the 49 rules.

    Table 3.2's command falls with E-dot (anti-damping if E-dot is the error
    rate), so its E-dot axis is read mirrored: the rate input e-dot is the
    table's -E-dot.
    """
    rows = {}
    for line in TABLE_3_2.strip().splitlines():
        label, cells = line.split(":")
        rows[label] = cells.split()
    mirror = dict(zip(PD_TERMS, reversed(PD_TERMS)))
    return [
        (e, rate, rows[mirror[rate]][PD_TERMS.index(e)])
        for e in PD_TERMS
        for rate in PD_TERMS
    ]


def uniform_triangles(r):
    """7 evenly spaced triangles on [-r, r], MATLAB style: the end triangles
    are centred on the edges and reach beyond them."""
    step = 2 * r / 6
    centres = [-r + k * step for k in range(7)]
    return [(c - step, c, c + step) for c in centres]


def pd_fuzzylite(ranges):
    def variable(cls, name, r, **extra):
        terms = [fl.Triangle(t, *abc) for t, abc in zip(PD_TERMS, uniform_triangles(r))]
        return cls(name=name, minimum=-r, maximum=r, terms=terms, **extra)

    engine = fl.Engine(
        name="fuzzy_pd",
        input_variables=[
            variable(fl.InputVariable, "error", ranges[0]),
            variable(fl.InputVariable, "error_rate", ranges[1]),
        ],
        output_variables=[
            variable(
                fl.OutputVariable,
                "command",
                ranges[2],
                aggregation=fl.Maximum(),
                defuzzifier=fl.Centroid(CENTROID_RESOLUTION),
                default_value=0.0,
            )
        ],
    )
    block = fl.RuleBlock(
        name="table_3_2",
        conjunction=fl.Minimum(),
        implication=fl.Minimum(),
        activation=fl.General(),
    )
    block.rules = [
        fl.Rule.create(f"if error is {e} and error_rate is {rate} then command is {u}", engine)
        for e, rate, u in pd_rules()
    ]
    engine.rule_blocks = [block]
    return engine


def pd_skfuzzy(ranges):
    """Input universes put every breakpoint and grid point on a sample, so only
    the output discretisation differs from the exact Mamdani result."""
    variables = []
    for cls, name, r, samples in [
        (ctrl.Antecedent, "error", ranges[0], 601),
        (ctrl.Antecedent, "error_rate", ranges[1], 601),
        (ctrl.Consequent, "command", ranges[2], 6001),
    ]:
        variable = cls(np.linspace(-r, r, samples), name)
        for term, abc in zip(PD_TERMS, uniform_triangles(r)):
            variable[term] = skfuzzy.trimf(variable.universe, list(abc))
        variables.append(variable)
    error, rate, command = variables
    rules = [ctrl.Rule(error[e] & rate[r], command[u]) for e, r, u in pd_rules()]
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))


def pd_golden(ranges, filename):
    e_max, rate_max, _ = ranges
    grid = [
        (e, rate)
        for e in np.linspace(-e_max, e_max, 9)
        for rate in np.linspace(-rate_max, rate_max, 9)
    ]
    # Random points on the skfuzzy input grids (multiples of r/300).
    random = RNG.integers(-300, 301, size=(40, 2)) / 300.0 * [e_max, rate_max]
    points = np.array(grid + [tuple(p) for p in random])

    engine = pd_fuzzylite(ranges)
    reference = evaluate_fuzzylite(engine, points)[:, 0]
    simulation = pd_skfuzzy(ranges)
    independent = []
    for e, rate in points:
        simulation.input["error"] = e
        simulation.input["error_rate"] = rate
        simulation.compute()
        independent.append(simulation.output["command"])
    write(
        filename,
        f"fuzzy_pd ranges ±{e_max} ±{rate_max} ±{ranges[2]}",
        ["error", "error_rate", "fuzzylite", "skfuzzy"],
        np.column_stack([points, reference, independent]),
    )


# --- quadral-fuzzy-formation §III-A ---------------------------------------

A = ["A1", "A2", "A3", "A4", "A5"]

# Table 1 (input sets [a, b, c, d] of eq. (1)); A2 of the angle is printed
# (90, 50, 50, 0) with its signs lost, it mirrors A4.
DISTANCE = (0, 20, [(0, 0, 1, 2), (1, 2, 2, 3), (2, 3, 3, 5), (3, 5, 20, 20)])
ANGLE = (-180, 180, [
    (-180, -180, -100, -50),
    (-90, -50, -50, 0),
    (-50, 0, 0, 50),
    (0, 50, 50, 90),
    (50, 100, 180, 180),
])  # fmt: skip
HEIGHT = (-20, 20, [
    (-20, -20, -5, -2),
    (-4, -2, -2, 0),
    (-2, 0, 0, 2),
    (0, 2, 2, 4),
    (2, 5, 20, 20),
])  # fmt: skip
# Table 2 (output sets).
FORWARD = (0, 1, [
    (-0.15, -0.05, 0.05, 0.15),
    (0.05, 0.15, 0.15, 0.25),
    (0.15, 0.25, 0.25, 0.35),
    (0.25, 0.355, 1, 1.5),
])  # fmt: skip
TURN = (-1, 1, [
    (-1.5, -1, -0.75, -0.375),
    (-0.625, -0.375, -0.375, 0),
    (-0.375, 0, 0, 0.375),
    (0, 0.375, 0.375, 0.625),
    (0.375, 0.625, 1, 1.5),
])  # fmt: skip
CLIMB = (-1, 1, [
    (-1.5, -1, -0.35, -0.2),
    (-0.4, -0.2, -0.2, 0),
    (-0.2, 0, 0, 0.2),
    (0, 0.2, 0.2, 0.4),
    (0.2, 0.4, 1, 1.5),
])  # fmt: skip
# The rule bases (not printed in the paper) of the Rust crate: 1-based set
# numbers, rows = distance set, columns = the second input's set.
FORWARD_RULES = ["11111", "11211", "12321", "13431"]
TURN_RULES = ["22344", "12345", "12345", "12345"]
CLIMB_RULES = TURN_RULES


def shift(sets, offset):
    return [tuple(p + offset for p in s) for s in sets]


# Table 3: δe printed on [-2.5, 2.5] and δz centred on 2 m, shifted onto their
# stated universes [0, 5] and [-2, 2]; δy as printed.
OBSTACLE_DISTANCE = (0, 5, shift([(-2.5, -2, -0.2, 0), (-0.2, 0, 0, 0.2), (0, 0.2, 2, 2.5)], 2.5))
OBSTACLE_LATERAL = (-2, 2, [(-2.5, -2, -0.8, 0), (-0.8, 0, 0, 0.8), (0, 0.8, 2, 2.5)])
OBSTACLE_VERTICAL = (-2, 2, shift([(-1.5, -1, 0.5, 2), (0.5, 2, 2, 3.5), (2, 3.5, 5.5, 6)], -2))
DODGE = (-1, 1, [
    (-1.5, -1.3, -0.6, -0.3),
    (-0.6, -0.3, -0.3, 0),
    (-0.3, 0, 0, 0.3),
    (0, 0.3, 0.3, 0.6),
    (0.3, 0.6, 1.3, 1.5),
])  # fmt: skip
DODGE_RULES = ["452", "343", "333"]
DODGE_VERTICAL_RULES = ["432", "333", "333"]


def center_average_engine(name, inputs, outputs, tables):
    """`tables`: (input names, output name, rule table). A rule table is
    indexed by the inputs' 0-based set numbers, outermost first, and holds
    1-based output set numbers (a string of digits for the innermost level)."""
    engine = fl.Engine(
        name=name,
        input_variables=[
            fl.InputVariable(
                name=var,
                minimum=lo,
                maximum=hi,
                terms=[fl.Trapezoid(t, *s) for t, s in zip(A, sets)],
            )
            for var, (lo, hi, sets) in inputs.items()
        ],
        output_variables=[
            fl.OutputVariable(
                name=var,
                minimum=lo,
                maximum=hi,
                aggregation=fl.UnboundedSum(),
                defuzzifier=fl.WeightedAverage(),
                default_value=0.5 * (lo + hi),
                # Center average: each set enters through its centre, the
                # middle of its plateau.
                terms=[fl.Constant(t, 0.5 * (s[1] + s[2])) for t, s in zip(A, sets)],
            )
            for var, (lo, hi, sets) in outputs.items()
        ],
    )
    block = fl.RuleBlock(name="rules", conjunction=fl.AlgebraicProduct(), activation=fl.General())
    block.rules = []
    for names, output, table in tables:
        variables = [engine.input_variable(n) for n in names]
        for sets in itertools.product(*(range(len(v.terms)) for v in variables)):
            cell = table
            for i in sets:
                cell = cell[i]
            antecedent = " and ".join(f"{v.name} is {v.terms[i].name}" for v, i in zip(variables, sets))
            consequent = engine.output_variable(output).terms[int(cell) - 1].name
            block.rules.append(
                fl.Rule.create(f"if {antecedent} then {output} is {consequent}", engine)
            )
    engine.rule_blocks = [block]
    return engine


def formation_golden(filename, engine, input_grids, cross=False):
    """The first input's grid crossed with the other inputs' grids zipped
    (each output depends on the first input and one other), or with `cross`
    all grids crossed (for rules over all inputs), plus random points."""
    first, *others = input_grids
    zipped = list(itertools.product(*others) if cross else zip(*others)) or [()]
    points = [(x, *rest) for x in first for rest in zipped]
    lows = [engine.input_variables[i].minimum for i in range(len(input_grids))]
    highs = [engine.input_variables[i].maximum for i in range(len(input_grids))]
    points = np.array(points + [tuple(p) for p in RNG.uniform(lows, highs, size=(60, len(lows)))])
    outputs = evaluate_fuzzylite(engine, points)
    write(
        filename,
        engine.name,
        [v.name for v in engine.input_variables] + [v.name for v in engine.output_variables],
        np.column_stack([points, outputs]),
    )


def formation_goldens():
    leader = center_average_engine(
        "leader_position",
        {"distance": DISTANCE, "bearing_error": ANGLE, "height_error": HEIGHT},
        {"forward_speed": FORWARD, "turn_rate": TURN, "climb_rate": CLIMB},
        [
            (("distance", "bearing_error"), "forward_speed", FORWARD_RULES),
            (("distance", "bearing_error"), "turn_rate", TURN_RULES),
            (("distance", "height_error"), "climb_rate", CLIMB_RULES),
        ],
    )
    formation_golden(
        "leader_position.csv",
        leader,
        [
            [0, 0.5, 1, 1.5, 2, 2.5, 3, 4, 5, 12, 20],
            [-180, -120, -100, -90, -70, -50, -25, 0, 25, 50, 70, 90, 100, 120, 180],
            [-20, -10, -5, -4, -3, -2, -1, 0, 1, 2, 3, 4, 5, 10, 20],
        ],
    )
    avoidance = center_average_engine(
        "leader_obstacle_avoidance",
        {
            "distance": OBSTACLE_DISTANCE,
            "lateral_offset": OBSTACLE_LATERAL,
            "vertical_offset": OBSTACLE_VERTICAL,
        },
        {"lateral_speed": DODGE, "vertical_speed": DODGE},
        [
            (("distance", "lateral_offset"), "lateral_speed", DODGE_RULES),
            (("distance", "vertical_offset"), "vertical_speed", DODGE_VERTICAL_RULES),
        ],
    )
    formation_golden(
        "leader_obstacle_avoidance.csv",
        avoidance,
        [
            [0, 0.25, 0.5, 1, 2.3, 2.4, 2.5, 2.6, 2.7, 3.5, 4.5, 4.8, 5],
            [-2, -1.5, -0.8, -0.4, 0, 0.4, 0.8, 1.2, 2, -0.2, 1.7],
            [-2, -1.5, -0.75, 0, 0.75, 1.5, 2, -1, 0.3, 1.2, -0.4],
        ],
    )


# --- quadral-fuzzy-formation §III-B to §III-D -------------------------------


def scale(universe, factor):
    """A variable's sets (and universe) stretched linearly by `factor`."""
    lo, hi, sets = universe
    return (factor * lo, factor * hi, [tuple(factor * p for p in s) for s in sets])


def uniform(lo, hi, count):
    """Equally spaced triangles crossing at 1/2, shoulders at the edges."""
    step = (hi - lo) / (count - 1)
    centres = [lo + k * step for k in range(count)]
    return (lo, hi, [
        (centres[k - 1] if k > 0 else lo, c, c, centres[k + 1] if k < count - 1 else hi)
        for k, c in enumerate(centres)
    ])  # fmt: skip


# §III-B: the worker's sets are Tables 1-2 on narrowed / expanded universes:
# δe [0, 20] -> [0, 1], δz [-20, 20] -> [-5, 5], v_z and ω_z [-1, 1] -> [-4, 4].
WORKER_DISTANCE = scale(DISTANCE, 1 / 20)
WORKER_HEIGHT = scale(HEIGHT, 5 / 20)
WORKER_CLIMB = scale(CLIMB, 4.0)
WORKER_TURN = scale(TURN, 4.0)
WORKER_FORWARD_RULES = "1234"
WORKER_CLIMB_RULES = "12345"
WORKER_TURN_RULES = "12345"

# §III-C: possibility VL, L, H, VH on [0, 1]; v_x with Table 3's velocity sets.
POSSIBILITY = uniform(0, 1, 4)
# Rows: angle set; columns: velocity set; for a "close" point. 1 = VL .. 4 = VH.
LINEAR_CLOSE = ["43111", "11123", "11134", "11123", "43111"]
ANGULAR_CLOSE = ["32111", "43111", "22122", "11134", "11123"]


def by_distance(close):
    """Close as given, far one degree less (VL at least), so far VL."""
    far = ["".join(str(max(int(c) - 1, 1)) for c in row) for row in close]
    return [close, far, ["11111"] * 5]


# §III-D.3: δyaw and δpitch on [-150, 150], five equally spaced triangles.
DEVIATION = uniform(-150, 150, 5)
YAW_DEVIATION_RULES = ["224", "323", "333"]
PITCH_DEVIATION_RULES = ["432", "333", "333"]


def worker_goldens():
    for name, inputs, outputs, rules, grid in [
        (
            "worker_forward_speed",
            {"distance": WORKER_DISTANCE},
            {"forward_speed": FORWARD},
            WORKER_FORWARD_RULES,
            list(np.linspace(0, 0.3, 25)) + [0.4, 0.5, 0.75, 1],
        ),
        (
            "worker_climb_rate",
            {"height_error": WORKER_HEIGHT},
            {"climb_rate": WORKER_CLIMB},
            WORKER_CLIMB_RULES,
            list(np.linspace(-1.5, 1.5, 25)) + [-5, -4, -2.5, 2.5, 4, 5],
        ),
        (
            "worker_turn_rate",
            {"bearing_error": ANGLE},
            {"turn_rate": WORKER_TURN},
            WORKER_TURN_RULES,
            list(np.linspace(-180, 180, 37)),
        ),
    ]:
        (input_name,) = inputs
        (output_name,) = outputs
        engine = center_average_engine(name, inputs, outputs, [((input_name,), output_name, rules)])
        formation_golden(f"{name}.csv", engine, [grid])


def self_preservation_goldens():
    distances = [0, 0.5, 1, 1.7, 2.3, 2.4, 2.5, 2.6, 2.7, 4, 5]
    angles = [-180, -120, -100, -90, -70, -50, -25, 0, 25, 50, 70, 90, 100, 120, 180]
    for name, rate_name, rate, close, rates in [
        ("self_preservation_linear", "forward_speed", DODGE, LINEAR_CLOSE,
         [-1, -0.6, -0.45, -0.3, -0.15, 0, 0.15, 0.3, 0.45, 0.6, 1]),
        ("self_preservation_angular", "turn_rate", TURN, ANGULAR_CLOSE,
         [-1, -0.75, -0.5, -0.375, -0.2, 0, 0.2, 0.375, 0.5, 0.625, 0.8, 1]),
    ]:  # fmt: skip
        engine = center_average_engine(
            name,
            {"distance": OBSTACLE_DISTANCE, "bearing_error": ANGLE, rate_name: rate},
            {"possibility": POSSIBILITY},
            [(("distance", "bearing_error", rate_name), "possibility", by_distance(close))],
        )
        formation_golden(f"{name}.csv", engine, [distances, angles, rates], cross=True)


def deviation_golden():
    engine = center_average_engine(
        "formation_deviation",
        {
            "distance": OBSTACLE_DISTANCE,
            "lateral_offset": OBSTACLE_LATERAL,
            "vertical_offset": OBSTACLE_VERTICAL,
        },
        {"yaw_deviation_deg": DEVIATION, "pitch_deviation_deg": DEVIATION},
        [
            (("distance", "lateral_offset"), "yaw_deviation_deg", YAW_DEVIATION_RULES),
            (("distance", "vertical_offset"), "pitch_deviation_deg", PITCH_DEVIATION_RULES),
        ],
    )
    formation_golden(
        "formation_deviation.csv",
        engine,
        [
            [0, 0.25, 0.5, 1, 2.3, 2.4, 2.5, 2.6, 2.7, 3.5, 4.5, 4.8, 5],
            [-2, -1.5, -0.8, -0.4, 0, 0.4, 0.8, 1.2, 2, -0.2, 1.7],
            [-2, -1.5, -0.75, 0, 0.75, 1.5, 2, -1, 0.3, 1.2, -0.4],
        ],
    )


# --- shared -------------------------------------------------------------------


def evaluate_fuzzylite(engine, points):
    for variable, column in zip(engine.input_variables, points.T):
        variable.value = column
    engine.process()
    return np.column_stack([np.atleast_1d(v.value) for v in engine.output_variables])


def write(filename, title, header, rows):
    lines = [
        f"# {title}: generated by make_golden.py with pyfuzzylite {fl.__version__}, "
        f"scikit-fuzzy {skfuzzy.__version__}; do not edit",
        ",".join(header),
    ]
    lines += [",".join(repr(float(x)) for x in row) for row in rows]
    (HERE / filename).write_text("\n".join(lines) + "\n")
    print(f"{filename}: {len(rows)} points")


def main():
    found = {"pyfuzzylite": fl.__version__, "scikit-fuzzy": skfuzzy.__version__}
    if found != VERSIONS:
        raise SystemExit(f"expected {VERSIONS}, found {found}")
    pd_golden((0.5, 0.8, 0.6), "fuzzy_pd_xy.csv")
    pd_golden((0.3, 1.2, 0.25), "fuzzy_pd_scaled.csv")
    formation_goldens()
    worker_goldens()
    self_preservation_goldens()
    deviation_golden()


if __name__ == "__main__":
    main()

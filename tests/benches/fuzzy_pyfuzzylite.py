#!/usr/bin/env python3
"""pyfuzzylite's evaluations per second for the systems of `fuzzy.rs` (issue 7 item 6).

Run by `cargo bench -p fleetlab-tests --bench fuzzy`; reads on stdin
`{"seconds": S, "points": {system: [[inputs], ...]}}` and prints one JSON object:
per system, scalar evaluations per second (one point per `Engine.process()`, as a
controller runs each tick), vectorised evaluations per second (a numpy batch per
`process()`, pyfuzzylite 8's fast path) and the outputs at the given points (the
Rust bench checks them against its own, so both measure the same system).

The systems are built by `services/control/testdata/fuzzy/make_golden.py` (the
golden-value generator), imported, not copied: the PD by `pd_fuzzylite`, the
formation's systems by `formation_goldens` with its CSV writer replaced by a
function that keeps the engines. The centroid variants of the formation's systems
(same sets and rules, Mamdani min/min/max, centroid of 1000 samples, as the Rust
bench's) swap the output terms for the trapezoids of the same tables.
"""

import json
import sys
import time
import types
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "services/control/testdata/fuzzy"))

try:
    import skfuzzy  # noqa: F401  (make_golden imports it; only its goldens use it)
except ImportError:
    sys.modules["skfuzzy"] = types.ModuleType("skfuzzy")
    sys.modules["skfuzzy.control"] = types.ModuleType("skfuzzy.control")
    sys.modules["skfuzzy"].control = sys.modules["skfuzzy.control"]

import fuzzylite as fl  # noqa: E402
import numpy as np  # noqa: E402

import make_golden as mg  # noqa: E402


def formation_engines():
    """The engines `formation_goldens` builds, by name, without writing files."""
    engines = {}
    writer = mg.formation_golden
    mg.formation_golden = lambda _filename, engine, _grids: engines.__setitem__(
        engine.name, engine
    )
    try:
        mg.formation_goldens()
    finally:
        mg.formation_golden = writer
    return engines


OUTPUT_SETS = {
    "forward_speed": mg.FORWARD,
    "turn_rate": mg.TURN,
    "climb_rate": mg.CLIMB,
    "lateral_speed": mg.DODGE,
    "vertical_speed": mg.DODGE,
}


def centroid_variant(engine):
    """Mamdani min/min/max + centroid over the output tables' trapezoids."""
    for variable in engine.output_variables:
        _, _, sets = OUTPUT_SETS[variable.name]
        variable.terms = [fl.Trapezoid(t, *s) for t, s in zip(mg.A, sets)]
        variable.aggregation = fl.Maximum()
        variable.defuzzifier = fl.Centroid(mg.CENTROID_RESOLUTION)
    for block in engine.rule_blocks:
        block.conjunction = fl.Minimum()
        block.implication = fl.Minimum()
        block.rules = [fl.Rule.create(rule.text, engine) for rule in block.rules]
    engine.name += "_centroid"
    return engine


def systems():
    yield "fuzzy_pd_xy", mg.pd_fuzzylite((0.5, 0.8, 0.6))
    yield from formation_engines().items()
    for name, engine in formation_engines().items():
        yield name + "_centroid", centroid_variant(engine)


def outputs(engine):
    return [np.atleast_1d(v.value).tolist() for v in engine.output_variables]


def scalar_rate(engine, points, seconds):
    inputs = engine.input_variables
    n = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for variable, x in zip(inputs, points[n % len(points)]):
            variable.value = x
        engine.process()
        for variable in engine.output_variables:
            _ = variable.value
        n += 1
    return n / (time.perf_counter() - start)


def vector_rate(engine, points, seconds, batch):
    columns = np.resize(np.array(points), (batch, len(points[0]))).T
    n = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for variable, column in zip(engine.input_variables, columns):
            variable.value = column
        engine.process()
        n += batch
    return n / (time.perf_counter() - start)


def main():
    request = json.load(sys.stdin)
    seconds = float(request.get("seconds", 1.0))
    report = {"pyfuzzylite": fl.__version__, "numpy": np.__version__, "systems": {}}
    for name, engine in systems():
        points = request["points"].get(name)
        if not points:
            continue
        check = np.array(points)
        for variable, column in zip(engine.input_variables, check.T):
            variable.value = column
        engine.process()
        checked = outputs(engine)
        centroid = any(isinstance(v.defuzzifier, fl.Centroid) for v in engine.output_variables)
        report["systems"][name] = {
            "scalar_evals_per_s": scalar_rate(engine, points, seconds),
            "vector_evals_per_s": vector_rate(
                engine, points, seconds, batch=1000 if centroid else 10000
            ),
            "vector_batch": 1000 if centroid else 10000,
            "outputs": checked,
        }
    json.dump(report, sys.stdout)
    print()


if __name__ == "__main__":
    main()

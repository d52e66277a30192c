//! The worker, self-preservation and deviation systems of
//! quadral-fuzzy-formation §III-B to §III-D against pyfuzzylite, as
//! `fuzzy_golden.rs` does for the leader's: golden values built by
//! `testdata/fuzzy/make_golden.py` from the paper independently of this crate.

use control::fuzzy::FuzzySystem;
use control::fuzzy::formation::{
    formation_deviation, self_preservation_angular, self_preservation_linear, worker_climb_rate,
    worker_forward_speed, worker_turn_rate,
};

/// Center average needs no sampling: only the summation order differs from
/// pyfuzzylite's, ~1e-16 per term, on outputs of magnitude ≤ 150.
const SAME_DISCRETISATION: f64 = 1e-10;

/// Every row's inputs (the first columns, named as the system's inputs) give
/// the row's outputs (the next columns, named as the system's outputs).
fn assert_agrees(mut system: FuzzySystem, csv: &str) {
    let mut lines = csv.lines().filter(|line| !line.starts_with('#'));
    let header: Vec<_> = lines.next().expect("a header line").split(',').collect();
    let names: Vec<_> = system
        .inputs()
        .iter()
        .chain(system.outputs())
        .map(|variable| variable.name())
        .collect();
    assert_eq!(header, names);
    let inputs = system.inputs().len();
    let mut outputs = vec![0.0; system.outputs().len()];
    let mut rows = 0;
    for line in lines {
        let row: Vec<f64> = line.split(',').map(|cell| cell.parse().unwrap()).collect();
        system.evaluate(&row[..inputs], &mut outputs).unwrap();
        for ((output, expected), name) in outputs.iter().zip(&row[inputs..]).zip(&names[inputs..]) {
            assert!(
                (output - expected).abs() <= SAME_DISCRETISATION,
                "{name} at {:?}: {output} vs {expected}",
                &row[..inputs]
            );
        }
        rows += 1;
    }
    assert!(rows >= 81, "{rows} rows");
}

#[test]
fn worker_forward_speed_matches_pyfuzzylite() {
    assert_agrees(
        worker_forward_speed(),
        include_str!("../testdata/fuzzy/worker_forward_speed.csv"),
    );
}

#[test]
fn worker_climb_rate_matches_pyfuzzylite() {
    assert_agrees(
        worker_climb_rate(),
        include_str!("../testdata/fuzzy/worker_climb_rate.csv"),
    );
}

#[test]
fn worker_turn_rate_matches_pyfuzzylite() {
    assert_agrees(
        worker_turn_rate(),
        include_str!("../testdata/fuzzy/worker_turn_rate.csv"),
    );
}

#[test]
fn self_preservation_linear_matches_pyfuzzylite() {
    assert_agrees(
        self_preservation_linear(),
        include_str!("../testdata/fuzzy/self_preservation_linear.csv"),
    );
}

#[test]
fn self_preservation_angular_matches_pyfuzzylite() {
    assert_agrees(
        self_preservation_angular(),
        include_str!("../testdata/fuzzy/self_preservation_angular.csv"),
    );
}

#[test]
fn formation_deviation_matches_pyfuzzylite() {
    assert_agrees(
        formation_deviation(),
        include_str!("../testdata/fuzzy/formation_deviation.csv"),
    );
}

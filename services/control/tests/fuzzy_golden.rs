//! The fuzzy engine against golden values of the reference libraries, built by
//! `testdata/fuzzy/make_golden.py` from the papers independently of this crate.

use control::fuzzy::formation::{
    formation_deviation, leader_obstacle_avoidance, leader_position, self_preservation_angular,
    self_preservation_linear, worker_climb_rate, worker_forward_speed, worker_turn_rate,
};
use control::fuzzy::pd::{PdRanges, fuzzy_pd};
use control::fuzzy::{DEFAULT_CENTROID_RESOLUTION, FuzzySystem};

/// pyfuzzylite discretises exactly as the engine (midpoint-rule centroid with
/// the same samples; center average needs none): only the summation order
/// differs, worth ~1e-16 per term, relative to the output's magnitude (up to
/// 150 for the formation's deviation angles).
const SAME_DISCRETISATION: f64 = 1e-12;

/// scikit-fuzzy's centroid is exact for its 6001-sample piecewise-linear
/// interpolant, so against it the engine shows its own midpoint-rule error,
/// O(h²) with `h` the sample spacing: piecewise-linear sets integrate exactly
/// except in the cells holding a kink (measured: at most 1.5·h²).
fn midpoint_rule_error(output_half_range: f64) -> f64 {
    let h = 2.0 * output_half_range / DEFAULT_CENTROID_RESOLUTION as f64;
    4.0 * h * h
}

/// Header and rows of a golden CSV (`#` lines are comments).
fn parse(csv: &str) -> (Vec<&str>, Vec<Vec<f64>>) {
    let mut lines = csv.lines().filter(|line| !line.starts_with('#'));
    let header = lines.next().expect("a header line").split(',').collect();
    let rows = lines
        .map(|line| {
            line.split(',')
                .map(|cell| cell.parse().expect("a number"))
                .collect()
        })
        .collect();
    (header, rows)
}

/// The inputs are the first columns, named as the system's inputs; each
/// `(column, output index, tolerance)` is checked against that output.
fn assert_agrees(system: &mut FuzzySystem, csv: &str, references: &[(&str, usize, f64)]) {
    let (header, rows) = parse(csv);
    let inputs = system.inputs().len();
    let names: Vec<_> = system.inputs().iter().map(|input| input.name()).collect();
    assert_eq!(header[..inputs], names[..]);
    assert!(rows.len() >= 81, "{} rows", rows.len());
    let mut outputs = vec![0.0; system.outputs().len()];
    for &(column, output, tolerance) in references {
        let index = header
            .iter()
            .position(|&name| name == column)
            .expect(column);
        let mut worst = 0.0_f64;
        for row in &rows {
            system.evaluate(&row[..inputs], &mut outputs).unwrap();
            let error = (outputs[output] - row[index]).abs();
            assert!(
                error <= tolerance,
                "{column} at {:?}: {} vs {}",
                &row[..inputs],
                outputs[output],
                row[index]
            );
            worst = worst.max(error);
        }
        println!("{column}: worst error {worst:.3e} (tolerance {tolerance:.1e})");
    }
}

fn assert_pd_agrees(ranges: PdRanges, csv: &str) {
    let mut pd = fuzzy_pd(ranges).unwrap();
    assert_agrees(
        &mut pd,
        csv,
        &[
            ("fuzzylite", 0, SAME_DISCRETISATION),
            ("skfuzzy", 0, midpoint_rule_error(ranges.output)),
        ],
    );
}

#[test]
fn fuzzy_pd_xy_matches_pyfuzzylite_and_skfuzzy() {
    assert_pd_agrees(
        PdRanges::XY,
        include_str!("../testdata/fuzzy/fuzzy_pd_xy.csv"),
    );
}

#[test]
fn fuzzy_pd_with_other_ranges_matches_pyfuzzylite_and_skfuzzy() {
    let ranges = PdRanges {
        error: 0.3,
        error_rate: 1.2,
        output: 0.25,
    };
    assert_pd_agrees(
        ranges,
        include_str!("../testdata/fuzzy/fuzzy_pd_scaled.csv"),
    );
}

fn assert_center_average_agrees(mut system: FuzzySystem, csv: &str) {
    let references: Vec<_> = system
        .outputs()
        .iter()
        .enumerate()
        .map(|(index, output)| {
            let (min, max) = output.range();
            let scale = min.abs().max(max.abs()).max(1.0);
            (output.name(), index, SAME_DISCRETISATION * scale)
        })
        .collect();
    assert_agrees(&mut system, csv, &references);
}

#[test]
fn leader_position_matches_pyfuzzylite() {
    assert_center_average_agrees(
        leader_position(),
        include_str!("../testdata/fuzzy/leader_position.csv"),
    );
}

#[test]
fn leader_obstacle_avoidance_matches_pyfuzzylite() {
    assert_center_average_agrees(
        leader_obstacle_avoidance(),
        include_str!("../testdata/fuzzy/leader_obstacle_avoidance.csv"),
    );
}

#[test]
fn worker_forward_speed_matches_pyfuzzylite() {
    assert_center_average_agrees(
        worker_forward_speed(),
        include_str!("../testdata/fuzzy/worker_forward_speed.csv"),
    );
}

#[test]
fn worker_climb_rate_matches_pyfuzzylite() {
    assert_center_average_agrees(
        worker_climb_rate(),
        include_str!("../testdata/fuzzy/worker_climb_rate.csv"),
    );
}

#[test]
fn worker_turn_rate_matches_pyfuzzylite() {
    assert_center_average_agrees(
        worker_turn_rate(),
        include_str!("../testdata/fuzzy/worker_turn_rate.csv"),
    );
}

#[test]
fn self_preservation_linear_matches_pyfuzzylite() {
    assert_center_average_agrees(
        self_preservation_linear(),
        include_str!("../testdata/fuzzy/self_preservation_linear.csv"),
    );
}

#[test]
fn self_preservation_angular_matches_pyfuzzylite() {
    assert_center_average_agrees(
        self_preservation_angular(),
        include_str!("../testdata/fuzzy/self_preservation_angular.csv"),
    );
}

#[test]
fn formation_deviation_matches_pyfuzzylite() {
    assert_center_average_agrees(
        formation_deviation(),
        include_str!("../testdata/fuzzy/formation_deviation.csv"),
    );
}

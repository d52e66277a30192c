//! The fuzzy inference engine shared by the papers' controllers.
//!
//! A [`FuzzySystem`] maps `n` crisp inputs to `m` crisp outputs through rules
//! "if x₁ is A and x₂ is B then y is C":
//!
//! 1. fuzzification: the degree of every input term ([`Membership`]: eq. (1)
//!    trapezoids and triangles of quadral-fuzzy-formation, gaussians,
//!    singletons), inputs clamped to their universe;
//! 2. firing strength of each rule: the [`Inference::conjunction`] t-norm of
//!    its antecedents;
//! 3. one crisp value per output ([`Defuzzifier`]): Mamdani implication,
//!    aggregation and a sampled centroid, or the center average.
//!
//! Rules are given one by one ([`Rule`]) or as complete tables over some of
//! the inputs ([`FuzzySystemBuilder::rule_table`]), e.g. Table 3.2's 7×7.
//! Every buffer is allocated when the system is built; evaluation does not
//! allocate. Semantics follow fuzzylite, the golden tests' oracle, except
//! that inputs are clamped to their universe and an output no rule fires for
//! is the middle of its universe (MATLAB's choice; fuzzylite gives NaN).
//!
//! Ready-made systems: [`pd::fuzzy_pd`] (uav-ugv-leader-follower Table 3.2),
//! [`formation::leader_position`] and [`formation::leader_obstacle_avoidance`]
//! (quadral-fuzzy-formation Tables 1–3).

pub mod formation;
mod membership;
mod norm;
pub mod pd;
mod system;
mod variable;

pub use membership::Membership;
pub use norm::{SNorm, TNorm};
pub use system::{
    DEFAULT_CENTROID_RESOLUTION, Defuzzifier, FuzzyConfigError, FuzzySystem, FuzzySystemBuilder,
    Inference, Rule,
};
pub use variable::{Term, Variable};

#[cfg(test)]
mod tests {
    use super::formation::leader_position;
    use super::pd::{self, PdRanges, TABLE_3_2, fuzzy_pd};
    use super::*;
    use crate::InputError;

    /// Two inputs N/P on [−1, 1], one output N/P on [−1, 1], "x is N ⇒ y is N",
    /// "u is P ⇒ y is P".
    fn two_rule_system(inference: Inference) -> FuzzySystem {
        let np = |name| Variable::uniform(name, -1.0, 1.0, &["N", "P"]);
        FuzzySystem::builder(inference)
            .input(np("x"))
            .input(np("u"))
            .output(np("y"))
            .rule(Rule {
                antecedent: vec![Some(0), None],
                consequent: vec![Some(0)],
            })
            .rule(Rule {
                antecedent: vec![None, Some(1)],
                consequent: vec![Some(1)],
            })
            .build()
            .unwrap()
    }

    fn evaluate(system: &mut FuzzySystem, inputs: &[f64]) -> f64 {
        let mut output = [f64::NAN];
        system.evaluate(inputs, &mut output).unwrap();
        output[0]
    }

    #[test]
    fn center_average_weighs_set_centres_by_firing_strength() {
        let mut system = two_rule_system(Inference::PRODUCT_CENTER_AVERAGE);
        // x = −0.5: N fires 0.75; u = 0: P fires 0.5. Centres −1 and 1.
        let expected = (0.5 * 1.0 - 0.75 * 1.0) / (0.75 + 0.5);
        assert!((evaluate(&mut system, &[-0.5, 0.0]) - expected).abs() < 1e-15);
    }

    #[test]
    fn centroid_of_one_clipped_set_matches_the_closed_form() {
        let mut system = two_rule_system(Inference::MAMDANI_CENTROID);
        // Only "y is P" fires, at 1 (u = 1 and x = 1): the half triangle on
        // [−1, 1] rising to 1 at y = 1, centroid 1/3.
        let value = evaluate(&mut system, &[1.0, 1.0]);
        assert!((value - 1.0 / 3.0).abs() < 1e-6, "{value}");
        // Clipped at ½ (u = 0): ∫ y·min(½, (1+y)/2) dy / ∫ min(½, (1+y)/2) dy.
        let value = evaluate(&mut system, &[1.0, 0.0]);
        let exact = (0.25 - 1.0 / 12.0) / 0.75;
        assert!((value - exact).abs() < 1e-6, "{value} vs {exact}");
    }

    #[test]
    fn implication_and_aggregation_change_the_centroid_as_expected() {
        let centroid = |implication, aggregation| {
            let mut system = two_rule_system(Inference {
                conjunction: TNorm::Minimum,
                defuzzifier: Defuzzifier::Centroid {
                    implication,
                    aggregation,
                    resolution: DEFAULT_CENTROID_RESOLUTION,
                },
            });
            evaluate(&mut system, &[-0.5, 0.0])
        };
        let clip_max = centroid(TNorm::Minimum, SNorm::Maximum);
        let scale_max = centroid(TNorm::Product, SNorm::Maximum);
        let clip_sum = centroid(TNorm::Minimum, SNorm::AlgebraicSum);
        let clip_bounded = centroid(TNorm::Minimum, SNorm::BoundedSum);
        // N (0.75) outweighs P (0.5): all pulled negative, by different amounts.
        for value in [clip_max, scale_max, clip_sum, clip_bounded] {
            assert!(value < 0.0 && value > -1.0, "{value}");
        }
        assert_ne!(clip_max, scale_max);
        assert_ne!(clip_max, clip_sum);
        assert_ne!(clip_sum, clip_bounded);
    }

    #[test]
    fn inputs_outside_the_universe_are_clamped() {
        let mut pd = fuzzy_pd(PdRanges::XY).unwrap();
        let mut at_edge = [0.0];
        let mut beyond = [0.0];
        pd.evaluate(&[0.5, -0.8], &mut at_edge).unwrap();
        pd.evaluate(&[7.0, -100.0], &mut beyond).unwrap();
        assert_eq!(at_edge, beyond);
    }

    #[test]
    fn non_finite_input_is_rejected_and_outputs_are_untouched() {
        let mut leader = leader_position();
        let mut outputs = [1.0, 2.0, 3.0];
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(
                leader.evaluate(&[1.0, bad, 0.0], &mut outputs),
                Err(InputError::NonFinite)
            );
            assert_eq!(outputs, [1.0, 2.0, 3.0]);
        }
    }

    #[test]
    fn no_rule_fired_gives_the_middle_of_the_universe() {
        let mut system = FuzzySystem::builder(Inference::MAMDANI_CENTROID)
            .input(Variable::new("x", 0.0, 1.0).term("low", Membership::triangle(0.0, 0.0, 0.5)))
            .output(Variable::new("y", 2.0, 4.0).term("low", Membership::triangle(2.0, 2.0, 4.0)))
            .rule_table(&[0], 0, &[0])
            .build()
            .unwrap();
        assert_eq!(evaluate(&mut system, &[0.8]), 3.0);
        assert!(evaluate(&mut system, &[0.1]) < 2.9);
    }

    #[test]
    fn rule_tables_expand_row_major() {
        let pd = fuzzy_pd(PdRanges::XY).unwrap();
        let rule = &pd.rules()[7 * pd::PS + pd::NM];
        assert_eq!(rule.antecedent, vec![Some(pd::PS), Some(pd::NM)]);
        // e is PS, ė is NM: Table 3.2 at Ė = PM, E = PS.
        assert_eq!(rule.consequent, vec![Some(TABLE_3_2[pd::PM][pd::PS])]);
    }

    #[test]
    fn invalid_systems_are_rejected() {
        let x = || Variable::uniform("x", -1.0, 1.0, &["N", "P"]);
        let base = || {
            FuzzySystem::builder(Inference::MAMDANI_CENTROID)
                .input(x())
                .output(x())
        };
        let reject = |builder: FuzzySystemBuilder| builder.build().err().unwrap();
        assert_eq!(reject(base()), FuzzyConfigError::Empty);
        assert_eq!(
            reject(base().input(Variable::new("bad", 1.0, 1.0))),
            FuzzyConfigError::InvalidUniverse("bad")
        );
        assert_eq!(
            reject(base().input(Variable::new("none", 0.0, 1.0))),
            FuzzyConfigError::NoTerms("none")
        );
        assert_eq!(
            reject(base().input(
                Variable::new("v", 0.0, 1.0).term("t", Membership::trapezoid(1.0, 0.0, 0.0, 1.0))
            )),
            FuzzyConfigError::InvalidMembership {
                variable: "v",
                term: "t"
            }
        );
        assert_eq!(
            reject(
                base()
                    .output(
                        Variable::new("s", 0.0, 1.0).term("one", Membership::Singleton { at: 0.5 })
                    )
                    .rule_table(&[0], 0, &[0, 1])
            ),
            FuzzyConfigError::SingletonWithCentroid("s")
        );
        for (inputs, output, terms) in [
            (&[0, 0][..], 0, &[0, 0, 0, 0][..]),
            (&[1], 0, &[0, 1]),
            (&[0], 1, &[0, 1]),
            (&[0], 0, &[0]),
            (&[0], 0, &[0, 2]),
        ] {
            assert_eq!(
                reject(base().rule_table(inputs, output, terms)),
                FuzzyConfigError::InvalidRuleTable(0),
                "{inputs:?} → {output}: {terms:?}"
            );
        }
        let rule = |antecedent: Vec<Option<usize>>, consequent: Vec<Option<usize>>| Rule {
            antecedent,
            consequent,
        };
        for bad in [
            rule(vec![Some(0), None], vec![Some(0)]),
            rule(vec![None], vec![Some(0)]),
            rule(vec![Some(0)], vec![None]),
            rule(vec![Some(2)], vec![Some(0)]),
        ] {
            assert_eq!(
                reject(base().rule(bad.clone())),
                FuzzyConfigError::InvalidRule(0),
                "{bad:?}"
            );
        }
        let zero_resolution = Inference {
            conjunction: TNorm::Minimum,
            defuzzifier: Defuzzifier::Centroid {
                implication: TNorm::Minimum,
                aggregation: SNorm::Maximum,
                resolution: 0,
            },
        };
        assert_eq!(
            reject(FuzzySystem::builder(zero_resolution).input(x()).output(x())),
            FuzzyConfigError::InvalidResolution
        );
    }
}

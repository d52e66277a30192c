//! Rule-based fuzzy systems: configuration, validation and evaluation.

use super::{Membership, SNorm, TNorm, Variable};
use crate::InputError;

/// Centroid samples per output universe: pyfuzzylite 8's default, so golden
/// values from it agree to rounding.
pub const DEFAULT_CENTROID_RESOLUTION: usize = 1000;

/// How the rules' consequents become one crisp value per output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Defuzzifier {
    /// Mamdani: each rule's consequent set is `implication(w, μ(y))`, the sets
    /// are combined with `aggregation`, and the output is the centroid of the
    /// result. The centroid is the midpoint rule with `resolution` samples at
    /// `y_k = min + (k + ½)·(max − min)/resolution`, `Σ y_k·μ(y_k) / Σ μ(y_k)`,
    /// exactly fuzzylite's `Centroid`.
    Centroid {
        implication: TNorm,
        aggregation: SNorm,
        resolution: usize,
    },
    /// `Σ_l w_l·c_l / Σ_l w_l` over the rules `l`, with `c_l` the
    /// [centre](Membership::centre) of the rule's output set: Wang's center
    /// average, used by every system of quadral-fuzzy-formation §III. No
    /// sampling; the consequent sets enter only through their centres.
    CenterAverage,
}

/// The operators of a [`FuzzySystem`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Inference {
    /// The AND of a rule's antecedents, giving its firing strength `w`.
    pub conjunction: TNorm,
    pub defuzzifier: Defuzzifier,
}

impl Inference {
    /// min AND, min implication, max aggregation, centroid: MATLAB's Mamdani
    /// defaults, the thesis's controller design tool (uav-ugv-leader-follower §3.6).
    pub const MAMDANI_CENTROID: Self = Self {
        conjunction: TNorm::Minimum,
        defuzzifier: Defuzzifier::Centroid {
            implication: TNorm::Minimum,
            aggregation: SNorm::Maximum,
            resolution: DEFAULT_CENTROID_RESOLUTION,
        },
    };

    /// Product inference with center-average defuzzification
    /// (quadral-fuzzy-formation §III).
    pub const PRODUCT_CENTER_AVERAGE: Self = Self {
        conjunction: TNorm::Product,
        defuzzifier: Defuzzifier::CenterAverage,
    };
}

/// One rule: "if every given input is its term then every given output is its
/// term". Indices are into the system's inputs / outputs and their terms;
/// `None` leaves a variable out of the rule.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rule {
    pub antecedent: Vec<Option<usize>>,
    pub consequent: Vec<Option<usize>>,
}

/// A rejected fuzzy system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum FuzzyConfigError {
    #[error("a fuzzy system needs at least one input, one output and one rule")]
    Empty,
    #[error("variable {0:?}: the universe must be finite with min < max")]
    InvalidUniverse(&'static str),
    #[error("variable {0:?} has no terms")]
    NoTerms(&'static str),
    #[error("variable {variable:?}, term {term:?}: invalid membership parameters")]
    InvalidMembership {
        variable: &'static str,
        term: &'static str,
    },
    #[error(
        "rule {0}: needs one entry per input and per output, known term indices, \
         at least one antecedent and one consequent"
    )]
    InvalidRule(usize),
    #[error(
        "rule table {0}: needs known, distinct input indices, a known output, \
         one known output term per combination of input terms"
    )]
    InvalidRuleTable(usize),
    #[error("centroid resolution must be > 0")]
    InvalidResolution,
    #[error("output {0:?}: a singleton has no area for the centroid")]
    SingletonWithCentroid(&'static str),
}

/// A complete rule table, expanded into rules by [`FuzzySystemBuilder::build`].
#[derive(Debug, Clone)]
struct RuleTable {
    inputs: Vec<usize>,
    output: usize,
    terms: Vec<usize>,
}

/// Collects variables and rules for [`FuzzySystem`]; everything is checked in
/// [`build`](Self::build).
#[derive(Debug, Clone)]
pub struct FuzzySystemBuilder {
    inference: Inference,
    inputs: Vec<Variable>,
    outputs: Vec<Variable>,
    rules: Vec<Rule>,
    tables: Vec<RuleTable>,
}

impl FuzzySystemBuilder {
    pub fn input(mut self, variable: Variable) -> Self {
        self.inputs.push(variable);
        self
    }

    pub fn output(mut self, variable: Variable) -> Self {
        self.outputs.push(variable);
        self
    }

    pub fn rule(mut self, rule: Rule) -> Self {
        self.rules.push(rule);
        self
    }

    /// The rules of a complete table over the input variables `inputs` for
    /// the output variable `output`: `terms` holds the output term index of
    /// every combination of input terms, row-major (the last input varies
    /// fastest), e.g. a flattened `[[usize; 7]; 7]` indexed
    /// `[term of inputs[0]][term of inputs[1]]`.
    pub fn rule_table(mut self, inputs: &[usize], output: usize, terms: &[usize]) -> Self {
        self.tables.push(RuleTable {
            inputs: inputs.to_vec(),
            output,
            terms: terms.to_vec(),
        });
        self
    }

    pub fn build(self) -> Result<FuzzySystem, FuzzyConfigError> {
        let Self {
            inference,
            inputs,
            outputs,
            mut rules,
            tables,
        } = self;
        if inputs.is_empty() || outputs.is_empty() {
            return Err(FuzzyConfigError::Empty);
        }
        if let Defuzzifier::Centroid { resolution: 0, .. } = inference.defuzzifier {
            return Err(FuzzyConfigError::InvalidResolution);
        }
        for variable in inputs.iter().chain(&outputs) {
            validate_variable(variable)?;
        }
        if matches!(inference.defuzzifier, Defuzzifier::Centroid { .. })
            && let Some(output) = outputs.iter().find(|output| {
                output
                    .terms()
                    .iter()
                    .any(|term| matches!(term.membership, Membership::Singleton { .. }))
            })
        {
            return Err(FuzzyConfigError::SingletonWithCentroid(output.name()));
        }
        for (index, table) in tables.iter().enumerate() {
            let expanded = expand_table(table, &inputs, &outputs)
                .ok_or(FuzzyConfigError::InvalidRuleTable(index))?;
            rules.extend(expanded);
        }
        if rules.is_empty() {
            return Err(FuzzyConfigError::Empty);
        }
        if let Some(index) = rules
            .iter()
            .position(|rule| !is_valid_rule(rule, &inputs, &outputs))
        {
            return Err(FuzzyConfigError::InvalidRule(index));
        }

        let degree_offsets: Vec<usize> = inputs
            .iter()
            .scan(0, |offset, input| {
                let start = *offset;
                *offset += input.terms().len();
                Some(start)
            })
            .collect();
        let term_count = inputs.iter().map(|input| input.terms().len()).sum();
        let mut antecedent_degrees = Vec::new();
        let mut antecedent_ends = Vec::with_capacity(rules.len());
        for rule in &rules {
            antecedent_degrees.extend(
                rule.antecedent
                    .iter()
                    .zip(&degree_offsets)
                    .filter_map(|(term, offset)| term.map(|term| offset + term)),
            );
            antecedent_ends.push(antecedent_degrees.len());
        }
        let consequents = (0..outputs.len())
            .map(|index| {
                rules
                    .iter()
                    .enumerate()
                    .filter_map(|(rule, r)| r.consequent[index].map(|term| (rule, term)))
                    .collect()
            })
            .collect();
        let centres = outputs
            .iter()
            .map(|output| {
                output
                    .terms()
                    .iter()
                    .map(|term| term.membership.centre())
                    .collect()
            })
            .collect();
        let most_terms = outputs.iter().map(|output| output.terms().len()).max();
        Ok(FuzzySystem {
            inference,
            degrees: vec![0.0; term_count],
            degree_offsets,
            antecedent_degrees,
            antecedent_ends,
            consequents,
            centres,
            firing: vec![0.0; rules.len()],
            active: Vec::with_capacity(rules.len()),
            strongest: vec![0.0; most_terms.unwrap_or(0)],
            inputs,
            outputs,
            rules,
        })
    }
}

fn validate_variable(variable: &Variable) -> Result<(), FuzzyConfigError> {
    if !variable.has_valid_range() {
        return Err(FuzzyConfigError::InvalidUniverse(variable.name()));
    }
    if variable.terms().is_empty() {
        return Err(FuzzyConfigError::NoTerms(variable.name()));
    }
    match variable
        .terms()
        .iter()
        .find(|term| !term.membership.is_valid())
    {
        Some(term) => Err(FuzzyConfigError::InvalidMembership {
            variable: variable.name(),
            term: term.name,
        }),
        None => Ok(()),
    }
}

/// `None` if the table does not fit the variables.
fn expand_table(table: &RuleTable, inputs: &[Variable], outputs: &[Variable]) -> Option<Vec<Rule>> {
    let shape = table
        .inputs
        .iter()
        .map(|&input| inputs.get(input).map(|variable| variable.terms().len()))
        .collect::<Option<Vec<_>>>()?;
    let distinct = table
        .inputs
        .iter()
        .enumerate()
        .all(|(index, input)| !table.inputs[..index].contains(input));
    let output_terms = outputs.get(table.output)?.terms().len();
    if !distinct
        || table.inputs.is_empty()
        || table.terms.len() != shape.iter().product::<usize>()
        || table.terms.iter().any(|&term| term >= output_terms)
    {
        return None;
    }
    let rules = table.terms.iter().enumerate().map(|(flat, &term)| {
        let mut antecedent = vec![None; inputs.len()];
        let mut rest = flat;
        for (&input, &count) in table.inputs.iter().zip(&shape).rev() {
            antecedent[input] = Some(rest % count);
            rest /= count;
        }
        let mut consequent = vec![None; outputs.len()];
        consequent[table.output] = Some(term);
        Rule {
            antecedent,
            consequent,
        }
    });
    Some(rules.collect())
}

fn is_valid_rule(rule: &Rule, inputs: &[Variable], outputs: &[Variable]) -> bool {
    let fits = |terms: &[Option<usize>], variables: &[Variable]| {
        terms.len() == variables.len()
            && terms.iter().any(Option::is_some)
            && terms
                .iter()
                .zip(variables)
                .all(|(term, variable)| term.is_none_or(|term| term < variable.terms().len()))
    };
    fits(&rule.antecedent, inputs) && fits(&rule.consequent, outputs)
}

/// An `n`-input, `m`-output rule-based fuzzy system with singleton
/// fuzzification. Every buffer is allocated by [`FuzzySystemBuilder::build`];
/// [`evaluate`](Self::evaluate) does not allocate.
#[derive(Debug, Clone)]
pub struct FuzzySystem {
    inference: Inference,
    inputs: Vec<Variable>,
    outputs: Vec<Variable>,
    rules: Vec<Rule>,
    /// μ of every input term, input by input.
    degrees: Vec<f64>,
    /// Start of each input's terms in `degrees`.
    degree_offsets: Vec<usize>,
    /// The `degrees` index of every rule's antecedents, rule by rule in input
    /// order; rule `l`'s end at `antecedent_ends[l]`. Precomputed so that firing
    /// a rule is a straight product (or min) over its own terms.
    antecedent_degrees: Vec<usize>,
    antecedent_ends: Vec<usize>,
    /// Per output, (rule, term) of the rules that have a consequent for it, in
    /// rule order.
    consequents: Vec<Vec<(usize, usize)>>,
    /// Per output, the [centre](Membership::centre) of each term.
    centres: Vec<Vec<f64>>,
    /// Firing strength of every rule.
    firing: Vec<f64>,
    /// (strength, output term) of what fires for the output being
    /// defuzzified by a centroid; capacity = rule count, so it never reallocates.
    active: Vec<(f64, usize)>,
    /// Per term of that output, the strongest firing (max aggregation).
    strongest: Vec<f64>,
}

impl FuzzySystem {
    pub fn builder(inference: Inference) -> FuzzySystemBuilder {
        FuzzySystemBuilder {
            inference,
            inputs: Vec::new(),
            outputs: Vec::new(),
            rules: Vec::new(),
            tables: Vec::new(),
        }
    }

    pub fn inference(&self) -> Inference {
        self.inference
    }

    pub fn inputs(&self) -> &[Variable] {
        &self.inputs
    }

    pub fn outputs(&self) -> &[Variable] {
        &self.outputs
    }

    /// The explicit rules in order, then each table's rules, row-major.
    pub fn rules(&self) -> &[Rule] {
        &self.rules
    }

    /// Maps `inputs` (one per input variable) to `outputs` (one per output
    /// variable).
    ///
    /// * An input outside its universe is clamped to it: the edge sets hold
    ///   beyond the edge, as a saturated sensor would read.
    /// * An output for which no rule fires (or whose fired sets have no area
    ///   on the centroid samples) is the middle of its universe, as MATLAB does.
    /// * A non-finite input is rejected with [`InputError::NonFinite`] before
    ///   anything is written to `outputs`.
    ///
    /// # Panics
    /// If the slice lengths differ from the variable counts.
    pub fn evaluate(&mut self, inputs: &[f64], outputs: &mut [f64]) -> Result<(), InputError> {
        assert_eq!(inputs.len(), self.inputs.len(), "one value per input");
        assert_eq!(outputs.len(), self.outputs.len(), "one value per output");
        if inputs.iter().any(|value| !value.is_finite()) {
            return Err(InputError::NonFinite);
        }
        for ((variable, &value), &offset) in
            self.inputs.iter().zip(inputs).zip(&self.degree_offsets)
        {
            let (min, max) = variable.range();
            let x = value.clamp(min, max);
            let degrees = &mut self.degrees[offset..offset + variable.terms().len()];
            for (degree, term) in degrees.iter_mut().zip(variable.terms()) {
                *degree = term.membership.degree(x);
            }
        }
        match self.inference.conjunction {
            TNorm::Minimum => self.fire(f64::min),
            TNorm::Product => self.fire(|strength, degree| strength * degree),
        }
        for (index, (output, value)) in self.outputs.iter().zip(outputs.iter_mut()).enumerate() {
            let consequents = &self.consequents[index];
            let (weighted, weight) = match self.inference.defuzzifier {
                Defuzzifier::CenterAverage => {
                    let centres = &self.centres[index];
                    consequents
                        .iter()
                        .fold((0.0, 0.0), |(sum, total), &(rule, term)| {
                            // A rule that does not fire (w = 0) adds ±0: nothing, as
                            // the sums start at +0 and never become −0.
                            let w = self.firing[rule];
                            (sum + w * centres[term], total + w)
                        })
                }
                Defuzzifier::Centroid {
                    implication,
                    aggregation,
                    resolution,
                } => {
                    self.active.clear();
                    let fired = consequents
                        .iter()
                        .map(|&(rule, term)| (self.firing[rule], term))
                        .filter(|&(w, _)| w > 0.0);
                    if aggregation == SNorm::Maximum {
                        // max_l I(w_l, μ) = I(max_l w_l, μ) for a t-norm I
                        // monotone in w (min, and the product, rounding being
                        // monotone): one set per term, the same μ to the bit.
                        let strongest = &mut self.strongest[..output.terms().len()];
                        strongest.fill(0.0);
                        for (w, term) in fired {
                            strongest[term] = strongest[term].max(w);
                        }
                        self.active.extend(
                            strongest
                                .iter()
                                .enumerate()
                                .filter(|&(_, &w)| w > 0.0)
                                .map(|(term, &w)| (w, term)),
                        );
                    } else {
                        self.active.extend(fired);
                    }
                    let fired = &self.active[..];
                    match (implication, aggregation) {
                        (TNorm::Minimum, SNorm::Maximum) => {
                            centroid(output, fired, resolution, f64::min, f64::max)
                        }
                        (TNorm::Product, SNorm::Maximum) => {
                            centroid(output, fired, resolution, |w, mu| w * mu, f64::max)
                        }
                        (implication, aggregation) => centroid(
                            output,
                            fired,
                            resolution,
                            |w, mu| implication.apply(w, mu),
                            |a, b| aggregation.apply(a, b),
                        ),
                    }
                }
            };
            *value = if weight > 0.0 {
                weighted / weight
            } else {
                let (min, max) = output.range();
                0.5 * (min + max)
            };
        }
        Ok(())
    }

    /// Every rule's firing strength: `conjunction` folded over its antecedents'
    /// degrees from 1, in input order.
    fn fire(&mut self, conjunction: impl Fn(f64, f64) -> f64) {
        let mut start = 0;
        for (firing, &end) in self.firing.iter_mut().zip(&self.antecedent_ends) {
            *firing = self.antecedent_degrees[start..end]
                .iter()
                .fold(1.0, |strength, &degree| {
                    conjunction(strength, self.degrees[degree])
                });
            start = end;
        }
    }
}

/// `(Σ y_k·μ(y_k), Σ μ(y_k))` over the centroid samples `y_k` of `output`, with
/// `μ(y)` the `aggregation` (from 0) of `implication(w, μ_term(y))` over the
/// fired `(w, term)` sets. Samples outside every fired set's support have
/// μ = 0 and add exactly nothing (the sums never hold −0), so only the span of
/// the supports is sampled, in the same order.
fn centroid(
    output: &Variable,
    fired: &[(f64, usize)],
    resolution: usize,
    implication: impl Fn(f64, f64) -> f64,
    aggregation: impl Fn(f64, f64) -> f64,
) -> (f64, f64) {
    let terms = output.terms();
    let (min, max) = output.range();
    let step = (max - min) / resolution as f64;
    let y = |k: usize| min + (k as f64 + 0.5) * step;
    let (lo, hi) = fired
        .iter()
        .map(|&(_, term)| terms[term].membership.support())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (a, b)| {
            (lo.min(a), hi.max(b))
        });
    // The first sample ≥ lo and the first one > hi, from an estimate within one.
    let first_at_least = |bound: f64, strict: bool| {
        let outside = |k: usize| if strict { y(k) <= bound } else { y(k) < bound };
        let estimate = ((bound - min) / step - 0.5).floor();
        let mut k = if estimate.is_nan() || estimate < 0.0 {
            0
        } else {
            (estimate as usize).min(resolution)
        };
        while k > 0 && !outside(k - 1) {
            k -= 1;
        }
        while k < resolution && outside(k) {
            k += 1;
        }
        k
    };
    let (start, end) = (first_at_least(lo, false), first_at_least(hi, true));
    (start..end).fold((0.0, 0.0), |(sum, total), k| {
        let y = y(k);
        let mu = fired.iter().fold(0.0, |mu, &(w, term)| {
            aggregation(mu, implication(w, terms[term].membership.degree(y)))
        });
        (sum + y * mu, total + mu)
    })
}

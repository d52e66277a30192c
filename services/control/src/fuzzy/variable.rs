//! Linguistic variables: a universe of discourse and its named fuzzy sets.

use super::Membership;

/// A named fuzzy set of a [`Variable`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Term {
    pub name: &'static str,
    pub membership: Membership,
}

/// A variable over the universe `[min, max]` with its terms, in rule-index
/// order. Validated when a [`FuzzySystem`](super::FuzzySystem) is built.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    name: &'static str,
    min: f64,
    max: f64,
    terms: Vec<Term>,
}

impl Variable {
    pub fn new(name: &'static str, min: f64, max: f64) -> Self {
        Self {
            name,
            min,
            max,
            terms: Vec::new(),
        }
    }

    /// Appends a term; rules refer to it by its index, counted from 0.
    pub fn term(mut self, name: &'static str, membership: Membership) -> Self {
        self.terms.push(Term { name, membership });
        self
    }

    /// `names.len()` equally spaced sets over `[min, max]`: triangles that
    /// cross at μ = ½, and half-triangle shoulders at the edges (1 on the edge).
    /// Inside the universe these equal MATLAB's default evenly spaced `trimf`
    /// sets, whose end triangles are centred on the edges.
    pub fn uniform(name: &'static str, min: f64, max: f64, names: &[&'static str]) -> Self {
        let last = names.len().saturating_sub(1);
        let step = (max - min) / last.max(1) as f64;
        let centre = |index: usize| min + index as f64 * step;
        names
            .iter()
            .enumerate()
            .fold(Self::new(name, min, max), |variable, (index, &term)| {
                let left = if index == 0 { min } else { centre(index - 1) };
                let right = if index == last {
                    max
                } else {
                    centre(index + 1)
                };
                variable.term(term, Membership::triangle(left, centre(index), right))
            })
    }

    pub fn name(&self) -> &'static str {
        self.name
    }

    /// The universe of discourse `(min, max)`.
    pub fn range(&self) -> (f64, f64) {
        (self.min, self.max)
    }

    pub fn terms(&self) -> &[Term] {
        &self.terms
    }

    pub(super) fn has_valid_range(&self) -> bool {
        self.min.is_finite() && self.max.is_finite() && self.min < self.max
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_partition_sums_to_one_with_shoulders_at_the_edges() {
        let names = ["N", "Z", "P"];
        let variable = Variable::uniform("x", -1.0, 1.0, &names);
        let terms = variable.terms();
        assert_eq!(terms.len(), 3);
        assert_eq!(
            terms[0].membership,
            Membership::trapezoid(-1.0, -1.0, -1.0, 0.0)
        );
        assert_eq!(terms[1].membership, Membership::triangle(-1.0, 0.0, 1.0));
        assert_eq!(
            terms[2].membership,
            Membership::trapezoid(0.0, 1.0, 1.0, 1.0)
        );
        for step in 0..=40 {
            let x = -1.0 + step as f64 * 0.05;
            let sum: f64 = terms.iter().map(|term| term.membership.degree(x)).sum();
            assert!((sum - 1.0).abs() < 1e-12, "x = {x}: {sum}");
        }
        assert_eq!(terms[0].membership.degree(-1.0), 1.0);
        assert_eq!(terms[2].membership.degree(1.0), 1.0);
    }
}

//! Which links a profile applies to, and when.

use crate::LinkProfile;

/// A name pattern in which `*` matches any run of characters (also none) and every
/// other character itself, e.g. `drone-*` or `fleetlab/*/pose`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pattern(String);

impl Pattern {
    pub fn new(text: &str) -> Self {
        Self(text.to_owned())
    }

    pub fn as_str(&self) -> &str {
        &self.0
    }

    pub fn matches(&self, name: &str) -> bool {
        let mut parts = self.0.split('*');
        let Some(mut rest) = parts.next().and_then(|first| name.strip_prefix(first)) else {
            return false;
        };
        let Some(last) = parts.next_back() else {
            return rest.is_empty();
        };
        // Placing each middle part as early as possible leaves the most room for the rest.
        for part in parts {
            match rest.find(part) {
                Some(at) => rest = &rest[at + part.len()..],
                None => return false,
            }
        }
        rest.ends_with(last)
    }
}

/// A profile for the directed links that match, over a window of sim time.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkRule {
    /// The sending process.
    pub from: Pattern,
    /// The receiving process.
    pub to: Pattern,
    pub service: Pattern,
    pub profile: LinkProfile,
    /// The rule applies from `from_ns` (inclusive) until `until_ns` (exclusive; `u64::MAX`:
    /// to the end of the run), in ns of sim time.
    pub from_ns: u64,
    pub until_ns: u64,
    /// Where the rule comes from, e.g. `network.links[0]`.
    pub origin: String,
}

impl LinkRule {
    pub fn matches(&self, service: &str, sender: &str, receiver: &str) -> bool {
        self.service.matches(service) && self.from.matches(sender) && self.to.matches(receiver)
    }

    pub fn applies_at(&self, t_ns: u64) -> bool {
        (self.from_ns..self.until_ns).contains(&t_ns)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_match_with_wildcards() {
        let cases = [
            ("drone-*", "drone-1", true),
            ("drone-*", "drone-", true),
            ("drone-*", "ugv", false),
            ("ugv", "ugv", true),
            ("ugv", "ugv-2", false),
            ("*", "", true),
            ("*/pose", "fleetlab/drone-1/pose", true),
            ("fleetlab/*/pose", "fleetlab/drone-1/posex", false),
            ("a*b*b", "abb", true),
            ("a*b*b", "ab", false),
            ("*ab*", "xxaxab", true),
        ];
        for (pattern, name, expected) in cases {
            assert_eq!(
                Pattern::new(pattern).matches(name),
                expected,
                "{pattern} ~ {name}"
            );
        }
    }
}

//! The span-preserving TOML document behind the loader: syntax errors, a
//! deserialisation that reports every type error instead of the first, and the
//! mapping between byte spans and field paths (`vehicles[1].sensors.mocap.rate_hz`).

use std::fmt::Write as _;
use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;
use toml::de::{DeArray, DeTable, DeValue, ValueDeserializer};

type Node<'a> = Spanned<DeValue<'a>>;

/// Where the file holds internally tagged enums (a `kind` key naming the
/// variant); `[]` stands for every element of an array.
const TAGGED_TABLES: [&[&str]; 2] = [
    &["world", "obstacles", "[]"],
    &["vehicles", "[]", "control"],
];

/// A mistake at a byte span of the text.
#[derive(Debug)]
pub(crate) struct Problem {
    pub span: Range<usize>,
    pub field: Option<String>,
    pub message: String,
}

/// A parsed document; every key and value keeps its byte span.
pub(crate) struct Document<'a> {
    root: Node<'a>,
}

impl<'a> Document<'a> {
    /// Parses `text`, or returns every syntax error found.
    pub(crate) fn parse(text: &'a str) -> Result<Self, Vec<Problem>> {
        let (root, errors) = DeTable::parse_recoverable(text);
        if errors.is_empty() {
            let span = root.span();
            Ok(Self {
                root: Spanned::new(span, DeValue::Table(root.into_inner())),
            })
        } else {
            Err(errors
                .iter()
                .map(|e| Problem {
                    span: e.span().unwrap_or(0..0),
                    field: None,
                    message: e.message().to_owned(),
                })
                .collect())
        }
    }

    /// Deserialises the whole document as `T`, or returns every type error.
    ///
    /// serde stops at the first error, so after each one the offending entry is
    /// removed and deserialisation restarts. Removing a required field makes its
    /// table fail with "missing field": that error repeats a reported one and is
    /// dropped, the table being removed in turn.
    pub(crate) fn deserialize<T: Deserialize<'a>>(&self) -> Result<T, Vec<Problem>> {
        let mut working = self.root.clone();
        let mut removed_keys: Vec<(Range<usize>, String)> = Vec::new();
        let mut problems = Vec::new();
        loop {
            let result = externally_tagged(working.clone()).and_then(|root| {
                T::deserialize(ValueDeserializer::from(root)).map_err(|e| SpanError {
                    span: e.span().unwrap_or(0..0),
                    message: e.message().to_owned(),
                })
            });
            let error = match result {
                Ok(value) if problems.is_empty() => return Ok(value),
                Ok(_) => return Err(problems),
                Err(error) => error,
            };
            let missing = error
                .message
                .strip_prefix("missing field `")
                .and_then(|rest| rest.strip_suffix('`'));
            let already_reported = missing.is_some_and(|key| {
                removed_keys
                    .iter()
                    .any(|(table, removed)| *table == error.span && removed == key)
            });
            if !already_reported {
                problems.push(Problem {
                    field: self.field_at(&error.span),
                    span: error.span.clone(),
                    message: error.message,
                });
            }
            let culprit = locate(&working, &error.span);
            let Some(parent_span) = remove(&mut working, &culprit) else {
                return Err(problems);
            };
            if let Some(Segment::Key(key)) = culprit.last() {
                removed_keys.push((parent_span, key.clone()));
            }
        }
    }

    /// The path of the field that `span` designates; `None` for the document itself.
    pub(crate) fn field_at(&self, span: &Range<usize>) -> Option<String> {
        let path = locate(&self.root, span);
        (!path.is_empty()).then(|| render(&path))
    }

    /// The span of the value at `field`, or of its nearest ancestor present in the
    /// file when the value itself was left to its default.
    pub(crate) fn span_of(&self, field: &str) -> Range<usize> {
        let mut node = &self.root;
        for segment in parse_path(field) {
            let child = match (node.get_ref(), &segment) {
                (DeValue::Table(table), Segment::Key(key)) => table.get(key.as_str()),
                (DeValue::Array(items), Segment::Index(i)) => items.get(*i),
                _ => None,
            };
            match child {
                Some(child) => node = child,
                None => break,
            }
        }
        node.span()
    }
}

/// A deserialisation error before it is attributed to a field.
struct SpanError {
    span: Range<usize>,
    message: String,
}

#[derive(Debug, Clone, PartialEq)]
enum Segment {
    Key(String),
    Index(usize),
}

fn render(path: &[Segment]) -> String {
    let mut text = String::new();
    for segment in path {
        match segment {
            Segment::Key(key) if text.is_empty() => text.push_str(key),
            Segment::Key(key) => write!(text, ".{key}").expect("writing to a String"),
            Segment::Index(i) => write!(text, "[{i}]").expect("writing to a String"),
        }
    }
    text
}

/// Splits `a.b[1].c` into segments; keys of the format contain no `.` nor `[`.
fn parse_path(path: &str) -> Vec<Segment> {
    let mut segments = Vec::new();
    for part in path.split('.').filter(|p| !p.is_empty()) {
        let mut pieces = part.split('[');
        if let Some(key) = pieces.next().filter(|k| !k.is_empty()) {
            segments.push(Segment::Key(key.to_owned()));
        }
        segments.extend(
            pieces.filter_map(|index| index.trim_end_matches(']').parse().ok().map(Segment::Index)),
        );
    }
    segments
}

/// The path of the entry that `span` designates: the deepest key or value with
/// exactly this span, else the smallest value containing it (empty: the root).
fn locate(root: &Node<'_>, span: &Range<usize>) -> Vec<Segment> {
    struct Best {
        path: Vec<Segment>,
        exact: bool,
        len: usize,
    }
    fn consider(best: &mut Best, path: &[Segment], candidate: Range<usize>, span: &Range<usize>) {
        let exact = candidate == *span;
        let contains = candidate.start <= span.start && span.end <= candidate.end;
        let better = if exact {
            !best.exact || path.len() >= best.path.len()
        } else {
            contains && !best.exact && candidate.len() <= best.len
        };
        if better {
            *best = Best {
                path: path.to_vec(),
                exact,
                len: candidate.len(),
            };
        }
    }
    fn visit(node: &Node<'_>, path: &mut Vec<Segment>, span: &Range<usize>, best: &mut Best) {
        consider(best, path, node.span(), span);
        match node.get_ref() {
            DeValue::Table(table) => {
                for (key, value) in table.iter() {
                    path.push(Segment::Key(key.get_ref().to_string()));
                    consider(best, path, key.span(), span);
                    visit(value, path, span, best);
                    path.pop();
                }
            }
            DeValue::Array(items) => {
                for (i, item) in items.iter().enumerate() {
                    path.push(Segment::Index(i));
                    visit(item, path, span, best);
                    path.pop();
                }
            }
            _ => {}
        }
    }
    let mut best = Best {
        path: Vec::new(),
        exact: false,
        len: usize::MAX,
    };
    visit(root, &mut Vec::new(), span, &mut best);
    best.path
}

/// Removes the entry at `path`, returning the span of the table or array that
/// held it; `None` if `path` is the root or does not exist.
fn remove(root: &mut Node<'_>, path: &[Segment]) -> Option<Range<usize>> {
    let (last, parents) = path.split_last()?;
    let mut node = root;
    for segment in parents {
        node = match (node.get_mut(), segment) {
            (DeValue::Table(table), Segment::Key(key)) => table.get_mut(key.as_str())?,
            (DeValue::Array(items), Segment::Index(i)) => items.get_mut(*i)?,
            _ => return None,
        };
    }
    let span = node.span();
    match (node.get_mut(), last) {
        (DeValue::Table(table), Segment::Key(key)) => {
            table.remove(key.as_str())?;
        }
        (DeValue::Array(items), Segment::Index(index)) => {
            let kept: DeArray<'_> = std::mem::replace(items, DeArray::new())
                .into_iter()
                .enumerate()
                .filter_map(|(i, item)| (i != *index).then_some(item))
                .collect();
            *items = kept;
        }
        _ => return None,
    }
    Some(span)
}

/// Rewrites every tagged table `{ kind = "box", center = … }` into serde's
/// externally tagged form `{ box = { center = … } }`, keeping the spans, so that
/// errors inside a variant point at the field rather than at the whole table.
fn externally_tagged(mut root: Node<'_>) -> Result<Node<'_>, SpanError> {
    for pattern in TAGGED_TABLES {
        retag_at(&mut root, pattern)?;
    }
    Ok(root)
}

fn retag_at(node: &mut Node<'_>, pattern: &[&str]) -> Result<(), SpanError> {
    let Some((first, rest)) = pattern.split_first() else {
        return retag(node);
    };
    match (node.get_mut(), *first) {
        (DeValue::Array(items), "[]") => {
            for item in items.iter_mut() {
                retag_at(item, rest)?;
            }
        }
        (DeValue::Table(table), key) => {
            if let Some(child) = table.get_mut(key) {
                retag_at(child, rest)?;
            }
        }
        _ => {}
    }
    Ok(())
}

fn retag(node: &mut Node<'_>) -> Result<(), SpanError> {
    let span = node.span();
    let DeValue::Table(table) = node.get_mut() else {
        return Err(SpanError {
            span,
            message: format!(
                "invalid type: {}, expected a table with a `kind`",
                node.get_ref().type_str()
            ),
        });
    };
    let kind = table.remove("kind").ok_or_else(|| SpanError {
        span: span.clone(),
        message: "missing field `kind`".to_owned(),
    })?;
    let DeValue::String(variant) = kind.get_ref() else {
        return Err(SpanError {
            span: kind.span(),
            message: format!(
                "invalid type: {}, expected a string naming the kind",
                kind.get_ref().type_str()
            ),
        });
    };
    let fields = std::mem::take(table);
    table.insert(
        Spanned::new(kind.span(), variant.clone()),
        Spanned::new(span, DeValue::Table(fields)),
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_render_and_parse_back() {
        let path = "vehicles[1].sensors.mocap.rate_hz";
        assert_eq!(render(&parse_path(path)), path);
        assert_eq!(
            parse_path("world.bounds.max[2]"),
            [
                Segment::Key("world".into()),
                Segment::Key("bounds".into()),
                Segment::Key("max".into()),
                Segment::Index(2)
            ]
        );
    }

    #[test]
    fn a_span_designates_the_deepest_entry_with_that_span() {
        let text = "[[vehicles]]\nname = \"a\"\n";
        let document = Document::parse(text).expect("valid TOML");
        // `[[vehicles]]` is the span of both the array and its first element.
        assert_eq!(document.field_at(&(0..12)).as_deref(), Some("vehicles[0]"));
        assert_eq!(
            document.field_at(&(20..23)).as_deref(),
            Some("vehicles[0].name")
        );
    }
}

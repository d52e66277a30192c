//! What a sweep runs, sans-IO: the seed list (`1..20`, `1,4,7`, `1..5,9`), the
//! `--vary KEY=V1,V2,…` grid over scenario values addressed by their TOML path, and
//! the scenario text of each grid point.

use std::fmt;

/// A `--seeds` list: comma-separated seeds and inclusive ranges `A..B` (or `A..=B`),
/// in the order given, duplicates removed.
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, String> {
    let mut seeds = Vec::new();
    for part in text.split(',').map(str::trim) {
        let number = |s: &str| {
            s.trim()
                .parse::<u64>()
                .map_err(|_| format!("{s:?} in --seeds {text:?} is not a seed (an integer ≥ 0)"))
        };
        match part.split_once("..") {
            Some((first, last)) => {
                let (first, last) = (number(first)?, number(last.trim_start_matches('='))?);
                if last < first {
                    return Err(format!("--seeds range {part:?} is empty"));
                }
                if last - first >= MAX_SEEDS {
                    return Err(format!(
                        "--seeds range {part:?} has more than {MAX_SEEDS} seeds"
                    ));
                }
                seeds.extend(first..=last);
            }
            None => seeds.push(number(part)?),
        }
    }
    let mut seen = std::collections::HashSet::new();
    seeds.retain(|s| seen.insert(*s));
    Ok(seeds)
}

/// More seeds than anyone runs on one machine: a typo such as `1..1000000000`.
const MAX_SEEDS: u64 = 100_000;

/// One `--vary KEY=V1,V2,…`: a scenario value by its TOML path and the values it takes.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Vary {
    pub key: String,
    /// Each value as TOML source text (`4`, `0.1`, `true`, `"wifi"`, `[1, 2]`).
    pub values: Vec<String>,
}

impl std::str::FromStr for Vary {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let (key, values) = text
            .split_once('=')
            .ok_or_else(|| format!("--vary {text:?}: expected KEY=V1,V2,…"))?;
        let key = key.trim();
        parse_path(key)?;
        let values: Vec<String> = split_top_level(values)
            .into_iter()
            .map(|v| v.trim().to_owned())
            .collect();
        if values.iter().any(String::is_empty) {
            return Err(format!("--vary {text:?}: an empty value"));
        }
        for value in &values {
            toml_value(value).map_err(|e| format!("--vary {key}: {e}"))?;
        }
        Ok(Self {
            key: key.to_owned(),
            values,
        })
    }
}

/// One point of the grid: a value for each varied key.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Variant {
    pub index: usize,
    /// `(key, value)` in the order of the `--vary` options.
    pub assignments: Vec<(String, String)>,
}

impl fmt::Display for Variant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.assignments.is_empty() {
            return f.write_str("(as written)");
        }
        let parts: Vec<String> = self
            .assignments
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        f.write_str(&parts.join(" "))
    }
}

/// Every combination of the varied values, the first key varying slowest; one empty
/// variant when nothing is varied.
pub fn variants(vary: &[Vary]) -> Vec<Variant> {
    let mut grid: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for v in vary {
        grid = grid
            .into_iter()
            .flat_map(|point| {
                v.values.iter().map(move |value| {
                    let mut point = point.clone();
                    point.push((v.key.clone(), value.clone()));
                    point
                })
            })
            .collect();
    }
    grid.into_iter()
        .enumerate()
        .map(|(index, assignments)| Variant { index, assignments })
        .collect()
}

/// The scenario `text` with the variant's values set. Tables missing on the way are
/// created; whether the result is a valid scenario is the validator's to say.
pub fn apply(text: &str, variant: &Variant) -> Result<String, String> {
    let document: toml::Table =
        toml::from_str(text).map_err(|e| format!("the scenario is not TOML: {e}"))?;
    let mut root = toml::Value::Table(document);
    for (key, value) in &variant.assignments {
        set(&mut root, key, toml_value(value)?)?;
    }
    toml::to_string(&root).map_err(|e| format!("cannot write the varied scenario: {e}"))
}

/// A path segment: a table key or an array index (`vehicles[0].mass`, `vehicles.0.mass`).
#[derive(Debug, Clone, PartialEq)]
enum Segment {
    Key(String),
    Index(usize),
}

fn parse_path(path: &str) -> Result<Vec<Segment>, String> {
    let bad = |why: String| format!("key {path:?}: {why}");
    let mut segments = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        if name.is_empty() {
            return Err(bad("an empty name".into()));
        }
        segments.push(match name.parse() {
            Ok(index) => Segment::Index(index),
            Err(_) => Segment::Key(name.to_owned()),
        });
        while let Some(open) = rest.strip_prefix('[') {
            let (index, after) = open
                .split_once(']')
                .ok_or_else(|| bad("unclosed '['".into()))?;
            let index = index
                .parse()
                .map_err(|_| bad(format!("{index:?} is not an array index")))?;
            segments.push(Segment::Index(index));
            rest = after;
        }
        if !rest.is_empty() {
            return Err(bad(format!("unexpected {rest:?}")));
        }
    }
    Ok(segments)
}

fn set(root: &mut toml::Value, path: &str, value: toml::Value) -> Result<(), String> {
    let segments = parse_path(path)?;
    let (last, walk) = segments.split_last().expect("a path has a segment");
    let mut here = root;
    for (depth, segment) in walk.iter().enumerate() {
        let at = || join(&segments[..depth]);
        here = match (segment, here) {
            (Segment::Key(key), toml::Value::Table(table)) => table
                .entry(key.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new())),
            (Segment::Index(index), toml::Value::Array(array)) => {
                let len = array.len();
                array.get_mut(*index).ok_or_else(|| {
                    format!("key {path:?}: {} has {len} entries, no [{index}]", at())
                })?
            }
            (_, other) => {
                return Err(format!(
                    "key {path:?}: {} is {}, not {}",
                    at(),
                    with_article(other.type_str()),
                    with_article(expected(segment))
                ));
            }
        };
    }
    match (last, here) {
        (Segment::Key(key), toml::Value::Table(table)) => {
            table.insert(key.clone(), value);
            Ok(())
        }
        (Segment::Index(index), toml::Value::Array(array)) if *index < array.len() => {
            array[*index] = value;
            Ok(())
        }
        (segment, other) => Err(format!(
            "key {path:?}: cannot set {} in {}",
            join(std::slice::from_ref(segment)),
            with_article(other.type_str())
        )),
    }
}

fn expected(segment: &Segment) -> &'static str {
    match segment {
        Segment::Key(_) => "table",
        Segment::Index(_) => "array",
    }
}

fn with_article(noun: &str) -> String {
    let article = if noun.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {noun}")
}

/// The path of `segments`; the empty path is the scenario itself.
fn join(segments: &[Segment]) -> String {
    if segments.is_empty() {
        return "the scenario".to_owned();
    }
    let mut out = String::new();
    for segment in segments {
        match segment {
            Segment::Key(key) => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(key);
            }
            Segment::Index(index) => out.push_str(&format!("[{index}]")),
        }
    }
    out
}

/// A `--vary` value as TOML: `4`, `0.1`, `true`, `"x"`, `[1, 2]`, `{ a = 1 }`; a bare
/// word that is none of these is a string.
fn toml_value(text: &str) -> Result<toml::Value, String> {
    #[derive(serde::Deserialize)]
    struct Holder {
        v: toml::Value,
    }
    match toml::from_str::<Holder>(&format!("v = {text}")) {
        Ok(holder) => Ok(holder.v),
        Err(_)
            if text
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_./".contains(c)) =>
        {
            Ok(toml::Value::String(text.to_owned()))
        }
        Err(e) => Err(format!("{text:?} is not a TOML value: {}", e.message())),
    }
}

/// Splits at commas outside brackets, braces and quotes.
fn split_top_level(text: &str) -> Vec<&str> {
    let (mut parts, mut depth, mut quoted, mut start) = (Vec::new(), 0i32, None, 0);
    for (i, c) in text.char_indices() {
        match (c, quoted) {
            ('"' | '\'', None) => quoted = Some(c),
            (q, Some(open)) if q == open => quoted = None,
            ('[' | '{', None) => depth += 1,
            (']' | '}', None) => depth -= 1,
            (',', None) if depth == 0 => {
                parts.push(&text[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&text[start..]);
    parts
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_are_lists_and_inclusive_ranges() {
        assert_eq!(parse_seeds("1..5").unwrap(), vec![1, 2, 3, 4, 5]);
        assert_eq!(parse_seeds("1..=3").unwrap(), vec![1, 2, 3]);
        assert_eq!(parse_seeds("7, 3,1..2,3").unwrap(), vec![7, 3, 1, 2]);
        assert_eq!(parse_seeds("4").unwrap(), vec![4]);
        for bad in ["", "1..", "5..1", "x", "-1", "1..1000000000"] {
            assert!(parse_seeds(bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn vary_values_are_toml_split_at_top_level_commas() {
        let vary: Vary = "formation.workers=4,8, 12".parse().unwrap();
        assert_eq!(vary.key, "formation.workers");
        assert_eq!(vary.values, ["4", "8", "12"]);
        let vary: Vary = "world.gravity_vector=[0, 0, -9.81],[0,0,-1.6]"
            .parse()
            .unwrap();
        assert_eq!(vary.values, ["[0, 0, -9.81]", "[0,0,-1.6]"]);
        let vary: Vary = r#"x.name="a,b",plain"#.parse().unwrap();
        assert_eq!(vary.values, [r#""a,b""#, "plain"]);
        for bad in ["novalue", "a=", "a=1,,2", "=1", "a..b=1", "a[x]=1", "a=[1,"] {
            assert!(bad.parse::<Vary>().is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn the_grid_is_every_combination_first_key_slowest() {
        let vary = [
            "a=1,2".parse::<Vary>().unwrap(),
            "b=x,y,z".parse::<Vary>().unwrap(),
        ];
        let grid = variants(&vary);
        assert_eq!(grid.len(), 6);
        assert_eq!(grid[0].to_string(), "a=1 b=x");
        assert_eq!(grid[5].to_string(), "a=2 b=z");
        assert!(grid.iter().enumerate().all(|(i, v)| v.index == i));
        assert_eq!(variants(&[]).len(), 1);
        assert_eq!(variants(&[])[0].to_string(), "(as written)");
    }

    fn variant(assignments: &[(&str, &str)]) -> Variant {
        Variant {
            index: 0,
            assignments: assignments
                .iter()
                .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
                .collect(),
        }
    }

    #[test]
    fn apply_sets_values_by_path_through_tables_and_arrays() {
        let text = "name = \"s\"\n[world]\ngravity = 9.81\n[[vehicles]]\nname = \"a\"\n[[vehicles]]\nname = \"b\"\nmass = 1.0\n";
        let out = apply(
            text,
            &variant(&[
                ("world.gravity", "1.6"),
                ("vehicles[1].mass", "2"),
                ("vehicles.0.name", "c"),
                ("network.profiles.wifi.loss", "0.1"),
            ]),
        )
        .unwrap();
        let table: toml::Table = toml::from_str(&out).unwrap();
        assert_eq!(table["world"]["gravity"].as_float(), Some(1.6));
        assert_eq!(table["vehicles"][1]["mass"].as_integer(), Some(2));
        assert_eq!(table["vehicles"][0]["name"].as_str(), Some("c"));
        assert_eq!(
            table["network"]["profiles"]["wifi"]["loss"].as_float(),
            Some(0.1)
        );
        assert_eq!(table["name"].as_str(), Some("s"));
    }

    #[test]
    fn apply_names_the_part_of_a_path_that_does_not_fit() {
        let text = "[world]\ngravity = 9.81\n[[vehicles]]\nname = \"a\"\n";
        let err = apply(text, &variant(&[("vehicles[3].mass", "1")])).unwrap_err();
        assert!(err.contains("has 1 entries, no [3]"), "{err}");
        let err = apply(text, &variant(&[("world.gravity.x", "1")])).unwrap_err();
        assert!(err.contains("cannot set x in a float"), "{err}");
        let err = apply(text, &variant(&[("world[0].x", "1")])).unwrap_err();
        assert!(err.contains("world is a table, not an array"), "{err}");
        assert!(apply("not = = toml", &variant(&[])).is_err());
    }
}

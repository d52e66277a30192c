//! Property: loading never panics, whatever the file. The shipped scenarios are
//! mutated (numbers to NaN, infinities, huge, tiny, negative or zero; keys
//! removed; values of another type), deterministically seeded, and every mutant
//! is loaded and, when accepted, planned; every rejection is located.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use scenario::Scenario;
use toml::{Table, Value};

const MUTANTS: usize = 600;
const SEED: u64 = 19;

/// SplitMix64: a fixed, dependency-free stream.
struct Stream(u64);

impl Stream {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

fn shipped() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("readable directory") {
            let path = entry.expect("directory entry").path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "toml") {
                out.push(path);
            }
        }
    }
    let mut files = Vec::new();
    walk(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios"),
        &mut files,
    );
    files.sort();
    files
}

/// A path to a value: table keys and array indices.
#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

fn paths(value: &Value, at: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    match value {
        Value::Table(table) => {
            for (key, child) in table {
                at.push(Step::Key(key.clone()));
                out.push(at.clone());
                paths(child, at, out);
                at.pop();
            }
        }
        Value::Array(items) => {
            for (i, child) in items.iter().enumerate() {
                at.push(Step::Index(i));
                out.push(at.clone());
                paths(child, at, out);
                at.pop();
            }
        }
        _ => {}
    }
}

/// The parent of `path`'s value, and the last step.
fn parent<'a>(root: &'a mut Value, path: &'a [Step]) -> Option<(&'a mut Value, &'a Step)> {
    let (last, steps) = path.split_last()?;
    let mut node = root;
    for step in steps {
        node = match (node, step) {
            (Value::Table(t), Step::Key(k)) => t.get_mut(k)?,
            (Value::Array(a), Step::Index(i)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some((node, last))
}

/// A value of another kind, or an extreme number.
fn replacement(old: &Value, stream: &mut Stream) -> Value {
    const NUMBERS: [f64; 10] = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e308,
        -1e308,
        1e-300,
        0.0,
        -1.0,
        9.2e18,
        2e9,
    ];
    const INTEGERS: [i64; 5] = [0, -1, i64::MAX, i64::MIN, 1 << 40];
    match (old, stream.below(4)) {
        (Value::Float(_) | Value::Integer(_), 0 | 1) => {
            Value::Float(NUMBERS[stream.below(NUMBERS.len())])
        }
        (Value::Float(_) | Value::Integer(_), 2) => {
            Value::Integer(INTEGERS[stream.below(INTEGERS.len())])
        }
        (Value::String(s), 0) => Value::String(s.repeat(40)),
        (Value::String(_), 1) => Value::String(String::new()),
        _ => match stream.below(5) {
            0 => Value::String("x".into()),
            1 => Value::Boolean(true),
            2 => Value::Array(vec![Value::Float(f64::NAN)]),
            3 => Value::Table(Table::new()),
            _ => Value::Integer(-1),
        },
    }
}

fn mutate(root: &mut Value, stream: &mut Stream) {
    let mut all = Vec::new();
    paths(root, &mut Vec::new(), &mut all);
    let path = all[stream.below(all.len())].clone();
    let remove = stream.below(4) == 0;
    let Some((node, last)) = parent(root, &path) else {
        return;
    };
    match (node, last) {
        (Value::Table(t), Step::Key(k)) if remove => {
            t.remove(k);
        }
        (Value::Array(a), Step::Index(i)) if remove => {
            a.remove(*i);
        }
        (Value::Table(t), Step::Key(k)) => {
            let new = replacement(&t[k], stream);
            t.insert(k.clone(), new);
        }
        (Value::Array(a), Step::Index(i)) => {
            let new = replacement(&a[*i], stream);
            a[*i] = new;
        }
        _ => {}
    }
}

#[test]
fn no_mutant_makes_loading_panic() {
    let originals: Vec<(PathBuf, Value)> = shipped()
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path).expect("readable scenario");
            let value = Value::Table(text.parse::<Table>().expect("shipped TOML parses"));
            (path, value)
        })
        .collect();
    let mut stream = Stream(SEED);
    let (mut accepted, mut rejected) = (0, 0);
    for n in 0..MUTANTS {
        let (path, original) = &originals[stream.below(originals.len())];
        let mut value = original.clone();
        for _ in 0..=stream.below(3) {
            mutate(&mut value, &mut stream);
        }
        let text = toml::to_string(&value).expect("a TOML table serialises");
        let loaded = catch_unwind(AssertUnwindSafe(|| {
            Scenario::from_str(&text, "mutant.toml").map(|s| s.processes().len())
        }));
        match loaded {
            Err(_) => panic!(
                "mutant {n} of {} panicked the loader:\n{text}",
                path.display()
            ),
            Ok(Ok(_)) => accepted += 1,
            Ok(Err(errors)) => {
                rejected += 1;
                for error in errors.errors() {
                    assert!(error.line > 0, "mutant {n}: unlocated {error}\n{text}");
                }
            }
        }
    }
    // The mutations reach both sides of validation.
    assert!(
        accepted > 0 && rejected > MUTANTS / 2,
        "{accepted} accepted, {rejected} rejected"
    );
}

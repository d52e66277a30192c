//! Chaos campaigns: `[chaos]` draws process faults and partitions from the run
//! seed — which kinds, how many, when, on what — so that `lab sweep` can judge a
//! system under random failures. `lab run` resolves them like `[generate]`: the
//! drawn faults are appended to `[[faults]]` and `[chaos]` goes, so the run
//! directory's `scenario.resolved.toml` names every fault the run had and repeats
//! it exactly.
//!
//! The draw is one ChaCha8 stream of its own ("chaos"), so adding chaos to a
//! scenario leaves its generated scene as it was. Entries are drawn in file order;
//! each draws its count, then per fault its time, its target and its duration.

use netem::OutageMode;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

use crate::{Fault, FaultAction, Scenario};

/// The ChaCha8 stream of the chaos draw ("chaos" in ASCII).
const CHAOS_STREAM: u64 = 0x63_6861_6f73;

/// Drawn times and durations are whole milliseconds: the resolved file stays
/// readable, and a fault still lands inside its tick.
const STEPS_PER_S: f64 = 1000.0;
const RESOLUTION_S: f64 = 1.0 / STEPS_PER_S;

/// `[chaos]`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Chaos {
    /// Faults begin at or after this sim time (s). Default 0.
    #[serde(default)]
    pub from_s: f64,
    /// Faults begin before this sim time (s). Default: the scenario's duration.
    pub until_s: Option<f64>,
    /// The kinds of fault, drawn in order.
    pub faults: Vec<ChaosFault>,
}

/// `[[chaos.faults]]`: between `count[0]` and `count[1]` faults of one action.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChaosFault {
    /// `kill`, `terminate`, `pause` or `partition`.
    pub action: FaultAction,
    /// `[min, max]` faults of this kind per run, both inclusive.
    pub count: [u32; 2],
    /// Process faults: the processes drawn from. Default: every process but the
    /// world.
    pub processes: Option<Vec<String>>,
    /// Partitions: the links drawn from, each written as in `[[faults]]`.
    pub links: Option<Vec<String>>,
    /// `[min, max]` duration of a pause or partition (s of sim time).
    pub for_s: Option<[f64; 2]>,
    /// Partitions: what happens to samples sent meanwhile. Default drop.
    pub mode: Option<OutageMode>,
}

/// The actions `[chaos]` can draw.
pub const CHAOS_ACTIONS: [FaultAction; 4] = [
    FaultAction::Kill,
    FaultAction::Terminate,
    FaultAction::Pause,
    FaultAction::Partition,
];

impl Chaos {
    /// The window `[from_s, until_s)` faults begin in.
    pub fn window(&self, scenario: &Scenario) -> [f64; 2] {
        [self.from_s, self.until_s.unwrap_or(scenario.duration_s)]
    }
}

/// The faults `[chaos]` draws for `seed`, in draw order. `targets` are the
/// processes a process fault may hit when an entry names none.
pub fn draw(scenario: &Scenario, chaos: &Chaos, targets: &[String], seed: u64) -> Vec<Fault> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(CHAOS_STREAM);
    let [from, until] = chaos.window(scenario);
    let mut faults = Vec::new();
    for entry in &chaos.faults {
        let count = rng.random_range(entry.count[0]..=entry.count[1]);
        for _ in 0..count {
            // Rounding may not carry a fault out of its window.
            let at_s = whole(rng.random_range(from..until))
                .min(until - RESOLUTION_S)
                .max(from);
            let pick = |rng: &mut ChaCha8Rng, names: &[String]| {
                names[rng.random_range(0..names.len())].clone()
            };
            let (process, link) = if entry.action == FaultAction::Partition {
                let links = entry.links.as_deref().expect("validated");
                (None, Some(pick(&mut rng, links)))
            } else {
                let names = entry.processes.as_deref().unwrap_or(targets);
                (Some(pick(&mut rng, names)), None)
            };
            let for_s = entry
                .for_s
                .map(|[low, high]| whole(rng.random_range(low..=high)).max(RESOLUTION_S));
            faults.push(Fault {
                at_s,
                action: entry.action,
                process,
                link,
                service: "*".into(),
                for_s,
                mode: entry.mode,
                profile: None,
                times: None,
                delay_s: None,
            });
        }
    }
    faults
}

fn whole(seconds: f64) -> f64 {
    // Dividing (not multiplying by 0.001) gives the double nearest the decimal.
    (seconds * STEPS_PER_S).round() / STEPS_PER_S
}

/// `document` with the drawn faults appended to `[[faults]]` and `[chaos]` removed.
pub(crate) fn write(document: &mut toml::Table, faults: &[Fault]) -> Result<(), String> {
    document.remove("chaos");
    if faults.is_empty() {
        return Ok(());
    }
    let list = document
        .entry("faults")
        .or_insert_with(|| toml::Value::Array(Vec::new()))
        .as_array_mut()
        .ok_or("`faults` is not an array")?;
    for fault in faults {
        let mut table = toml::Table::new();
        table.insert("at_s".into(), fault.at_s.into());
        table.insert("action".into(), fault.action.as_str().into());
        if let Some(process) = &fault.process {
            table.insert("process".into(), process.as_str().into());
        }
        if let Some(link) = &fault.link {
            table.insert("link".into(), link.as_str().into());
        }
        if let Some(for_s) = fault.for_s {
            table.insert("for_s".into(), for_s.into());
        }
        if let Some(mode) = fault.mode {
            let mode = toml::Value::try_from(mode).map_err(|e| e.to_string())?;
            table.insert("mode".into(), mode);
        }
        list.push(toml::Value::Table(table));
    }
    Ok(())
}

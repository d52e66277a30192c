//! After a run: the processes' decision logs merged into `faults.jsonl`, and their
//! link reports joined into per-link totals for `summary.json`.
//!
//! Each link's totals must balance exactly, `delivered + held = sent − unseen −
//! injected drops − future drops − overflow drops + duplicates`:
//! `sent` is counted by the sender's publisher; the receiver counts what it took
//! from shared memory and what became of each sample (`taken + duplicates =
//! injected drops + future drops + delivered + held`, future drops being those
//! rejected for a stamp too far ahead of its present), and finds the overflow
//! drops as gaps in the sequence numbers (`taken + overflow = seen`, the span of
//! sequence numbers it saw);
//! `unseen = sent − seen` are the samples sent while it was not subscribed (before
//! it started, after it stopped). `balanced` says whether all of that holds. A link
//! one of whose sender incarnations left no report (it was killed) has no `sent`
//! and is incomplete; its receiver's own equations are still checked. Overflow
//! drops balance the books but are samples lost all the same: `overflowed` flags
//! a link that had any.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use serde_json::{Value, json};

use crate::inject::Injected;

/// Merges `RUN_DIR/faults/*.jsonl` and the supervisor's own injections into
/// `RUN_DIR/faults.jsonl`, ordered by sim time and then by content, so two runs
/// that made the same decisions write the same file. Returns the number of lines;
/// an error names the file.
pub fn merge_fault_logs(run_dir: &Path, injected: &[Injected]) -> Result<usize, String> {
    let mut lines: Vec<(u64, String)> = Vec::new();
    let dir = run_dir.join("faults");
    if dir.is_dir() {
        for path in files_in(&dir)? {
            let text = read(&path)?;
            for line in text.lines().filter(|line| !line.is_empty()) {
                let t_ns = serde_json::from_str::<Value>(line)
                    .ok()
                    .and_then(|value| value["t_ns"].as_u64())
                    .unwrap_or(u64::MAX);
                lines.push((t_ns, line.to_owned()));
            }
        }
    }
    for fault in injected {
        let line = serde_json::to_string(fault).map_err(|e| e.to_string())?;
        lines.push((fault.t_ns, line));
    }
    lines.sort();
    let mut text = String::new();
    for (_, line) in &lines {
        text.push_str(line);
        text.push('\n');
    }
    let merged = run_dir.join("faults.jsonl");
    std::fs::write(&merged, text).map_err(|e| format!("{}: {e}", merged.display()))?;
    if dir.is_dir() {
        std::fs::remove_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    Ok(lines.len())
}

/// The files in `dir`; an error names it.
fn files_in(dir: &Path) -> Result<Vec<std::path::PathBuf>, String> {
    let named = |e: std::io::Error| format!("{}: {e}", dir.display());
    std::fs::read_dir(dir)
        .map_err(named)?
        .map(|entry| entry.map(|e| e.path()).map_err(named))
        .collect()
}

fn read(path: &Path) -> Result<String, String> {
    std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))
}

#[derive(Deserialize)]
struct Report {
    process: String,
    incarnation: u32,
    published: Vec<Published>,
    links: Vec<Counts>,
}

#[derive(Deserialize)]
struct Published {
    service: String,
    sent: u64,
}

#[derive(Deserialize)]
struct Counts {
    service: String,
    class: String,
    sender: String,
    sender_incarnation: u32,
    first_seq: u64,
    last_seq: u64,
    taken: u64,
    delivered: u64,
    injected_drops: u64,
    outage_drops: u64,
    queue_drops: u64,
    future_drops: u64,
    invalid_drops: u64,
    duplicated: u64,
    delayed: u64,
    held: u64,
    overflow_drops: u64,
    reordered: u64,
    latency_min_ns: u64,
    latency_max_ns: u64,
}

#[derive(Default)]
struct Totals {
    /// The sender incarnations heard from.
    senders: std::collections::BTreeSet<u32>,
    seen: u64,
    taken: u64,
    delivered: u64,
    injected_drops: u64,
    outage_drops: u64,
    queue_drops: u64,
    future_drops: u64,
    invalid_drops: u64,
    duplicated: u64,
    delayed: u64,
    held: u64,
    overflow_drops: u64,
    reordered: u64,
    latency_min_ns: Option<u64>,
    latency_max_ns: u64,
}

/// The Wi-Fi and onboard links of the run with their totals, from
/// `RUN_DIR/links/*.json`. `station_sender` maps a sender that is not a process
/// (the motion-capture station) to the process that publishes for it. An error
/// names the file.
pub fn link_totals(run_dir: &Path, station_sender: &[(&str, &str)]) -> Result<Vec<Value>, String> {
    let dir = run_dir.join("links");
    let mut reports = Vec::new();
    if dir.is_dir() {
        for path in files_in(&dir)? {
            let report: Report = serde_json::from_str(&read(&path)?)
                .map_err(|e| format!("{}: {e}", path.display()))?;
            reports.push(report);
        }
    }
    let mut sent: BTreeMap<(&str, u32, &str), u64> = BTreeMap::new();
    for report in &reports {
        for published in &report.published {
            *sent
                .entry((
                    report.process.as_str(),
                    report.incarnation,
                    published.service.as_str(),
                ))
                .or_default() += published.sent;
        }
    }
    let mut links: BTreeMap<(&str, &str, &str), Totals> = BTreeMap::new();
    for report in &reports {
        for counts in report.links.iter().filter(|c| c.class != "control") {
            let key = (
                counts.service.as_str(),
                counts.sender.as_str(),
                report.process.as_str(),
            );
            let totals = links.entry(key).or_default();
            totals.senders.insert(counts.sender_incarnation);
            totals.seen += counts.last_seq - counts.first_seq + 1;
            totals.taken += counts.taken;
            totals.delivered += counts.delivered;
            totals.injected_drops += counts.injected_drops;
            totals.outage_drops += counts.outage_drops;
            totals.queue_drops += counts.queue_drops;
            totals.future_drops += counts.future_drops;
            totals.invalid_drops += counts.invalid_drops;
            totals.duplicated += counts.duplicated;
            totals.delayed += counts.delayed;
            totals.held += counts.held;
            totals.overflow_drops += counts.overflow_drops;
            totals.reordered += counts.reordered;
            if counts.delivered > 0 {
                totals.latency_min_ns = Some(
                    totals
                        .latency_min_ns
                        .map_or(counts.latency_min_ns, |m| m.min(counts.latency_min_ns)),
                );
                totals.latency_max_ns = totals.latency_max_ns.max(counts.latency_max_ns);
            }
        }
    }
    Ok(links
        .into_iter()
        .map(|((service, from, to), t)| {
            let publisher = station_sender
                .iter()
                .find(|(station, _)| *station == from)
                .map_or(from, |(_, process)| *process);
            // Every sender incarnation heard from must have reported (a killed one
            // cannot).
            let sent = t
                .senders
                .iter()
                .map(|&incarnation| sent.get(&(publisher, incarnation, service)).copied())
                .sum::<Option<u64>>();
            let unseen = sent.map(|sent| sent.saturating_sub(t.seen));
            let balanced = t.taken + t.duplicated
                == t.injected_drops + t.future_drops + t.invalid_drops + t.delivered + t.held
                && t.taken + t.overflow_drops == t.seen
                && sent.is_none_or(|sent| t.seen <= sent);
            json!({
                "service": service,
                "from": from,
                "to": to,
                "sent": sent,
                "unseen": unseen,
                "taken": t.taken,
                "delivered": t.delivered,
                "injected_drops": t.injected_drops,
                "outage_drops": t.outage_drops,
                "queue_drops": t.queue_drops,
                "future_drops": t.future_drops,
                "invalid_drops": t.invalid_drops,
                "overflow_drops": t.overflow_drops,
                "duplicated": t.duplicated,
                "delayed": t.delayed,
                "held_at_end": t.held,
                "reordered": t.reordered,
                "latency_min_s": t.latency_min_ns.map(|ns| ns as f64 * 1e-9),
                "latency_max_s": t.latency_max_ns as f64 * 1e-9,
                "complete": sent.is_some(),
                "balanced": balanced,
                "overflowed": t.overflow_drops > 0,
            })
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A receiver's report of one link from `tx` that took `taken` of the
    /// sequence numbers `0..=last_seq`, all delivered.
    fn counts(taken: u64, last_seq: u64) -> Value {
        json!({
            "service": "svc", "class": "wifi", "sender": "tx", "sender_incarnation": 0,
            "first_seq": 0, "last_seq": last_seq, "taken": taken, "delivered": taken,
            "injected_drops": 0, "outage_drops": 0, "queue_drops": 0, "future_drops": 0, "invalid_drops": 0,
            "duplicated": 0, "delayed": 0, "held": 0,
            "overflow_drops": last_seq + 1 - taken, "reordered": 0,
            "latency_min_ns": 0, "latency_max_ns": 0,
        })
    }

    #[test]
    fn overflow_is_flagged_on_a_link_that_balances() {
        let run_dir = std::env::temp_dir().join(format!("fleetlab-links-{}", std::process::id()));
        let links = run_dir.join("links");
        std::fs::create_dir_all(&links).unwrap();
        let report = |process: &str, published: Value, counts: Vec<Value>| {
            let report = json!({
                "process": process, "incarnation": 0, "published": published, "links": counts,
            });
            std::fs::write(links.join(format!("{process}.0.json")), report.to_string()).unwrap();
        };
        report("tx", json!([{ "service": "svc", "sent": 10 }]), vec![]);
        // Seven of ten taken: three lost to a full buffer.
        report("lossy", json!([]), vec![counts(7, 9)]);
        report("clean", json!([]), vec![counts(10, 9)]);
        let totals = link_totals(&run_dir, &[]);
        std::fs::remove_dir_all(&run_dir).unwrap();
        let totals = totals.unwrap();
        let link = |to: &str| totals.iter().find(|l| l["to"] == to).unwrap();
        assert_eq!(link("lossy")["balanced"], true);
        assert_eq!(link("lossy")["overflow_drops"], 3);
        assert_eq!(link("lossy")["overflowed"], true);
        assert_eq!(link("clean")["balanced"], true);
        assert_eq!(link("clean")["overflowed"], false);
    }
}

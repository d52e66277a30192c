//! After a run: the processes' decision logs merged into `faults.jsonl`, and their
//! link reports joined into per-link totals for `summary.json`.
//!
//! Each link's totals must balance exactly, `delivered + held = sent − unseen −
//! injected drops − future drops − overflow drops + duplicates`:
//! `sent` is counted by the sender's publisher; the receiver counts what it took
//! from shared memory and what became of each sample (`taken + duplicates =
//! injected drops + future drops + delivered + held`, future drops being those
//! rejected for a stamp too far ahead of its present), and finds the overflow drops as gaps in the
//! sequence numbers (`taken + overflow = seen`, the span of sequence numbers it saw);
//! `unseen = sent − seen` are the samples sent while it was not subscribed (before
//! it started, after it stopped). `balanced` says whether all of that holds. A link
//! one of whose sender incarnations left no report (it was killed) has no `sent`
//! and is incomplete; its receiver's own equations are still checked.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use serde_json::{Value, json};

use crate::inject::Injected;

/// Merges `RUN_DIR/faults/*.jsonl` and the supervisor's own injections into
/// `RUN_DIR/faults.jsonl`, ordered by sim time and then by content, so two runs
/// that made the same decisions write the same file. Returns the number of lines.
pub fn merge_fault_logs(run_dir: &Path, injected: &[Injected]) -> std::io::Result<usize> {
    let mut lines: Vec<(u64, String)> = Vec::new();
    let dir = run_dir.join("faults");
    if dir.is_dir() {
        for entry in std::fs::read_dir(&dir)? {
            let text = std::fs::read_to_string(entry?.path())?;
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
        let line = serde_json::to_string(fault).map_err(std::io::Error::from)?;
        lines.push((fault.t_ns, line));
    }
    lines.sort();
    let mut text = String::new();
    for (_, line) in &lines {
        text.push_str(line);
        text.push('\n');
    }
    std::fs::write(run_dir.join("faults.jsonl"), text)?;
    if dir.is_dir() {
        std::fs::remove_dir_all(&dir)?;
    }
    Ok(lines.len())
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
/// (the motion-capture station) to the process that publishes for it.
pub fn link_totals(run_dir: &Path, station_sender: &[(&str, &str)]) -> std::io::Result<Vec<Value>> {
    let dir = run_dir.join("links");
    let mut reports = Vec::new();
    if dir.is_dir() {
        for entry in std::fs::read_dir(&dir)? {
            let text = std::fs::read_to_string(entry?.path())?;
            let report: Report = serde_json::from_str(&text).map_err(std::io::Error::from)?;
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
                == t.injected_drops + t.future_drops + t.delivered + t.held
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
                "overflow_drops": t.overflow_drops,
                "duplicated": t.duplicated,
                "delayed": t.delayed,
                "held_at_end": t.held,
                "reordered": t.reordered,
                "latency_min_s": t.latency_min_ns.map(|ns| ns as f64 * 1e-9),
                "latency_max_s": t.latency_max_ns as f64 * 1e-9,
                "complete": sent.is_some(),
                "balanced": balanced,
            })
        })
        .collect())
}

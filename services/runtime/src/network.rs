//! The scenario's lab network in a process: link rules → link models, the decision
//! log, and the link report written when the process ends.
//!
//! A link's model is chosen from the rules that match it (service, sender name,
//! receiver name): the last rule whose time window contains a sample's send time
//! decides that sample, so a fault scheduled `at 12 s for 3 s` overrides the
//! link's base profile exactly for samples sent in `[12 s, 15 s)`. A partition in
//! hold mode releases what it held when its window ends. Each rule keeps its own
//! model state (queue, loss chain), and the random draws of a link depend only on
//! (run seed, link, sender incarnation, sequence number).

use std::cell::{Cell, RefCell};
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use ipc_schema::LinkOverride;
use netem::{
    Fate, HOLD_UNTIL_UP, LinkProfile, LinkRule, NetemLink, Outage, OutageMode, Pattern, SampleInfo,
    SerialLine, SerialPort,
};

use crate::fault::{Decision, FaultRecorder, LinkId, LinkModel, LinkPolicy};
use crate::source_id;

/// The services whose sender is the motion-capture station, by name prefix.
const MOCAP_SERVICES: &str = "fleetlab/mocap/";

/// The link policy of a scenario: its rules, and the names of the run's processes
/// (senders are known by their source id).
pub struct ScenarioNetwork {
    seed: u64,
    rules: RefCell<Vec<LinkRule>>,
    profiles: BTreeMap<String, LinkProfile>,
    generation: Cell<u64>,
    names: HashMap<u64, String>,
    mocap_station: String,
    /// The onboard serial ports, by service name.
    serial_ports: HashMap<String, SerialPort>,
}

impl ScenarioNetwork {
    /// `profiles`: the scenario's named profiles, for rules added later;
    /// `process_names`: every process of the run; `mocap_station`: the name the
    /// rules use for the motion-capture station; `serial_ports`: the vehicles'
    /// serial ports, by service name.
    pub fn new(
        seed: u64,
        rules: Vec<LinkRule>,
        profiles: BTreeMap<String, LinkProfile>,
        process_names: impl IntoIterator<Item = String>,
        mocap_station: &str,
        serial_ports: HashMap<String, SerialPort>,
    ) -> Self {
        Self {
            seed,
            rules: RefCell::new(rules),
            profiles,
            generation: Cell::new(0),
            names: process_names
                .into_iter()
                .map(|name| (source_id(&name), name))
                .collect(),
            mocap_station: mocap_station.to_owned(),
            serial_ports,
        }
    }
}

impl LinkPolicy for ScenarioNetwork {
    fn model_for(&self, link: LinkId<'_>) -> Box<dyn LinkModel> {
        let sender = self.sender_name(link.service, link.sender);
        let key = netem::link_key(
            self.seed ^ u64::from(link.sender_incarnation).rotate_left(32),
            link.service,
            &sender,
            link.receiver,
        );
        let phases = self
            .rules
            .borrow()
            .iter()
            .filter(|rule| {
                rule.service.matches(link.service)
                    && rule.from.matches(&sender)
                    && rule.to.matches(link.receiver)
            })
            .enumerate()
            .map(|(i, rule)| Phase {
                from_ns: rule.from_ns,
                until_ns: rule.until_ns,
                model: NetemLink::new(rule.profile.clone(), key.wrapping_add(i as u64)),
            })
            .collect();
        Box::new(RuledLink { phases })
    }

    fn add_override(&self, rule: &LinkOverride, now_ns: u64) -> Result<(), String> {
        let profile = match rule.profile.as_str() {
            "" => LinkProfile {
                outage: Some(Outage::Down {
                    mode: if rule.hold.value() {
                        OutageMode::Hold
                    } else {
                        OutageMode::Drop
                    },
                }),
                ..LinkProfile::default()
            },
            name => self
                .profiles
                .get(name)
                .cloned()
                .ok_or_else(|| format!("no profile {name:?} in the scenario"))?,
        };
        self.rules.borrow_mut().push(LinkRule {
            from: Pattern::new(rule.from.as_str()),
            to: Pattern::new(rule.to.as_str()),
            service: Pattern::new(rule.service.as_str()),
            profile,
            from_ns: now_ns,
            until_ns: match rule.for_ns {
                0 => u64::MAX,
                for_ns => now_ns.saturating_add(for_ns),
            },
            origin: "lab fault".into(),
        });
        self.generation.set(self.generation.get() + 1);
        Ok(())
    }

    fn generation(&self) -> u64 {
        self.generation.get()
    }

    fn serial_model_for(&self, service: &str) -> Box<dyn LinkModel> {
        match self.serial_ports.get(service) {
            Some(port) => Box::new(SerialLine::new(*port)),
            None => Box::new(crate::fault::PerfectLink),
        }
    }

    fn sender_name(&self, service: &str, sender: u64) -> String {
        if service.starts_with(MOCAP_SERVICES) {
            return self.mocap_station.clone();
        }
        self.names
            .get(&sender)
            .cloned()
            .unwrap_or_else(|| format!("{sender:016x}"))
    }
}

/// One matching rule on a link: its window and its model's state.
struct Phase {
    from_ns: u64,
    until_ns: u64,
    model: NetemLink,
}

/// A link under its rules; samples no rule covers are delivered at once.
struct RuledLink {
    phases: Vec<Phase>,
}

impl LinkModel for SerialLine {
    fn decide(&mut self, sample: &SampleInfo) -> Fate {
        SerialLine::decide(self, sample)
    }
}

impl LinkModel for RuledLink {
    fn decide(&mut self, sample: &SampleInfo) -> Fate {
        let phase = self
            .phases
            .iter_mut()
            .rev()
            .find(|p| p.from_ns <= sample.sent_ns && sample.sent_ns < p.until_ns);
        let Some(phase) = phase else {
            return Fate::Deliver {
                at_ns: sample.sent_ns,
                duplicate_at_ns: None,
            };
        };
        match phase.model.decide(sample) {
            Fate::Deliver {
                at_ns,
                duplicate_at_ns,
            } => {
                let until = phase.until_ns;
                let up = |at: u64| if at == HOLD_UNTIL_UP { until } else { at };
                Fate::Deliver {
                    at_ns: up(at_ns),
                    duplicate_at_ns: duplicate_at_ns.map(up),
                }
            }
            drop => drop,
        }
    }
}

/// Width of the send-time windows a link end's delays are summed over (ns): one
/// `faults.jsonl` line per link end and window that delayed samples, instead of a
/// line per delayed sample (a delay profile delays every sample). The links plot
/// bins by the same width.
pub const DELAY_WINDOW_NS: u64 = 100_000_000;

/// The delayed samples of one link end (service, sender, receiver, sender
/// incarnation) sent within one [`DELAY_WINDOW_NS`] window, as the decision log
/// records them.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct DelayRange {
    /// Start of the window (ns of sim time; send times).
    pub t_ns: u64,
    pub service: String,
    pub from: String,
    pub to: String,
    pub from_incarnation: u32,
    /// `delay`.
    pub fate: &'static str,
    /// Delayed samples sent in the window.
    pub count: u64,
    /// Sequence numbers of the first and the last of them.
    pub first_seq: u64,
    pub last_seq: u64,
    /// Shortest and longest delay (release − send, ns).
    pub delay_min_ns: u64,
    pub delay_max_ns: u64,
}

impl DelayRange {
    fn first(decision: &Decision<'_>, window_ns: u64, delay_ns: u64) -> Self {
        Self {
            t_ns: window_ns,
            service: decision.service.to_owned(),
            from: decision.from.to_owned(),
            to: decision.to.to_owned(),
            from_incarnation: decision.from_incarnation,
            fate: "delay",
            count: 1,
            first_seq: decision.seq,
            last_seq: decision.seq,
            delay_min_ns: delay_ns,
            delay_max_ns: delay_ns,
        }
    }

    fn is_of(&self, decision: &Decision<'_>) -> bool {
        self.service == decision.service
            && self.from == decision.from
            && self.to == decision.to
            && self.from_incarnation == decision.from_incarnation
    }
}

/// Folds a process's delay decisions into one [`DelayRange`] per link end and
/// window. A link end's samples arrive in send order, so a range is complete
/// when the next delayed sample of its link end falls in a later window.
#[derive(Debug, Default)]
pub struct DelayRanges {
    open: Vec<DelayRange>,
}

impl DelayRanges {
    /// Adds a `delay` decision; the range of its link end that it closes, if it
    /// is the first of a new window.
    pub fn add(&mut self, decision: &Decision<'_>) -> Option<DelayRange> {
        let delay_ns = decision
            .release_ns
            .unwrap_or(decision.t_ns)
            .saturating_sub(decision.t_ns);
        let window_ns = decision.t_ns - decision.t_ns % DELAY_WINDOW_NS;
        let Some(range) = self.open.iter_mut().find(|r| r.is_of(decision)) else {
            self.open
                .push(DelayRange::first(decision, window_ns, delay_ns));
            return None;
        };
        if range.t_ns != window_ns {
            return Some(std::mem::replace(
                range,
                DelayRange::first(decision, window_ns, delay_ns),
            ));
        }
        range.count += 1;
        range.last_seq = decision.seq;
        range.delay_min_ns = range.delay_min_ns.min(delay_ns);
        range.delay_max_ns = range.delay_max_ns.max(delay_ns);
        None
    }

    /// The ranges still open, in the order their link ends first delayed.
    pub fn finish(&mut self) -> Vec<DelayRange> {
        std::mem::take(&mut self.open)
    }
}

/// Writes a process's injected decisions, one JSON object per line, to
/// `RUN_DIR/faults/NAME.INCARNATION.jsonl`; the supervisor merges the files into the
/// run's `faults.jsonl`. A line per drop, duplicate and rejected sample; delays as
/// [`DelayRange`]s. The file is created at the first line.
pub struct DecisionLog {
    path: PathBuf,
    file: RefCell<Option<BufWriter<File>>>,
    delays: RefCell<DelayRanges>,
}

impl DecisionLog {
    pub fn new(run_dir: &Path, process: &str, incarnation: u32) -> Self {
        Self {
            path: run_dir
                .join("faults")
                .join(format!("{process}.{incarnation}.jsonl")),
            file: RefCell::new(None),
            delays: RefCell::default(),
        }
    }

    fn write(&self, line: &impl serde::Serialize) {
        let mut file = self.file.borrow_mut();
        if file.is_none() {
            let opened = self
                .path
                .parent()
                .map_or(Ok(()), std::fs::create_dir_all)
                .and_then(|()| File::create(&self.path));
            match opened {
                Ok(created) => *file = Some(BufWriter::new(created)),
                Err(e) => {
                    tracing::error!(path = %self.path.display(), "cannot write the decision log: {e}");
                    return;
                }
            }
        }
        if let Some(writer) = file.as_mut() {
            let written = serde_json::to_writer(&mut *writer, line)
                .map_err(std::io::Error::from)
                .and_then(|()| writer.write_all(b"\n"));
            if let Err(e) = written {
                tracing::error!(path = %self.path.display(), "decision log: {e}");
            }
        }
    }
}

impl FaultRecorder for DecisionLog {
    fn decision(&self, decision: &Decision<'_>) {
        if decision.fate != "delay" {
            self.write(decision);
        } else if let Some(closed) = self.delays.borrow_mut().add(decision) {
            self.write(&closed);
        }
    }
}

impl Drop for DecisionLog {
    fn drop(&mut self) {
        for range in self.delays.get_mut().finish() {
            self.write(&range);
        }
        if let Some(writer) = self.file.get_mut()
            && let Err(e) = writer.flush()
        {
            tracing::error!(path = %self.path.display(), "decision log: {e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn delay(
        service: &str,
        from_incarnation: u32,
        seq: u64,
        t_ms: u64,
        late_ms: u64,
    ) -> Decision<'_> {
        Decision {
            t_ns: t_ms * 1_000_000,
            service,
            from: "mocap",
            to: "qdrone",
            from_incarnation,
            seq,
            fate: "delay",
            cause: None,
            stamp_ns: None,
            field: None,
            release_ns: Some((t_ms + late_ms) * 1_000_000),
            duplicate_ns: None,
        }
    }

    #[test]
    fn delays_are_summed_per_link_end_and_window_and_closed_by_a_later_window() {
        let mut ranges = DelayRanges::default();
        // Two link ends (a restarted sender is another), interleaved.
        assert_eq!(ranges.add(&delay("a", 0, 0, 0, 5)), None);
        assert_eq!(ranges.add(&delay("a", 1, 0, 10, 9)), None);
        assert_eq!(ranges.add(&delay("a", 0, 1, 50, 3)), None);
        assert_eq!(ranges.add(&delay("a", 0, 2, 99, 7)), None);
        let closed = ranges.add(&delay("a", 0, 3, 100, 4)).expect("a new window");
        assert_eq!(
            (closed.t_ns, closed.count, closed.first_seq, closed.last_seq),
            (0, 3, 0, 2)
        );
        assert_eq!(
            (closed.delay_min_ns, closed.delay_max_ns),
            (3_000_000, 7_000_000)
        );
        let open = ranges.finish();
        let summary: Vec<_> = open
            .iter()
            .map(|r| (r.from_incarnation, r.t_ns, r.count, r.delay_max_ns))
            .collect();
        assert_eq!(
            summary,
            [(0, 100_000_000, 1, 4_000_000), (1, 0, 1, 9_000_000)]
        );
        assert!(ranges.finish().is_empty());
    }
}

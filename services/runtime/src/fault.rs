//! The fault layer's place on the receive path.
//!
//! The lab network is emulated on the receiving side of each directed link
//! (service × sending process → receiving process). Every sample a subscriber takes
//! from shared memory passes through its link's [`LinkModel`], which decides from the
//! sample's header (sequence number, send time) and size whether it is dropped,
//! delivered at once, held until a later sim time, or duplicated (`netem::Fate`). The
//! scenario's models are built by [`crate::network::ScenarioNetwork`]; onboard and
//! control-plane links always get a perfect link whatever the policy, and an onboard
//! serial port the model of the port its vehicle declares (never a fault).
//!
//! Every sample is accounted for, per sender incarnation ([`LinkCounts`]), and every
//! injected decision (and every sample rejected for a stamp too far ahead or for a
//! byte that names no value) is written to the process's decision log, so that a
//! test can check `delivered = sent − injected drops − future drops − invalid drops
//! − overflow drops + duplicates − held`.

use std::cell::RefCell;
use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};
use std::rc::Rc;

use ipc_schema::wire::FieldValue;
use ipc_schema::{Header, Link, LinkOverride};
pub use netem::{DropCause, Fate, SampleInfo};

/// The model of one directed link. Decisions must be a pure function of the run seed,
/// the link and the samples' facts, so runs with one seed repeat exactly.
pub trait LinkModel {
    fn decide(&mut self, sample: &SampleInfo) -> Fate;
}

/// One directed link, as the policy sees it when a subscriber first hears from a
/// sender (or from a restarted sender's new incarnation).
#[derive(Debug, Clone, Copy)]
pub struct LinkId<'a> {
    pub service: &'a str,
    pub sender: u64,
    pub sender_incarnation: u32,
    pub receiver: &'a str,
}

/// Chooses the model of each Wi-Fi link and names senders for the records.
pub trait LinkPolicy {
    fn model_for(&self, link: LinkId<'_>) -> Box<dyn LinkModel>;
    /// The sender's name as logs and reports show it.
    fn sender_name(&self, service: &str, sender: u64) -> String;
    /// Adds a rule from sim time `now_ns` while the run goes (`lab fault`); link
    /// ends then choose their models again.
    fn add_override(&self, rule: &LinkOverride, now_ns: u64) -> Result<(), String> {
        let _ = (rule, now_ns);
        Err("this process's network takes no rules".into())
    }
    /// Changes with every added rule.
    fn generation(&self) -> u64 {
        0
    }
    /// The model of an onboard serial port ([`Link::Serial`]); by default, and for a
    /// port the scenario does not declare, a perfect link.
    fn serial_model_for(&self, service: &str) -> Box<dyn LinkModel> {
        let _ = service;
        Box::new(PerfectLink)
    }
}

/// The world's process name: its samples of a tick are sent before the tick.
pub const WORLD: &str = "world";

/// How far ahead of a receiver's present a peer's sample may be stamped (ns of sim
/// time) before it is rejected (and counted in `future_drops`) instead of being
/// set aside until then. In lockstep, a peer's sample is stamped at most at the
/// receiver's present (both run the same tick); in realtime, peers run ahead of a
/// receiver by as long as it overruns a tick, and `lab` kills a process silent for
/// its heartbeat deadline (1 s by default) as hung. A stamp further ahead is a broken
/// or foreign sender's (u64::MAX would be held aside forever).
pub const MAX_AHEAD_NS: u64 = 1_000_000_000;

/// A link that delivers every sample at once.
#[derive(Debug, Clone, Copy, Default)]
pub struct PerfectLink;

impl LinkModel for PerfectLink {
    fn decide(&mut self, _sample: &SampleInfo) -> Fate {
        Fate::Deliver {
            at_ns: 0,
            duplicate_at_ns: None,
        }
    }
}

/// The policy of a lab without faults: every link is perfect.
#[derive(Debug, Clone, Copy, Default)]
pub struct PerfectNetwork;

impl LinkPolicy for PerfectNetwork {
    fn model_for(&self, _link: LinkId<'_>) -> Box<dyn LinkModel> {
        Box::new(PerfectLink)
    }

    fn sender_name(&self, _service: &str, sender: u64) -> String {
        format!("{sender:016x}")
    }
}

/// What happened to the samples of one sender incarnation on one link. Every
/// sample taken from shared memory is in exactly one of `injected_drops`,
/// `future_drops`, `invalid_drops`, `delivered` (counting duplicates) or `held`:
/// `taken + duplicated = injected_drops + future_drops + invalid_drops + delivered + held`; and the sender's samples
/// this subscriber never took are `overflow_drops` (sequence gaps: the buffer was
/// full) or outside `first_seq..=last_seq` (sent before it subscribed or after it
/// stopped).
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct LinkCounts {
    pub service: String,
    /// `wifi`, `onboard`, `serial` or `control`: only Wi-Fi links are ever faulted.
    pub class: &'static str,
    pub sender: String,
    pub sender_incarnation: u32,
    pub first_seq: u64,
    pub last_seq: u64,
    pub taken: u64,
    pub delivered: u64,
    pub injected_drops: u64,
    pub outage_drops: u64,
    pub queue_drops: u64,
    /// Rejected for a stamp more than [`MAX_AHEAD_NS`] ahead of the receiver's present.
    pub future_drops: u64,
    /// Rejected for a `bool` or enum byte that names no value (a foreign or broken
    /// sender's).
    pub invalid_drops: u64,
    pub duplicated: u64,
    pub delayed: u64,
    pub held: u64,
    pub overflow_drops: u64,
    /// Delivered samples that arrived after one with a higher sequence number.
    pub reordered: u64,
    /// Smallest and largest sim time from send to delivery (ns).
    pub latency_min_ns: u64,
    pub latency_max_ns: u64,
}

impl LinkCounts {
    fn on_delivered(&mut self, header: &Header, now_ns: u64, newest_delivered: &mut u64) {
        let latency = now_ns.saturating_sub(header.stamp_ns);
        if self.delivered == 0 {
            self.latency_min_ns = latency;
            self.latency_max_ns = latency;
        } else {
            self.latency_min_ns = self.latency_min_ns.min(latency);
            self.latency_max_ns = self.latency_max_ns.max(latency);
        }
        self.delivered += 1;
        if header.seq < *newest_delivered {
            self.reordered += 1;
        }
        *newest_delivered = (*newest_delivered).max(header.seq);
    }
}

/// One injected decision, as the decision log records it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Decision<'a> {
    /// Send time (ns of sim time); of a sample rejected for its stamp, the
    /// receiver's present (the stamp is `stamp_ns`).
    pub t_ns: u64,
    pub service: &'a str,
    pub from: &'a str,
    pub to: &'a str,
    pub from_incarnation: u32,
    pub seq: u64,
    /// `drop`, `delay`, `duplicate`.
    pub fate: &'static str,
    /// Why a drop: `loss`, `outage`, `queue_full`, `future_stamp`, `invalid_value`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cause: Option<&'static str>,
    /// The stamp of a sample rejected for it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stamp_ns: Option<u64>,
    /// The field of a sample rejected for its value, and the value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<&'a FieldValue>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub release_ns: Option<u64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duplicate_ns: Option<u64>,
}

/// Where a process's link ends put their decisions and counts.
pub trait FaultRecorder {
    fn decision(&self, decision: &Decision<'_>);
}

/// Records nothing (a process without a run directory, unit tests).
pub struct NoRecorder;

impl FaultRecorder for NoRecorder {
    fn decision(&self, _decision: &Decision<'_>) {}
}

/// The counts of one link end, one entry per sender incarnation.
type Account = Rc<RefCell<Vec<LinkCounts>>>;

/// The lab network as one process sees it: the policy, the recorder, and the counts
/// of every link end, kept for the process's link report.
pub struct NetworkView {
    pub(crate) policy: Box<dyn LinkPolicy>,
    pub(crate) recorder: Box<dyn FaultRecorder>,
    pub(crate) ledger: RefCell<Vec<Account>>,
}

impl NetworkView {
    pub fn new(policy: Box<dyn LinkPolicy>, recorder: Box<dyn FaultRecorder>) -> Self {
        Self {
            policy,
            recorder,
            ledger: RefCell::default(),
        }
    }

    /// Every link end's counts so far, in the order the ends were created.
    pub fn link_counts(&self) -> Vec<LinkCounts> {
        self.ledger
            .borrow()
            .iter()
            .flat_map(|end| end.borrow().clone())
            .collect()
    }
}

fn class_name(link: Link) -> &'static str {
    match link {
        Link::Wifi => "wifi",
        Link::Onboard => "onboard",
        Link::ControlPlane => "control",
        Link::Serial => "serial",
    }
}

/// Per-sender state of a subscriber's links.
struct SenderLink {
    source: u64,
    incarnation: u32,
    next_seq: u64,
    newest_delivered: u64,
    /// Index of this sender incarnation's counts in the end's account.
    account: usize,
    model: Box<dyn LinkModel>,
}

/// A held sample, ordered by release time, then by arrival.
struct Held<P> {
    release_ns: u64,
    arrival: u64,
    account: usize,
    header: Header,
    sample: P,
}

impl<P> PartialEq for Held<P> {
    fn eq(&self, other: &Self) -> bool {
        (self.release_ns, self.arrival) == (other.release_ns, other.arrival)
    }
}
impl<P> Eq for Held<P> {}
impl<P> PartialOrd for Held<P> {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl<P> Ord for Held<P> {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        (self.release_ns, self.arrival).cmp(&(other.release_ns, other.arrival))
    }
}

/// The receiving end of all links into one subscriber.
pub struct LinkEnd<P> {
    service: String,
    receiver: String,
    class: Link,
    senders: Vec<SenderLink>,
    held: BinaryHeap<Reverse<Held<P>>>,
    /// Samples a peer sent during the receiver's current tick, not yet decided.
    early: VecDeque<(Header, u64, P)>,
    world_source: u64,
    /// The policy's generation the sender links' models were chosen in.
    generation: u64,
    arrivals: u64,
    /// Shared with the process's [`NetworkView`] ledger.
    account: Account,
}

impl<P: Clone> LinkEnd<P> {
    pub fn new(service: &str, link: Link, receiver: &str, network: &NetworkView) -> Self {
        let account = Rc::default();
        network.ledger.borrow_mut().push(Rc::clone(&account));
        Self {
            service: service.to_owned(),
            receiver: receiver.to_owned(),
            class: link,
            senders: Vec::new(),
            held: BinaryHeap::new(),
            early: VecDeque::new(),
            world_source: crate::source_id(WORLD),
            generation: network.policy.generation(),
            arrivals: 0,
            account,
        }
    }

    /// Totals over every sender incarnation.
    pub fn totals(&self) -> LinkCounts {
        let account = self.account.borrow();
        let mut total = LinkCounts {
            service: self.service.clone(),
            class: class_name(self.class),
            ..LinkCounts::default()
        };
        for counts in account.iter() {
            total.taken += counts.taken;
            total.delivered += counts.delivered;
            total.injected_drops += counts.injected_drops;
            total.future_drops += counts.future_drops;
            total.invalid_drops += counts.invalid_drops;
            total.duplicated += counts.duplicated;
            total.delayed += counts.delayed;
            total.held += counts.held;
            total.overflow_drops += counts.overflow_drops;
            total.reordered += counts.reordered;
        }
        total
    }

    /// The next held sample whose release time has come.
    pub fn release_due(&mut self, now_ns: u64) -> Option<P> {
        if self.held.peek()?.0.release_ns > now_ns {
            return None;
        }
        let Reverse(held) = self.held.pop()?;
        let mut account = self.account.borrow_mut();
        let counts = &mut account[held.account];
        counts.held -= 1;
        let sender = self.senders.iter_mut().find(|s| s.account == held.account);
        let mut newest = sender.as_ref().map_or(0, |s| s.newest_delivered);
        counts.on_delivered(&held.header, now_ns, &mut newest);
        if let Some(sender) = sender {
            sender.newest_delivered = newest;
        }
        Some(held.sample)
    }

    /// Passes a sample just taken from shared memory through its link. Returns it when
    /// it is to be delivered now; holds it (or its duplicate) when later.
    ///
    /// Lockstep participants run a tick concurrently, so whether a peer's output of
    /// tick k is taken during tick k or k+1 would depend on scheduling. A sample from
    /// another process than the world, stamped at or after the receiver's present,
    /// is therefore set aside undecided (and uncounted) until the receiver's clock
    /// has passed its stamp: it arrives at the next tick in every run. The world's
    /// sensor samples of tick k are sent before tick k and arrive in it. One stamped
    /// more than [`MAX_AHEAD_NS`] ahead is rejected, counted and logged.
    pub fn admit(
        &mut self,
        header: &Header,
        bytes: u64,
        sample: P,
        now_ns: u64,
        network: &NetworkView,
    ) -> Option<P> {
        if self.class != Link::ControlPlane
            && header.source != self.world_source
            && header.stamp_ns >= now_ns
        {
            if header.stamp_ns - now_ns > MAX_AHEAD_NS {
                self.reject_future(header, now_ns, network);
            } else {
                self.early.push_back((*header, bytes, sample));
            }
            return None;
        }
        self.decide(header, bytes, sample, now_ns, network)
    }

    /// The first sample set aside by [`Self::admit`] (in arrival order) whose stamp
    /// the receiver's clock has passed, through its link: `Some` when delivered now.
    /// A sample stamped later does not hold back those behind it.
    pub fn admit_early(&mut self, now_ns: u64, network: &NetworkView) -> Option<P> {
        while let Some(due) = self
            .early
            .iter()
            .position(|(header, _, _)| header.stamp_ns < now_ns)
        {
            let (header, bytes, sample) = self.early.remove(due)?;
            if let Some(delivered) = self.decide(&header, bytes, sample, now_ns, network) {
                return Some(delivered);
            }
        }
        None
    }

    /// Counts a sample taken from shared memory in its sender's account (with the
    /// sequence gaps before it) and returns the sender's index.
    fn take(&mut self, header: &Header, network: &NetworkView) -> usize {
        let index = self.sender_index(header, network);
        let sender = &mut self.senders[index];
        let counts = &mut self.account.borrow_mut()[sender.account];
        counts.taken += 1;
        counts.overflow_drops += header.seq.saturating_sub(sender.next_seq);
        counts.last_seq = counts.last_seq.max(header.seq);
        sender.next_seq = sender.next_seq.max(header.seq + 1);
        index
    }

    fn reject_future(&mut self, header: &Header, now_ns: u64, network: &NetworkView) {
        let index = self.take(header, network);
        let counts = &mut self.account.borrow_mut()[self.senders[index].account];
        counts.future_drops += 1;
        network.recorder.decision(&Decision {
            t_ns: now_ns,
            service: &self.service,
            from: &counts.sender,
            to: &self.receiver,
            from_incarnation: header.incarnation,
            seq: header.seq,
            fate: "drop",
            cause: Some("future_stamp"),
            stamp_ns: Some(header.stamp_ns),
            field: None,
            release_ns: None,
            duplicate_ns: None,
        });
    }

    /// Rejects a sample taken from shared memory whose `field` names no value:
    /// counted in `invalid_drops` and logged, never delivered.
    pub fn reject_invalid(
        &mut self,
        header: &Header,
        field: &FieldValue,
        now_ns: u64,
        network: &NetworkView,
    ) {
        let index = self.take(header, network);
        let counts = &mut self.account.borrow_mut()[self.senders[index].account];
        counts.invalid_drops += 1;
        network.recorder.decision(&Decision {
            t_ns: now_ns,
            service: &self.service,
            from: &counts.sender,
            to: &self.receiver,
            from_incarnation: header.incarnation,
            seq: header.seq,
            fate: "drop",
            cause: Some("invalid_value"),
            stamp_ns: Some(header.stamp_ns),
            field: Some(field),
            release_ns: None,
            duplicate_ns: None,
        });
    }

    fn decide(
        &mut self,
        header: &Header,
        bytes: u64,
        sample: P,
        now_ns: u64,
        network: &NetworkView,
    ) -> Option<P> {
        if self.class == Link::Wifi && network.policy.generation() != self.generation {
            self.generation = network.policy.generation();
            for sender in &mut self.senders {
                sender.model = network.policy.model_for(LinkId {
                    service: &self.service,
                    sender: sender.source,
                    sender_incarnation: sender.incarnation,
                    receiver: &self.receiver,
                });
            }
        }
        let index = self.take(header, network);
        let sender = &mut self.senders[index];
        let mut account = self.account.borrow_mut();
        let counts = &mut account[sender.account];
        let fate = sender.model.decide(&SampleInfo {
            seq: header.seq,
            sent_ns: header.stamp_ns,
            bytes,
        });
        let record = |fate: &'static str, cause, release_ns, duplicate_ns| {
            network.recorder.decision(&Decision {
                t_ns: header.stamp_ns,
                service: &self.service,
                from: &counts.sender,
                to: &self.receiver,
                from_incarnation: header.incarnation,
                seq: header.seq,
                fate,
                cause,
                stamp_ns: None,
                field: None,
                release_ns,
                duplicate_ns,
            })
        };
        let (at_ns, duplicate_at_ns) = match fate {
            Fate::Drop(cause) => {
                let cause_name = match cause {
                    DropCause::Loss => "loss",
                    DropCause::Outage => "outage",
                    DropCause::QueueFull => "queue_full",
                    DropCause::PortBusy => "port_busy",
                };
                record("drop", Some(cause_name), None, None);
                counts.injected_drops += 1;
                match cause {
                    DropCause::Outage => counts.outage_drops += 1,
                    DropCause::QueueFull | DropCause::PortBusy => counts.queue_drops += 1,
                    DropCause::Loss => {}
                }
                return None;
            }
            Fate::Deliver {
                at_ns,
                duplicate_at_ns,
            } => (at_ns, duplicate_at_ns),
        };
        if let Some(duplicate_ns) = duplicate_at_ns {
            record("duplicate", None, Some(at_ns), Some(duplicate_ns));
        } else if at_ns > header.stamp_ns {
            record("delay", None, Some(at_ns), None);
        }
        let account_index = sender.account;
        let mut newest = sender.newest_delivered;
        let mut now_copy = None;
        for release_ns in std::iter::once(at_ns).chain(duplicate_at_ns) {
            if release_ns <= now_ns && now_copy.is_none() {
                counts.on_delivered(header, now_ns, &mut newest);
                now_copy = Some(());
            } else {
                counts.held += 1;
                self.arrivals += 1;
                self.held.push(Reverse(Held {
                    release_ns,
                    arrival: self.arrivals,
                    account: account_index,
                    header: *header,
                    sample: sample.clone(),
                }));
            }
        }
        if at_ns > header.stamp_ns {
            counts.delayed += 1;
        }
        counts.duplicated += u64::from(duplicate_at_ns.is_some());
        self.senders[index].newest_delivered = newest;
        now_copy.map(|()| sample)
    }

    /// The sender link of `header`'s source, created (or renewed for a new
    /// incarnation: a restarted sender numbers its samples from 0 again) as needed.
    fn sender_index(&mut self, header: &Header, network: &NetworkView) -> usize {
        let existing = self.senders.iter().position(|s| s.source == header.source);
        if let Some(index) = existing
            && self.senders[index].incarnation == header.incarnation
        {
            return index;
        }
        let model: Box<dyn LinkModel> = match self.class {
            Link::Wifi => network.policy.model_for(LinkId {
                service: &self.service,
                sender: header.source,
                sender_incarnation: header.incarnation,
                receiver: &self.receiver,
            }),
            Link::Serial => network.policy.serial_model_for(&self.service),
            Link::Onboard | Link::ControlPlane => Box::new(PerfectLink),
        };
        let mut account = self.account.borrow_mut();
        account.push(LinkCounts {
            service: self.service.clone(),
            class: class_name(self.class),
            sender: network.policy.sender_name(&self.service, header.source),
            sender_incarnation: header.incarnation,
            first_seq: header.seq,
            last_seq: header.seq,
            ..LinkCounts::default()
        });
        let link = SenderLink {
            source: header.source,
            incarnation: header.incarnation,
            next_seq: header.seq,
            newest_delivered: 0,
            account: account.len() - 1,
            model,
        };
        match existing {
            Some(index) => {
                self.senders[index] = link;
                index
            }
            None => {
                self.senders.push(link);
                self.senders.len() - 1
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Drops odd sequence numbers, delays multiples of 4 by 10 ns, duplicates 6.
    struct TestLink;
    impl LinkModel for TestLink {
        fn decide(&mut self, sample: &SampleInfo) -> Fate {
            match sample.seq {
                s if s % 2 == 1 => Fate::Drop(DropCause::Loss),
                s if s % 4 == 0 => Fate::Deliver {
                    at_ns: sample.sent_ns + 10,
                    duplicate_at_ns: None,
                },
                6 => Fate::Deliver {
                    at_ns: sample.sent_ns,
                    duplicate_at_ns: Some(sample.sent_ns + 20),
                },
                _ => Fate::Deliver {
                    at_ns: sample.sent_ns,
                    duplicate_at_ns: None,
                },
            }
        }
    }
    struct TestPolicy;
    impl LinkPolicy for TestPolicy {
        fn model_for(&self, _: LinkId<'_>) -> Box<dyn LinkModel> {
            Box::new(TestLink)
        }
        fn sender_name(&self, _: &str, _: u64) -> String {
            "tx".into()
        }
    }

    fn header(seq: u64, incarnation: u32) -> Header {
        Header::new(7, seq, incarnation, 100)
    }

    fn network(policy: impl LinkPolicy + 'static) -> NetworkView {
        NetworkView::new(Box::new(policy), Box::new(NoRecorder))
    }

    #[test]
    fn wifi_links_apply_the_policy_and_account_for_every_sample() {
        let network = network(TestPolicy);
        let mut end = LinkEnd::new("svc", Link::Wifi, "rx", &network);
        let delivered: Vec<u64> = (0..8)
            .filter_map(|seq| end.admit(&header(seq, 0), 1, seq, 101, &network))
            .collect();
        assert_eq!(delivered, vec![2, 6]);
        assert_eq!(end.release_due(109), None);
        assert_eq!(end.release_due(110), Some(0));
        assert_eq!(end.release_due(110), Some(4));
        assert_eq!(end.release_due(110), None);
        assert_eq!(end.totals().held, 1);
        assert_eq!(end.release_due(120), Some(6));
        let totals = end.totals();
        assert_eq!(totals.taken, 8);
        assert_eq!(totals.injected_drops, 4);
        assert_eq!(totals.duplicated, 1);
        assert_eq!(totals.delivered, 5);
        assert_eq!(totals.held, 0);
        assert_eq!(
            totals.taken + totals.duplicated,
            totals.injected_drops + totals.delivered + totals.held
        );
        // 0 and 4 were delivered after 6 (the duplicate of 6 is not a reordering).
        assert_eq!(totals.reordered, 2);
        assert_eq!(network.link_counts().len(), 1);
    }

    #[test]
    fn a_peer_sample_of_the_current_tick_waits_for_the_next_one() {
        let network = network(PerfectNetwork);
        let mut end = LinkEnd::new("svc", Link::Wifi, "rx", &network);
        // Stamped at the receiver's present (100): set aside, not yet counted.
        assert_eq!(end.admit(&header(0, 0), 1, 0, 100, &network), None);
        assert_eq!(end.totals().taken, 0);
        assert_eq!(end.admit_early(100, &network), None);
        assert_eq!(end.admit_early(110, &network), Some(0));
        assert_eq!(end.totals().taken, 1);
        // The world's samples of a tick arrive in it.
        let world = Header::new(crate::source_id(WORLD), 0, 0, 100);
        assert_eq!(end.admit(&world, 1, 5, 100, &network), Some(5));
    }

    /// Keeps every decision as its JSON line.
    struct Lines(Rc<RefCell<Vec<String>>>);
    impl FaultRecorder for Lines {
        fn decision(&self, decision: &Decision<'_>) {
            let line = serde_json::to_string(decision).unwrap();
            self.0.borrow_mut().push(line);
        }
    }

    #[test]
    fn a_sample_stamped_beyond_the_bound_is_rejected_counted_and_logged() {
        let lines = Rc::default();
        let network =
            NetworkView::new(Box::new(PerfectNetwork), Box::new(Lines(Rc::clone(&lines))));
        let mut end = LinkEnd::new("svc", Link::Wifi, "rx", &network);
        let foreign = |seq| Header::new(9, seq, 0, u64::MAX);
        // A flood stamped u64::MAX, each sample ahead of a real one of this tick.
        for seq in 0..3 {
            assert_eq!(end.admit(&foreign(seq), 1, 100 + seq, 100, &network), None);
            assert_eq!(end.admit(&header(seq, 0), 1, seq, 100, &network), None);
        }
        // Just within the bound: set aside, not counted.
        let within = Header::new(9, 3, 0, 100 + MAX_AHEAD_NS);
        assert_eq!(end.admit(&within, 1, 103, 100, &network), None);
        let counts = network.link_counts();
        let foreign_counts = counts
            .iter()
            .find(|c| c.sender == "0000000000000009")
            .unwrap();
        assert_eq!((foreign_counts.taken, foreign_counts.future_drops), (3, 3));
        assert_eq!((foreign_counts.delivered, foreign_counts.held), (0, 0));
        assert_eq!(end.totals().taken, 3);
        // At the next tick the real sender's samples arrive; the one within the
        // bound waits for its stamp without holding them back.
        let delivered: Vec<u64> = std::iter::from_fn(|| end.admit_early(110, &network)).collect();
        assert_eq!(delivered, vec![0, 1, 2]);
        assert_eq!(end.admit_early(100 + MAX_AHEAD_NS + 1, &network), Some(103));
        let totals = end.totals();
        assert_eq!(
            totals.taken + totals.duplicated,
            totals.injected_drops + totals.future_drops + totals.delivered + totals.held
        );
        assert_eq!((totals.future_drops, totals.overflow_drops), (3, 0));
        let lines = lines.borrow();
        assert_eq!(lines.len(), 3);
        assert_eq!(
            lines[0],
            format!(
                r#"{{"t_ns":100,"service":"svc","from":"0000000000000009","to":"rx","from_incarnation":0,"seq":0,"fate":"drop","cause":"future_stamp","stamp_ns":{}}}"#,
                u64::MAX
            )
        );
    }

    #[test]
    fn onboard_links_are_never_faulted() {
        let network = network(TestPolicy);
        let mut end = LinkEnd::new("svc", Link::Onboard, "rx", &network);
        let delivered = (0..8)
            .filter_map(|seq| end.admit(&header(seq, 0), 1, seq, 101, &network))
            .count();
        assert_eq!(delivered, 8);
    }

    #[test]
    fn sequence_gaps_count_as_overflow_and_a_restart_opens_a_new_account() {
        let network = network(PerfectNetwork);
        let mut end = LinkEnd::new("svc", Link::ControlPlane, "rx", &network);
        for seq in [0, 1, 4, 5] {
            end.admit(&header(seq, 0), 1, (), 101, &network);
        }
        assert_eq!(end.totals().overflow_drops, 2);
        end.admit(&header(0, 1), 1, (), 101, &network);
        end.admit(&header(1, 1), 1, (), 101, &network);
        let counts = network.link_counts();
        assert_eq!(counts.len(), 2);
        assert_eq!((counts[0].first_seq, counts[0].last_seq), (0, 5));
        assert_eq!(counts[1].overflow_drops, 0);
        assert_eq!(counts[1].delivered, 2);
    }
}

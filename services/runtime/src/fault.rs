//! The fault layer's place on the receive path.
//!
//! The lab network is emulated on the receiving side of each directed link
//! (service × sending process → receiving process). Every sample a subscriber takes
//! from shared memory passes through its link's [`LinkModel`], which decides from the
//! sample header and the sim clock whether it is delivered now, dropped, or held
//! until a later sim time. The network models (delay, loss, partitions, ...) implement
//! [`LinkModel`]; today's [`PerfectNetwork`] delivers everything, and onboard and
//! control-plane links always get a perfect link whatever the policy.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use ipc_schema::{Header, Link};

/// What happens to one received sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Deliver,
    /// Lost on the link (an injected drop).
    Drop,
    /// Held until the sim clock reaches the given time (ns).
    DeliverAt(u64),
}

/// The model of one directed link. Decisions must be a pure function of the run seed,
/// the link and the header (sequence number), so runs with one seed repeat exactly.
pub trait LinkModel: Send {
    fn decide(&mut self, header: &Header, now_ns: u64) -> Verdict;
}

/// Chooses the model of each link as a subscriber first hears from a sender.
pub trait LinkPolicy: Send {
    fn model_for(&self, service: &str, sender: u64, receiver: &str) -> Box<dyn LinkModel>;
}

/// A link that delivers every sample at once.
#[derive(Debug, Clone, Copy, Default)]
pub struct PerfectLink;

impl LinkModel for PerfectLink {
    fn decide(&mut self, _header: &Header, _now_ns: u64) -> Verdict {
        Verdict::Deliver
    }
}

/// The policy of a lab without faults: every link is perfect.
#[derive(Debug, Clone, Copy, Default)]
pub struct PerfectNetwork;

impl LinkPolicy for PerfectNetwork {
    fn model_for(&self, _service: &str, _sender: u64, _receiver: &str) -> Box<dyn LinkModel> {
        Box::new(PerfectLink)
    }
}

/// Counts that account for every sample of a subscriber:
/// `delivered = received − injected_drops − still_held`, and `overflow_drops` are the
/// samples the sender sent that never reached this subscriber's buffer (sequence gaps).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    pub received: u64,
    pub delivered: u64,
    pub injected_drops: u64,
    pub delayed: u64,
    pub overflow_drops: u64,
}

/// Per-sender state of a subscriber's links.
struct SenderLink {
    source: u64,
    incarnation: u32,
    next_seq: u64,
    model: Box<dyn LinkModel>,
}

/// A held sample, ordered by release time, then by arrival.
struct Held<P> {
    release_ns: u64,
    arrival: u64,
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
    faulted: bool,
    senders: Vec<SenderLink>,
    held: BinaryHeap<Reverse<Held<P>>>,
    stats: LinkStats,
}

impl<P> LinkEnd<P> {
    pub fn new(service: &str, link: Link, receiver: &str) -> Self {
        Self {
            service: service.to_owned(),
            receiver: receiver.to_owned(),
            faulted: link == Link::Wifi,
            senders: Vec::new(),
            held: BinaryHeap::new(),
            stats: LinkStats::default(),
        }
    }

    pub fn stats(&self) -> LinkStats {
        self.stats
    }

    /// The next held sample whose release time has come.
    pub fn release_due(&mut self, now_ns: u64) -> Option<P> {
        if self.held.peek()?.0.release_ns > now_ns {
            return None;
        }
        self.stats.delivered += 1;
        self.held.pop().map(|Reverse(held)| held.sample)
    }

    /// Passes a sample just taken from shared memory through its link. Returns it when
    /// it is to be delivered now.
    pub fn admit(
        &mut self,
        header: &Header,
        sample: P,
        now_ns: u64,
        policy: &dyn LinkPolicy,
    ) -> Option<P> {
        self.stats.received += 1;
        let index = match self.senders.iter().position(|s| s.source == header.source) {
            Some(index) => index,
            None => {
                let model: Box<dyn LinkModel> = if self.faulted {
                    policy.model_for(&self.service, header.source, &self.receiver)
                } else {
                    Box::new(PerfectLink)
                };
                self.senders.push(SenderLink {
                    source: header.source,
                    incarnation: header.incarnation,
                    next_seq: header.seq,
                    model,
                });
                self.senders.len() - 1
            }
        };
        let sender = &mut self.senders[index];
        if header.incarnation != sender.incarnation {
            // A restarted sender numbers its samples from 0 again.
            sender.incarnation = header.incarnation;
            sender.next_seq = header.seq;
        }
        self.stats.overflow_drops += header.seq.saturating_sub(sender.next_seq);
        sender.next_seq = sender.next_seq.max(header.seq + 1);
        match sender.model.decide(header, now_ns) {
            Verdict::Deliver => {
                self.stats.delivered += 1;
                Some(sample)
            }
            Verdict::Drop => {
                self.stats.injected_drops += 1;
                None
            }
            Verdict::DeliverAt(release_ns) => {
                self.stats.delayed += 1;
                self.held.push(Reverse(Held {
                    release_ns,
                    arrival: self.stats.received,
                    sample,
                }));
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Drops odd sequence numbers and delays multiples of 4 by 10 ns.
    struct TestLink;
    impl LinkModel for TestLink {
        fn decide(&mut self, header: &Header, now_ns: u64) -> Verdict {
            match header.seq {
                s if s % 2 == 1 => Verdict::Drop,
                s if s % 4 == 0 => Verdict::DeliverAt(now_ns + 10),
                _ => Verdict::Deliver,
            }
        }
    }
    struct TestPolicy;
    impl LinkPolicy for TestPolicy {
        fn model_for(&self, _: &str, _: u64, _: &str) -> Box<dyn LinkModel> {
            Box::new(TestLink)
        }
    }

    fn header(seq: u64, incarnation: u32) -> Header {
        Header::new(7, seq, incarnation, 0)
    }

    #[test]
    fn wifi_links_apply_the_policy_and_account_for_every_sample() {
        let mut end = LinkEnd::new("svc", Link::Wifi, "rx");
        let delivered: Vec<u64> = (0..8)
            .filter_map(|seq| end.admit(&header(seq, 0), seq, 100, &TestPolicy))
            .collect();
        assert_eq!(delivered, vec![2, 6]);
        assert_eq!(end.release_due(109), None);
        assert_eq!(end.release_due(110), Some(0));
        assert_eq!(end.release_due(110), Some(4));
        assert_eq!(end.release_due(110), None);
        let stats = end.stats();
        assert_eq!(stats.received, 8);
        assert_eq!(stats.injected_drops, 4);
        assert_eq!(stats.delivered, 4);
        assert_eq!(stats.received - stats.injected_drops, stats.delivered);
    }

    #[test]
    fn onboard_links_are_never_faulted() {
        let mut end = LinkEnd::new("svc", Link::Onboard, "rx");
        let delivered = (0..8)
            .filter_map(|seq| end.admit(&header(seq, 0), seq, 0, &TestPolicy))
            .count();
        assert_eq!(delivered, 8);
    }

    #[test]
    fn sequence_gaps_count_as_overflow_and_a_restart_resets_the_sequence() {
        let mut end = LinkEnd::new("svc", Link::ControlPlane, "rx");
        for seq in [0, 1, 4, 5] {
            end.admit(&header(seq, 0), (), 0, &PerfectNetwork);
        }
        assert_eq!(end.stats().overflow_drops, 2);
        end.admit(&header(0, 1), (), 0, &PerfectNetwork);
        end.admit(&header(1, 1), (), 0, &PerfectNetwork);
        assert_eq!(end.stats().overflow_drops, 2);
    }
}

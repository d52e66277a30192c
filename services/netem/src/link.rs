//! The model of one directed link.

use crate::random::{Purpose, unit};
use crate::{Delay, LinkProfile, Loss, Order, Outage, OutageMode};

/// The release time of a sample held by an [`Outage::Down`] link in
/// [`OutageMode::Hold`]: the caller releases it when the profile stops applying.
pub const HOLD_UNTIL_UP: u64 = u64::MAX;

/// Through how many skipped sequence numbers the stateful parts (the Gilbert-Elliott
/// chain, the jitter correlation) advance; from a longer gap only the last ones count.
const MAX_CATCH_UP: u64 = 1 << 16;

/// The facts about one sample that its fate depends on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SampleInfo {
    /// The sender's sequence number on this link.
    pub seq: u64,
    /// Send time (ns of sim time).
    pub sent_ns: u64,
    /// Payload size, for the rate stage.
    pub bytes: u64,
}

/// Why a sample was dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DropCause {
    /// The `loss` model.
    Loss,
    /// Sent while the link was down in [`OutageMode::Drop`].
    Outage,
    /// The `rate` stage's queue was full.
    QueueFull,
    /// A serial port's writer was still blocked in its previous write.
    PortBusy,
}

/// The fate of one sample: dropped, or delivered at a sim time (ns), possibly twice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fate {
    Drop(DropCause),
    /// `at_ns` may be [`HOLD_UNTIL_UP`].
    Deliver {
        at_ns: u64,
        /// The copy's release, when the sample is duplicated.
        duplicate_at_ns: Option<u64>,
    },
}

/// One directed link's model, after tc-netem(8) (Linux `net/sched/sch_netem.c`).
///
/// A sample passes these stages, each of which may end it:
/// 1. **loss**: Bernoulli, or netem's `gemodel` Gilbert-Elliott chain. A lost sample
///    occupies nothing. (netem draws duplication first, so it may deliver one copy of
///    a "lost" duplicated sample; here loss wins.)
/// 2. **outage**: a sample sent while the link is down is dropped or held; a held
///    sample enters the link at the next up instant ([`HOLD_UNTIL_UP`] for
///    [`Outage::Down`]).
/// 3. **rate**: the link serialises samples one after the other, `departure =
///    max(enter, link_free) + bytes / rate`, behind a byte-limited tail-drop queue.
///    (netem instead counts the rate from the last queued packet's send time, delay
///    included; here the delay is a propagation delay after the link.)
/// 4. **reorder/delay**: `release = departure + max(0, base + jitter sample)`, or
///    `departure` for a reorder-selected sample; with [`Order::Fifo`] releases never
///    decrease.
/// 5. **duplicate**: the copy takes the next slot on the link and gets its own jitter
///    draw.
///
/// Every random draw is a pure function of (key, seq, purpose), so the same samples
/// give the same fates, bit for bit (`ln` and `powf` come from the platform's libm).
#[derive(Debug, Clone)]
pub struct NetemLink {
    profile: LinkProfile,
    key: u64,
    /// The first seq the chains have not stepped through; `None` before any sample.
    next_seq: Option<u64>,
    /// The Gilbert-Elliott state of `next_seq`.
    bad: bool,
    /// The correlated uniform behind the last jitter sample.
    jitter_u: f64,
    /// When the rate stage finishes serialising what it has taken so far (ns).
    link_free_ns: u64,
    /// The latest release so far, for [`Order::Fifo`].
    last_release_ns: u64,
    /// Delayed samples since the last reorder-selected one.
    since_reorder: u64,
}

impl NetemLink {
    /// The model of a link with `profile` (validated: out-of-range values are not
    /// rejected here) and `key` (see [`link_key`](crate::link_key)).
    pub fn new(profile: LinkProfile, key: u64) -> Self {
        Self {
            profile,
            key,
            next_seq: None,
            bad: false,
            jitter_u: unit(key, 0, Purpose::JitterStart),
            link_free_ns: 0,
            last_release_ns: 0,
            since_reorder: 0,
        }
    }

    pub fn profile(&self) -> &LinkProfile {
        &self.profile
    }

    /// The fate of `sample`. Call it with non-decreasing `seq` (gaps allowed: the
    /// stateful parts advance through skipped seqs, so a fate depends only on (key,
    /// seq, sent_ns, bytes) and the earlier samples' facts; a repeated or smaller seq
    /// advances them by one step).
    pub fn decide(&mut self, sample: &SampleInfo) -> Fate {
        let SampleInfo {
            seq,
            sent_ns,
            bytes,
        } = *sample;
        if self.advance(seq) {
            return Fate::Drop(DropCause::Loss);
        }
        let mut enter_ns = sent_ns;
        if let Some(outage) = &self.profile.outage {
            let up_ns = up_at(outage, sent_ns);
            if up_ns != Some(sent_ns) {
                match (outage.mode(), up_ns) {
                    (OutageMode::Drop, _) => return Fate::Drop(DropCause::Outage),
                    (OutageMode::Hold, Some(up_ns)) => enter_ns = up_ns,
                    (OutageMode::Hold, None) => {
                        return Fate::Deliver {
                            at_ns: HOLD_UNTIL_UP,
                            duplicate_at_ns: None,
                        };
                    }
                }
            }
        }
        let Some(departure_ns) = self.serialise(enter_ns, bytes) else {
            return Fate::Drop(DropCause::QueueFull);
        };
        let at_ns = if self.reorder_selects(seq) {
            departure_ns
        } else {
            self.release(departure_ns, self.jitter_u)
        };
        let duplicate = self
            .profile
            .duplicate
            .is_some_and(|d| unit(self.key, seq, Purpose::Duplicate) < d.p);
        let duplicate_at_ns = duplicate
            .then(|| self.serialise(enter_ns, bytes))
            .flatten()
            .map(|departure_ns| {
                let fresh = unit(self.key, seq, Purpose::DuplicateJitter);
                let rho = self.profile.delay.map_or(0.0, |d| d.correlation);
                self.release(departure_ns, (1.0 - rho) * fresh + rho * self.jitter_u)
            });
        Fate::Deliver {
            at_ns,
            duplicate_at_ns,
        }
    }

    /// Steps the chains through the seqs skipped since the last sample and through
    /// `seq`; returns whether the loss model loses `seq`.
    fn advance(&mut self, seq: u64) -> bool {
        let first = match self.next_seq {
            Some(next) if next < seq => next.max(seq.saturating_sub(MAX_CATCH_UP)),
            _ => seq,
        };
        for skipped in first..seq {
            self.step(skipped);
        }
        let bad = self.step(seq);
        self.next_seq = Some(seq.saturating_add(1));
        let loss_p = match self.profile.loss {
            None => return false,
            Some(Loss::Bernoulli { p }) => p,
            Some(Loss::GilbertElliott { loss_bad, .. }) if bad => loss_bad,
            Some(Loss::GilbertElliott { loss_good, .. }) => loss_good,
        };
        unit(self.key, seq, Purpose::Loss) < loss_p
    }

    /// One step of the chains at `seq`; returns the Gilbert-Elliott state `seq` is in.
    /// As in netem's `loss_gilb_ell()`, the sample sees the state before the
    /// transition, and the chain starts in the good state.
    fn step(&mut self, seq: u64) -> bool {
        let bad = self.bad;
        if let Some(Loss::GilbertElliott { p, r, .. }) = self.profile.loss {
            let x = unit(self.key, seq, Purpose::Transition);
            self.bad = if bad { x >= r } else { x < p };
        }
        if let Some(Delay { correlation, .. }) = self.profile.delay {
            let fresh = unit(self.key, seq, Purpose::Jitter);
            self.jitter_u = (1.0 - correlation) * fresh + correlation * self.jitter_u;
        }
        bad
    }

    /// The rate stage: the departure time of a sample entering the link at
    /// `enter_ns`, or `None` when the queue is full.
    fn serialise(&mut self, enter_ns: u64, bytes: u64) -> Option<u64> {
        let Some(rate) = self.profile.rate else {
            return Some(enter_ns);
        };
        let backlog = self.link_free_ns.saturating_sub(enter_ns) as f64 * rate.bytes_per_s / 1e9;
        if rate
            .queue_bytes
            .is_some_and(|limit| backlog + bytes as f64 > limit as f64)
        {
            return None;
        }
        self.link_free_ns = self
            .link_free_ns
            .max(enter_ns)
            .saturating_add(ns(bytes as f64 / rate.bytes_per_s));
        Some(self.link_free_ns)
    }

    /// netem's reorder choice (`gap`, then probability `p`) for a sample that
    /// reached the delay stage.
    fn reorder_selects(&mut self, seq: u64) -> bool {
        let Some(reorder) = self.profile.reorder else {
            return false;
        };
        let selected = self.since_reorder + 1 >= reorder.gap
            && unit(self.key, seq, Purpose::Reorder) < reorder.p;
        self.since_reorder = if selected { 0 } else { self.since_reorder + 1 };
        selected
    }

    /// The release time of a sample leaving the rate stage at `departure_ns` whose
    /// jitter comes from the uniform `u`: netem's `tabledist(base, jitter)`.
    fn release(&mut self, departure_ns: u64, u: f64) -> u64 {
        let delay_s = self
            .profile
            .delay
            .map_or(0.0, |d| d.base_s + d.jitter_s * d.distribution.quantile(u));
        let at_ns = departure_ns.saturating_add(ns(delay_s.max(0.0)));
        match self.profile.order {
            Order::Fifo => {
                self.last_release_ns = self.last_release_ns.max(at_ns);
                self.last_release_ns
            }
            Order::Any => at_ns,
        }
    }
}

/// The first instant at or after `t_ns` at which the link is up; `None` if never.
fn up_at(outage: &Outage, t_ns: u64) -> Option<u64> {
    match *outage {
        Outage::Down { .. } => None,
        Outage::Flapping {
            period_s,
            down_fraction,
            ..
        } => {
            let period_ns = ns(period_s).max(1);
            let down_ns = ns(down_fraction * period_s);
            let phase = t_ns % period_ns;
            if down_ns >= period_ns {
                None
            } else if phase < down_ns {
                Some(t_ns - phase + down_ns)
            } else {
                Some(t_ns)
            }
        }
    }
}

/// `seconds` in whole nanoseconds (saturating).
fn ns(seconds: f64) -> u64 {
    (seconds * 1e9).round() as u64
}

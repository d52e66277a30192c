//! Link profiles as a scenario writes them, and their range checks.

use serde::{Deserialize, Serialize};

/// A named link profile as written in a scenario's TOML (`[network.profiles.NAME]`).
///
/// All times are in seconds and every section is optional: the default profile is a
/// perfect link. [`NetemLink::decide`](crate::NetemLink::decide) applies the sections
/// in the order loss → outage → rate → reorder/delay → duplicate.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LinkProfile {
    pub delay: Option<Delay>,
    pub loss: Option<Loss>,
    pub duplicate: Option<Duplicate>,
    pub reorder: Option<Reorder>,
    #[serde(default)]
    pub order: Order,
    pub rate: Option<Rate>,
    pub outage: Option<Outage>,
}

/// tc-netem(8) `delay TIME [JITTER [CORRELATION]] [distribution DIST]`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Delay {
    /// The delay without jitter (s): the mean for every distribution.
    pub base_s: f64,
    /// The jitter's scale (s): the half-width for `uniform`, σ for `normal`, netem's
    /// table unit for `pareto` and `paretonormal`. Default 0.
    #[serde(default)]
    pub jitter_s: f64,
    #[serde(default)]
    pub distribution: Distribution,
    /// In `[0, 1]`. Default 0. As in netem it correlates the uniform draw behind each
    /// jitter sample, `next = (1 − ρ)·fresh + ρ·last`, which the netem wiki calls "not
    /// true statistical correlation, but an approximation": it also narrows the jitter.
    #[serde(default)]
    pub correlation: f64,
}

/// The jitter distribution (tc-netem(8) `distribution`).
///
/// The default is `uniform`: tc-netem(8) names Normal as the default, but iproute2
/// loads a table only when `distribution` is given and the kernel's `tabledist()` is
/// uniform without one.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    #[default]
    Uniform,
    Normal,
    Pareto,
    ParetoNormal,
}

/// tc-netem(8) `loss`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum Loss {
    /// `loss random P`: each sample is lost with probability `p`.
    Bernoulli { p: f64 },
    /// `loss gemodel p r 1-h 1-k`: a two-state Markov chain that starts in the good
    /// state; `p` is the good → bad and `r` the bad → good transition probability.
    GilbertElliott {
        p: f64,
        r: f64,
        /// Loss probability in the bad state (netem's `1-h`). Default 1.
        #[serde(default = "one")]
        loss_bad: f64,
        /// Loss probability in the good state (netem's `1-k`). Default 0.
        #[serde(default)]
        loss_good: f64,
    },
}

fn one() -> f64 {
    1.0
}

/// tc-netem(8) `duplicate P`: a delivered sample is delivered twice with probability
/// `p`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Duplicate {
    pub p: f64,
}

/// tc-netem(8) `reorder P [gap N]`: selected samples skip the delay ("are sent
/// immediately"), the others get it. After a selected sample the next `gap − 1` are
/// always delayed, then each is selected with probability `p`; `p = 1, gap = N` selects
/// every Nth sample. Gap 0 (the default) acts as 1, as in iproute2. Needs a `delay`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Reorder {
    pub p: f64,
    #[serde(default)]
    pub gap: u64,
}

/// Whether jitter may reorder samples.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Order {
    /// Release times never decrease, so jitter does not reorder (a serial link, like
    /// Toxiproxy, or netem with a FIFO child qdisc). Reorder-selected samples still
    /// overtake.
    #[default]
    Fifo,
    /// Each sample keeps its own release time, so jitter may reorder (netem's
    /// time-sorted queue).
    Any,
}

/// tc-netem(8) `rate RATE` with a byte-limited tail-drop queue in front of it.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Rate {
    pub bytes_per_s: f64,
    /// A sample is dropped when the bytes still to be serialised plus its own would
    /// exceed this. Default: unbounded.
    pub queue_bytes: Option<u64>,
}

/// The link is down (this crate's addition; netem has no outage).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Outage {
    /// Down for as long as the profile applies: the caller manages the window.
    Down {
        #[serde(default)]
        mode: OutageMode,
    },
    /// Down while `sent mod period < down_fraction · period` (phase 0 at sim time 0;
    /// `down_fraction = 1` is always down, like `down`).
    Flapping {
        period_s: f64,
        down_fraction: f64,
        #[serde(default)]
        mode: OutageMode,
    },
}

impl Outage {
    pub fn mode(&self) -> OutageMode {
        match *self {
            Self::Down { mode } | Self::Flapping { mode, .. } => mode,
        }
    }
}

/// What happens to a sample sent while the link is down.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum OutageMode {
    /// It is lost.
    #[default]
    Drop,
    /// It waits and enters the link when the link comes back up.
    Hold,
}

/// Longest delay, jitter or flapping period of a link (s): an hour. A link
/// that holds samples longer is down, which an outage says better.
pub const MAX_LINK_TIME_S: f64 = 3600.0;

impl LinkProfile {
    /// Every out-of-range value as (dotted field path relative to the profile, e.g.
    /// `"loss.p"`, message). Empty = valid. Probabilities and `down_fraction` must be
    /// in `[0, 1]`, times finite, ≥ 0 and at most [`MAX_LINK_TIME_S`],
    /// `rate.bytes_per_s` finite and > 0, `outage.period_s` in (0,
    /// [`MAX_LINK_TIME_S`]], and a `reorder` needs a `delay` (tc rejects it too).
    pub fn validate(&self) -> Vec<(String, String)> {
        let mut check = Checker::default();
        if let Some(delay) = &self.delay {
            check.time("delay.base_s", delay.base_s);
            check.time("delay.jitter_s", delay.jitter_s);
            check.probability("delay.correlation", delay.correlation);
        }
        match self.loss {
            Some(Loss::Bernoulli { p }) => check.probability("loss.p", p),
            Some(Loss::GilbertElliott {
                p,
                r,
                loss_bad,
                loss_good,
            }) => {
                check.probability("loss.p", p);
                check.probability("loss.r", r);
                check.probability("loss.loss_bad", loss_bad);
                check.probability("loss.loss_good", loss_good);
            }
            None => {}
        }
        if let Some(duplicate) = &self.duplicate {
            check.probability("duplicate.p", duplicate.p);
        }
        if let Some(reorder) = &self.reorder {
            check.probability("reorder.p", reorder.p);
            if self.delay.is_none() {
                check.fail("reorder", "needs a [delay] to reorder against".to_owned());
            }
        }
        if let Some(rate) = &self.rate {
            check.positive("rate.bytes_per_s", rate.bytes_per_s);
        }
        if let Some(Outage::Flapping {
            period_s,
            down_fraction,
            ..
        }) = self.outage
        {
            check.require(
                "outage.period_s",
                period_s > 0.0 && period_s <= MAX_LINK_TIME_S,
                &format!("in (0, {MAX_LINK_TIME_S}] s"),
                period_s,
            );
            check.probability("outage.down_fraction", down_fraction);
        }
        check.0
    }
}

#[derive(Default)]
struct Checker(Vec<(String, String)>);

impl Checker {
    fn fail(&mut self, path: &str, message: String) {
        self.0.push((path.to_owned(), message));
    }

    fn require(&mut self, path: &str, ok: bool, rule: &str, value: f64) {
        if !ok {
            self.fail(path, format!("must be {rule} (got {value})"));
        }
    }

    fn probability(&mut self, path: &str, value: f64) {
        self.require(path, (0.0..=1.0).contains(&value), "in [0, 1]", value);
    }

    fn time(&mut self, path: &str, value: f64) {
        self.require(
            path,
            (0.0..=MAX_LINK_TIME_S).contains(&value),
            &format!("in [0, {MAX_LINK_TIME_S}] s"),
            value,
        );
    }

    fn positive(&mut self, path: &str, value: f64) {
        self.require(
            path,
            value.is_finite() && value > 0.0,
            "finite and > 0",
            value,
        );
    }
}

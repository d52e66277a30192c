//! The lab network and the fault schedule, resolved: link rules for the fault layer
//! of every process, and process faults on the world's ticks for the supervisor
//! and the world's clock.

use netem::{LinkProfile, LinkRule, Outage, OutageMode, Pattern};

use crate::schema::{Fault, FaultAction, Scenario};

/// The name that stands for the motion-capture station in link patterns.
pub const MOCAP_STATION: &str = "mocap";

/// A process fault on the world's clock.
#[derive(Debug, Clone, PartialEq)]
pub struct ProcessFault {
    /// The tick at whose end the supervisor acts: every lockstep participant has
    /// finished the tick, and the next one waits until the fault is done.
    pub tick: u64,
    pub process: String,
    pub kind: ProcessFaultKind,
    /// The `[[faults]]` entry, e.g. `faults[2]`.
    pub field: String,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ProcessFaultKind {
    Kill,
    Terminate,
    /// Stopped after `tick`, continued when the world publishes `resume_tick`.
    Pause {
        resume_tick: u64,
    },
    /// Killed; the next `times` starts crash during start-up.
    CrashLoop {
        times: u32,
    },
    /// The next start reports ready this much wall time late.
    SlowStart {
        delay_s: f64,
    },
}

/// The directed process-name patterns of a link written `"A -> B"` or `"A <-> B"`.
pub(crate) fn parse_link(text: &str) -> Result<Vec<(String, String)>, String> {
    let (both, (a, b)) = if let Some(ends) = text.split_once("<->") {
        (true, ends)
    } else if let Some(ends) = text.split_once("->") {
        (false, ends)
    } else {
        return Err(format!(
            "must be \"FROM -> TO\" or \"A <-> B\" (got {text:?})"
        ));
    };
    let (a, b) = (a.trim(), b.trim());
    let well_formed = |name: &str| {
        !name.is_empty()
            && name
                .bytes()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == b'-' || c == b'*')
    };
    if !well_formed(a) || !well_formed(b) {
        return Err(format!(
            "each end must be a process name pattern of a-z, 0-9, '-' and '*' (got {text:?})"
        ));
    }
    let mut directions = vec![(a.to_owned(), b.to_owned())];
    if both {
        directions.push((b.to_owned(), a.to_owned()));
    }
    Ok(directions)
}

/// Sim time of `seconds`, in whole nanoseconds.
pub(crate) fn ns(seconds: f64) -> u64 {
    (seconds * 1e9).round() as u64
}

impl Scenario {
    /// The fault layer's rules, lowest precedence first: the `[[network.links]]`
    /// assignments for the whole run, then the link faults ordered by start time
    /// (a later fault overrides an earlier one while both apply). Meaningful for
    /// loaded (hence valid) scenarios only.
    pub fn link_rules(&self) -> Vec<LinkRule> {
        let mut rules = Vec::new();
        let mut push = |link: &str,
                        service: &str,
                        profile: &LinkProfile,
                        window: (u64, u64),
                        origin: String| {
            for (from, to) in parse_link(link).expect("validated") {
                rules.push(LinkRule {
                    from: Pattern::new(&from),
                    to: Pattern::new(&to),
                    service: Pattern::new(service),
                    profile: profile.clone(),
                    from_ns: window.0,
                    until_ns: window.1,
                    origin: origin.clone(),
                });
            }
        };
        for (i, assignment) in self.network.links.iter().enumerate() {
            push(
                &assignment.link,
                &assignment.service,
                &self.network.profiles[&assignment.profile],
                (0, u64::MAX),
                format!("network.links[{i}]"),
            );
        }
        for (i, fault) in self.faults_in_time_order() {
            let start = ns(fault.at_s);
            let end = fault.for_s.map_or(u64::MAX, |d| start + ns(d));
            let profile = match fault.action {
                FaultAction::Partition => LinkProfile {
                    outage: Some(Outage::Down {
                        mode: fault.mode.unwrap_or(OutageMode::Drop),
                    }),
                    ..LinkProfile::default()
                },
                FaultAction::SetLink => {
                    self.network.profiles[fault.profile.as_deref().expect("validated")].clone()
                }
                _ => continue,
            };
            let link = fault.link.as_deref().expect("validated");
            push(
                link,
                &fault.service,
                &profile,
                (start, end),
                format!("faults[{i}]"),
            );
        }
        rules
    }

    /// The process faults in the order they happen.
    pub fn process_faults(&self) -> Vec<ProcessFault> {
        let period = self.world.tick_period_ns();
        let tick_at = |seconds: f64| ns(seconds).div_ceil(period);
        self.faults_in_time_order()
            .filter_map(|(i, fault)| {
                let kind = match fault.action {
                    FaultAction::Kill => ProcessFaultKind::Kill,
                    FaultAction::Terminate => ProcessFaultKind::Terminate,
                    // Continued one tick later at the earliest: a pause ending
                    // within its own tick would be continued before it is stopped.
                    FaultAction::Pause => ProcessFaultKind::Pause {
                        resume_tick: tick_at(fault.at_s + fault.for_s.expect("validated"))
                            .max(tick_at(fault.at_s) + 1),
                    },
                    FaultAction::CrashLoop => ProcessFaultKind::CrashLoop {
                        times: fault.times.unwrap_or(3),
                    },
                    FaultAction::SlowStart => ProcessFaultKind::SlowStart {
                        delay_s: fault.delay_s.expect("validated"),
                    },
                    FaultAction::Partition | FaultAction::SetLink => return None,
                };
                Some(ProcessFault {
                    tick: tick_at(fault.at_s),
                    process: fault.process.clone().expect("validated"),
                    kind,
                    field: format!("faults[{i}]"),
                })
            })
            .collect()
    }

    /// `(index, fault)` by start time, file order among equal times.
    fn faults_in_time_order(&self) -> impl Iterator<Item = (usize, &Fault)> {
        let mut faults: Vec<(usize, &Fault)> = self.faults.iter().enumerate().collect();
        faults.sort_by(|a, b| a.1.at_s.total_cmp(&b.1.at_s));
        faults.into_iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn links_parse_in_one_or_both_directions() {
        assert_eq!(
            parse_link("mocap -> drone-*").unwrap(),
            vec![("mocap".to_owned(), "drone-*".to_owned())]
        );
        assert_eq!(
            parse_link("mission-server<->ugv").unwrap(),
            vec![
                ("mission-server".to_owned(), "ugv".to_owned()),
                ("ugv".to_owned(), "mission-server".to_owned())
            ]
        );
        assert!(parse_link("a - b").is_err());
        assert!(parse_link("A -> b").is_err());
        assert!(parse_link(" -> b").is_err());
    }
}

//! `[record]`: the run is recorded to `RUN_DIR/record.mcap` by a recorder process
//! (`lab run --record` adds the table with its defaults). What a recording holds
//! is decided here, so `lab check`, the recorder and a replay agree on it.

use serde::Deserialize;

use crate::validate::Violation;

/// The recorder's process name.
pub const RECORDER_PROCESS: &str = "recorder";

/// `[record]`: which services a recording holds, and how.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Record {
    /// Services to record: names with `*` wildcards (`"fleetlab/mocap/*"`). Default:
    /// every service of the run but the lab's own control traffic (heartbeats,
    /// lockstep acknowledgements, fault requests and link overrides), which a
    /// pattern must name to be recorded.
    pub services: Option<Vec<String>>,
    /// Keep one cloud in this many on each cloud service. Default 1, every cloud:
    /// more makes the file smaller and the cloud's receiver impossible to replay.
    #[serde(default = "every_cloud")]
    pub cloud_every: u32,
    /// Write each sample a second time as a Foxglove message where one fits
    /// (poses, transforms, point clouds), so the Foxglove app plays the file as
    /// it is. Default true.
    #[serde(default = "yes")]
    pub foxglove: bool,
}

fn every_cloud() -> u32 {
    1
}

fn yes() -> bool {
    true
}

impl Default for Record {
    fn default() -> Self {
        Self {
            services: None,
            cloud_every: every_cloud(),
            foxglove: yes(),
        }
    }
}

impl Record {
    /// Whether the recording holds the service `name`; `lab_control` says whether
    /// it is the lab's own control traffic (`ipc_schema::services::ServiceId::is_lab_control`).
    pub fn includes(&self, name: &str, lab_control: bool) -> bool {
        match &self.services {
            None => !lab_control,
            Some(patterns) => patterns.iter().any(|p| wildcard_match(p, name)),
        }
    }
}

/// Whether `text` matches `pattern`, where `*` stands for any run of characters.
fn wildcard_match(pattern: &str, text: &str) -> bool {
    let mut parts = pattern.split('*');
    let first = parts.next().unwrap_or_default();
    let Some(mut rest) = text.strip_prefix(first) else {
        return false;
    };
    let parts: Vec<&str> = parts.collect();
    let Some((last, middle)) = parts.split_last() else {
        return rest.is_empty();
    };
    for part in middle {
        match rest.find(part) {
            Some(at) => rest = &rest[at + part.len()..],
            None => return false,
        }
    }
    rest.len() >= last.len() && rest.ends_with(last)
}

pub(crate) fn validate(record: &Record) -> Vec<Violation> {
    let mut violations = Vec::new();
    if record.cloud_every == 0 {
        violations.push(Violation {
            field: "record.cloud_every".into(),
            message: "must be ≥ 1 (1 keeps every cloud)".into(),
        });
    }
    if let Some(patterns) = &record.services {
        if patterns.is_empty() {
            violations.push(Violation {
                field: "record.services".into(),
                message: "names no service: leave it out to record every service".into(),
            });
        }
        for (i, pattern) in patterns.iter().enumerate() {
            if !pattern.starts_with("fleetlab/") && !pattern.starts_with('*') {
                violations.push(Violation {
                    field: format!("record.services[{i}]"),
                    message: format!(
                        "{pattern:?} matches no service: the lab's services are named `fleetlab/…`"
                    ),
                });
            }
        }
    }
    violations
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wildcards_stand_for_any_run_of_characters() {
        assert!(wildcard_match("fleetlab/mocap/*", "fleetlab/mocap/leader"));
        assert!(wildcard_match("*", "fleetlab/clock"));
        assert!(wildcard_match(
            "fleetlab/*/depth_cloud",
            "fleetlab/vehicle/l/depth_cloud"
        ));
        assert!(wildcard_match("fleetlab/clock", "fleetlab/clock"));
        assert!(!wildcard_match("fleetlab/clock", "fleetlab/clock2"));
        assert!(!wildcard_match("fleetlab/mocap/*", "fleetlab/vehicle/a"));
        assert!(!wildcard_match(
            "*cmd*velocity",
            "fleetlab/vehicle/a/cmd/autopilot"
        ));
        assert!(wildcard_match("*a*a", "aa"));
        assert!(!wildcard_match("*a*a", "a"));
    }

    #[test]
    fn by_default_a_recording_holds_everything_but_the_labs_control_traffic() {
        let record = Record::default();
        assert!(record.includes("fleetlab/mocap/a", false));
        assert!(!record.includes("fleetlab/heartbeat", true));
        let named = Record {
            services: Some(vec!["fleetlab/heartbeat".into()]),
            ..Record::default()
        };
        assert!(named.includes("fleetlab/heartbeat", true));
    }

    #[test]
    fn patterns_that_cannot_match_and_zero_decimation_are_refused() {
        let record = Record {
            services: Some(vec!["mocap/*".into()]),
            cloud_every: 0,
            ..Record::default()
        };
        let fields: Vec<String> = validate(&record).into_iter().map(|v| v.field).collect();
        assert_eq!(fields, ["record.cloud_every", "record.services[0]"]);
    }
}

//! What a child process of the bench is told to do, passed as `key=value` arguments.

use std::path::PathBuf;

/// The transport under test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Path {
    /// fleetlab's runtime ports: header, fault layer (no faults), paired event.
    Fleetlab,
    /// iceoryx2 itself with the same payload types, QoS and event pairing: the limit.
    Raw,
    /// bincode 2 (serde) over a Unix domain socket: what a naive design would do.
    Serialized,
}

impl Path {
    pub const ALL: [Path; 3] = [Path::Fleetlab, Path::Raw, Path::Serialized];

    pub fn name(self) -> &'static str {
        match self {
            Path::Fleetlab => "fleetlab",
            Path::Raw => "raw",
            Path::Serialized => "serialized",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == s)
    }
}

/// What one sample carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Payload {
    /// A `MocapPose` (the mocap stream's sample).
    Pose,
    /// A depth cloud of this many points (`[Point]` + `CloudHeader`).
    Cloud(usize),
}

impl Payload {
    pub fn name(self) -> String {
        match self {
            Payload::Pose => "pose".into(),
            Payload::Cloud(n) if n % 1000 == 0 => format!("cloud {}k", n / 1000),
            Payload::Cloud(n) => format!("cloud {n}"),
        }
    }

    pub fn bytes(self) -> usize {
        match self {
            Payload::Pose => size_of::<ipc_schema::MocapPose>(),
            Payload::Cloud(n) => {
                size_of::<ipc_schema::CloudHeader>() + n * size_of::<ipc_schema::Point>()
            }
        }
    }

    fn arg(self) -> String {
        match self {
            Payload::Pose => "pose".into(),
            Payload::Cloud(n) => format!("cloud:{n}"),
        }
    }

    fn parse(s: &str) -> Option<Self> {
        match s.strip_prefix("cloud:") {
            Some(n) => n.parse().ok().map(Payload::Cloud),
            None => (s == "pose").then_some(Payload::Pose),
        }
    }
}

/// A child's role.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// Sends `count` samples, one per `interval_us`, then waits for stdin to close.
    Publisher,
    /// Receives until the last index (or silence), event-driven; prints its latencies.
    Subscriber,
    /// Recovery: a fleetlab pose publisher that reports its start-up milestones and
    /// publishes until killed.
    RecoveryPublisher,
}

impl Role {
    fn name(self) -> &'static str {
        match self {
            Role::Publisher => "pub",
            Role::Subscriber => "sub",
            Role::RecoveryPublisher => "recovery-pub",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        [Role::Publisher, Role::Subscriber, Role::RecoveryPublisher]
            .into_iter()
            .find(|r| r.name() == s)
    }
}

#[derive(Debug, Clone)]
pub struct ChildSpec {
    pub role: Role,
    pub path: Path,
    pub payload: Payload,
    pub count: u64,
    pub interval_us: u64,
    pub run_id: String,
    pub name: String,
    pub run_dir: PathBuf,
    pub incarnation: u32,
}

impl ChildSpec {
    pub fn to_args(&self) -> Vec<String> {
        vec![
            format!("role={}", self.role.name()),
            format!("path={}", self.path.name()),
            format!("payload={}", self.payload.arg()),
            format!("count={}", self.count),
            format!("interval_us={}", self.interval_us),
            format!("run_id={}", self.run_id),
            format!("name={}", self.name),
            format!("run_dir={}", self.run_dir.display()),
            format!("incarnation={}", self.incarnation),
        ]
    }

    pub fn from_args(args: &[String]) -> Result<Self, String> {
        let get = |key: &str| {
            args.iter()
                .find_map(|a| a.strip_prefix(key).and_then(|v| v.strip_prefix('=')))
                .ok_or_else(|| format!("child argument {key}= is missing"))
        };
        let number = |key: &str| get(key)?.parse::<u64>().map_err(|e| format!("{key}: {e}"));
        Ok(Self {
            role: Role::parse(get("role")?).ok_or("bad role")?,
            path: Path::parse(get("path")?).ok_or("bad path")?,
            payload: Payload::parse(get("payload")?).ok_or("bad payload")?,
            count: number("count")?,
            interval_us: number("interval_us")?,
            run_id: get("run_id")?.to_owned(),
            name: get("name")?.to_owned(),
            run_dir: PathBuf::from(get("run_dir")?),
            incarnation: number("incarnation")? as u32,
        })
    }

    pub fn process_args(&self) -> runtime::ProcessArgs {
        runtime::ProcessArgs {
            run_id: self.run_id.clone(),
            name: self.name.clone(),
            run_dir: self.run_dir.clone(),
            seed: 0,
            incarnation: self.incarnation,
        }
    }
}

//! The process context: who this process is, in which run, and its iceoryx2 node.

use std::cell::{Cell, RefCell};
use std::path::PathBuf;
use std::rc::Rc;

use iceoryx2::node::Node;
use iceoryx2::node::NodeCreationFailure;
use iceoryx2::prelude::{NodeBuilder, NodeName, SignalHandlingMode, ipc};

/// Retries of a node creation that failed with iceoryx2's `InternalError`.
const NODE_CREATION_RETRIES: u32 = 4;

use crate::fault::{LinkCounts, LinkPolicy, NetworkView, PerfectNetwork};
use crate::network::DecisionLog;
use crate::{RunNamespace, RuntimeError, source_id};

/// Arguments every lab process takes, from its command line or, as the supervisor
/// passes them, from the environment.
#[derive(clap::Args, Debug, Clone)]
pub struct ProcessArgs {
    /// Run id: selects the run's iceoryx2 namespace.
    #[arg(long, env = "FLEETLAB_RUN_ID")]
    pub run_id: String,
    /// This process's name (unique in the run), e.g. `world` or `drone-1`.
    #[arg(long, env = "FLEETLAB_PROCESS")]
    pub name: String,
    /// The run directory: logs go to `RUN_DIR/logs/NAME.log`.
    #[arg(long, env = "FLEETLAB_RUN_DIR")]
    pub run_dir: PathBuf,
    /// The run seed; every random stream derives from it.
    #[arg(long, env = "FLEETLAB_SEED", default_value_t = 0)]
    pub seed: u64,
    /// How many times this process was started before in this run.
    #[arg(long, env = "FLEETLAB_INCARNATION", default_value_t = 0)]
    pub incarnation: u32,
}

/// Set by the supervisor for a crash-loop fault: the process aborts during start-up.
pub const CRASH_AT_START_ENV: &str = "FLEETLAB_FAULT_CRASH_AT_START";
/// Set by the supervisor for a slow-start fault: wall milliseconds the process waits
/// before it reports ready.
pub const READY_DELAY_ENV: &str = "FLEETLAB_FAULT_READY_DELAY_MS";

/// A running lab process: identity, namespace, node and its view of the lab network
/// (the fault-layer policy its subscribers consult, and the counts of its links).
/// When it is dropped it writes its link report, `RUN_DIR/links/NAME.INCARNATION.json`.
pub struct ProcessContext {
    pub name: String,
    pub source_id: u64,
    pub incarnation: u32,
    pub seed: u64,
    pub run_dir: PathBuf,
    pub namespace: RunNamespace,
    pub node: Node<ipc::Service>,
    pub(crate) network: NetworkView,
    /// Samples sent per service, for the link report.
    pub(crate) published: RefCell<Vec<(String, Rc<Cell<u64>>)>>,
}

/// What a process writes about its links when it ends.
#[derive(Debug, serde::Serialize)]
pub struct LinkReport {
    pub process: String,
    pub incarnation: u32,
    pub published: Vec<PublishedCount>,
    pub links: Vec<LinkCounts>,
}

#[derive(Debug, serde::Serialize)]
pub struct PublishedCount {
    pub service: String,
    pub sent: u64,
}

impl ProcessContext {
    /// Joins the run: validates the identity and creates the node in the run's namespace.
    /// iceoryx2 handles SIGINT/SIGTERM: waits return a termination request, and the
    /// process ends cleanly with status 0.
    pub fn new(args: &ProcessArgs) -> Result<Self, RuntimeError> {
        Self::with_signal_handling(args, SignalHandlingMode::HandleTerminationRequests)
    }

    /// Like [`ProcessContext::new`]; with [`SignalHandlingMode::Disabled`] the process
    /// handles SIGINT/SIGTERM itself (the supervisor counts them).
    pub fn with_signal_handling(
        args: &ProcessArgs,
        signal_handling: SignalHandlingMode,
    ) -> Result<Self, RuntimeError> {
        if std::env::var_os(CRASH_AT_START_ENV).is_some() {
            eprintln!(
                "{}: {CRASH_AT_START_ENV} is set: crashing during start-up",
                args.name
            );
            std::process::abort();
        }
        let namespace = RunNamespace::new(&args.run_id)?;
        let node_name =
            NodeName::new(&args.name).map_err(|_| RuntimeError::InvalidProcessName {
                name: args.name.clone(),
                reason: "not a valid node name",
            })?;
        if ipc_schema::FixedName::new(&args.name).is_none() || args.name.is_empty() {
            return Err(RuntimeError::InvalidProcessName {
                name: args.name.clone(),
                reason: "must be 1 to 31 bytes",
            });
        }
        let config = namespace.iceoryx_config()?;
        let create = || {
            NodeBuilder::new()
                .name(&node_name)
                .signal_handling_mode(signal_handling)
                .config(&config)
                .create::<ipc::Service>()
        };
        // iceoryx2 0.10 can fail a node's creation with `InternalError` while other
        // nodes are being created at the same moment (eclipse-iceoryx/iceoryx2#1650:
        // a shared counter read before its creator sized it); it passes on a retry.
        // A few retries, a few milliseconds of wall time apart: this is about the
        // OS's resources, not the run's clock.
        let mut attempt = 0;
        let node = loop {
            match create() {
                Err(NodeCreationFailure::InternalError) if attempt < NODE_CREATION_RETRIES => {
                    attempt += 1;
                    std::thread::sleep(std::time::Duration::from_millis(5 << attempt));
                }
                result => break result.map_err(|e| RuntimeError::iceoryx("node creation", e))?,
            }
        };
        Ok(Self {
            name: args.name.clone(),
            source_id: source_id(&args.name),
            incarnation: args.incarnation,
            seed: args.seed,
            run_dir: args.run_dir.clone(),
            namespace,
            node,
            network: NetworkView::new(
                Box::new(PerfectNetwork),
                Box::new(DecisionLog::new(
                    &args.run_dir,
                    &args.name,
                    args.incarnation,
                )),
            ),
            published: RefCell::default(),
        })
    }

    /// Replaces the fault layer's policy (the lab network models plug in here).
    /// Set it before the first sample arrives.
    pub fn set_link_policy(&mut self, policy: Box<dyn LinkPolicy>) {
        self.network.policy = policy;
    }

    /// Puts this process on the scenario's lab network: its links get the models of
    /// the scenario's `[network]` and link faults. Call before the first sample arrives.
    pub fn join_lab_network(&mut self, scenario: &scenario::Scenario) {
        let names = scenario.processes().into_iter().map(|process| process.name);
        let serial_ports = scenario
            .vehicles
            .iter()
            .flat_map(|vehicle| {
                vehicle.serial.iter().map(|(port, timing)| {
                    (
                        ipc_schema::services::serial(&vehicle.name, port).name,
                        *timing,
                    )
                })
            })
            .collect();
        self.set_link_policy(Box::new(crate::network::ScenarioNetwork::new(
            self.seed,
            scenario.link_rules(),
            scenario.network.profiles.clone(),
            names,
            scenario::MOCAP_STATION,
            serial_ports,
        )));
    }

    /// Adds a rule to this process's lab network from sim time `now_ns` (from the
    /// supervisor, while the run goes).
    pub fn add_link_override(
        &self,
        rule: &ipc_schema::LinkOverride,
        now_ns: u64,
    ) -> Result<(), String> {
        self.network.policy.add_override(rule, now_ns)
    }

    /// The link counts and published counts so far.
    pub fn link_report(&self) -> LinkReport {
        LinkReport {
            process: self.name.clone(),
            incarnation: self.incarnation,
            published: self
                .published
                .borrow()
                .iter()
                .map(|(service, sent)| PublishedCount {
                    service: service.clone(),
                    sent: sent.get(),
                })
                .collect(),
            links: self.network.link_counts(),
        }
    }

    /// A counter of samples sent on `service`, reported in the link report.
    pub(crate) fn sent_counter(&self, service: &str) -> Rc<Cell<u64>> {
        let counter = Rc::new(Cell::new(0));
        self.published
            .borrow_mut()
            .push((service.to_owned(), Rc::clone(&counter)));
        counter
    }

    /// This process's name as it travels in samples.
    pub fn fixed_name(&self) -> ipc_schema::FixedName {
        ipc_schema::FixedName::new(&self.name).expect("validated in ProcessContext::new")
    }
}

impl Drop for ProcessContext {
    fn drop(&mut self) {
        let path = self
            .run_dir
            .join("links")
            .join(format!("{}.{}.json", self.name, self.incarnation));
        let written = std::fs::create_dir_all(path.parent().expect("a file in a directory"))
            .and_then(|()| {
                let text = serde_json::to_string_pretty(&self.link_report())
                    .map_err(std::io::Error::from)?;
                std::fs::write(&path, text)
            });
        if let Err(e) = written {
            tracing::error!(path = %path.display(), "cannot write the link report: {e}");
        }
    }
}

//! The process context: who this process is, in which run, and its iceoryx2 node.

use std::path::PathBuf;

use iceoryx2::node::Node;
use iceoryx2::prelude::{NodeBuilder, NodeName, SignalHandlingMode, ipc};

use crate::{RunNamespace, RuntimeError, fault::LinkPolicy, source_id};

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

/// A running lab process: identity, namespace, node and the fault-layer policy its
/// subscribers consult.
pub struct ProcessContext {
    pub name: String,
    pub source_id: u64,
    pub incarnation: u32,
    pub seed: u64,
    pub run_dir: PathBuf,
    pub namespace: RunNamespace,
    pub node: Node<ipc::Service>,
    pub(crate) links: Box<dyn LinkPolicy>,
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
        let node = NodeBuilder::new()
            .name(&node_name)
            .signal_handling_mode(signal_handling)
            .config(&config)
            .create::<ipc::Service>()
            .map_err(|e| RuntimeError::iceoryx("node creation", e))?;
        Ok(Self {
            name: args.name.clone(),
            source_id: source_id(&args.name),
            incarnation: args.incarnation,
            seed: args.seed,
            run_dir: args.run_dir.clone(),
            namespace,
            node,
            links: Box::new(crate::fault::PerfectNetwork),
        })
    }

    /// Replaces the fault layer's policy (the lab network models plug in here).
    pub fn set_link_policy(&mut self, policy: Box<dyn LinkPolicy>) {
        self.links = policy;
    }

    /// This process's name as it travels in samples.
    pub fn fixed_name(&self) -> ipc_schema::FixedName {
        ipc_schema::FixedName::new(&self.name).expect("validated in ProcessContext::new")
    }
}

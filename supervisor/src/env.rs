//! A run's coordinates for a client in another language: `run.json` (the run id,
//! the supervisor's pid, the iceoryx2 namespace, the vehicles and every service's
//! name pattern, types and QoS) and `iceoryx2.toml` (the iceoryx2 configuration
//! every node of the run uses), both in the run directory; and `lab env`, which
//! prints them as `export` lines a shell can source.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use ipc_schema::{SCHEMA_VERSION, services};
use runtime::RunNamespace;
use scenario::{Scenario, VehicleKind};
use serde_json::{Value, json};

/// The file in a run directory that names the running lab.
pub const RUN_FILE: &str = "run.json";

/// The iceoryx2 configuration of the run (`Config::from_file` in Rust,
/// `iceoryx2.config.from_file` in Python, `iox2_config_from_file` in C).
pub const ICEORYX_CONFIG_FILE: &str = "iceoryx2.toml";

fn type_json(info: &ipc_schema::wire::TypeInfo) -> Value {
    json!({
        "name": info.name,
        "type_name": info.type_name,
        "size": info.size,
        "alignment": info.align,
    })
}

/// Writes `run.json` and `iceoryx2.toml` into `run_dir`.
pub fn write_run_files(
    run_dir: &Path,
    namespace: &RunNamespace,
    scenario_path: &Path,
    scenario: &Scenario,
) -> Result<(), String> {
    let config = namespace.iceoryx_config().map_err(|e| e.to_string())?;
    let config_path = run_dir.join(ICEORYX_CONFIG_FILE);
    let toml = toml::to_string(&config).map_err(|e| format!("iceoryx2 config: {e}"))?;
    std::fs::write(&config_path, toml).map_err(|e| format!("{}: {e}", config_path.display()))?;
    let vehicles: Vec<Value> = scenario
        .vehicles
        .iter()
        .map(|v| {
            json!({
                "name": v.name,
                "model": format!("{:?}", v.model).to_lowercase(),
                "aerial": v.model.kind() == VehicleKind::Aerial,
                "mocap": v.sensors.mocap.is_some(),
            })
        })
        .collect();
    let services: Vec<Value> = services::catalog()
        .iter()
        .map(|s| {
            json!({
                "pattern": s.pattern,
                "payload": type_json(s.payload),
                "slice": s.slice,
                "user_header": s.user_header.map(type_json),
                "qos": s.qos,
                "link": s.link,
            })
        })
        .collect();
    let info = json!({
        "run_id": namespace.run_id(),
        "pid": std::process::id(),
        "scenario": scenario_path.display().to_string(),
        "schema_version": SCHEMA_VERSION,
        "schema_attribute": services::SCHEMA_ATTRIBUTE,
        "iceoryx2": {
            "prefix": namespace.prefix(),
            "root_path": root_path(namespace),
            "config": config_path.display().to_string(),
        },
        "vehicles": vehicles,
        "services": services,
    });
    let path = run_dir.join(RUN_FILE);
    std::fs::write(&path, format!("{info:#}\n")).map_err(|e| format!("{}: {e}", path.display()))
}

/// The root path as iceoryx2 takes it (a directory, with its trailing `/`).
fn root_path(namespace: &RunNamespace) -> String {
    format!("{}/", namespace.root_path().display())
}

/// `value` quoted for a POSIX shell.
fn quoted(value: &str) -> String {
    format!("'{}'", value.replace('\'', r"'\''"))
}

/// `lab env RUN_DIR|RUN_ID`: the `export` lines of the run's coordinates
/// (`eval "$(lab env RUN)"`). A run id alone gives the namespace (the prefix and
/// root path follow from it); a run directory also the directory and its
/// iceoryx2 configuration file.
pub fn env(run: &str) -> ExitCode {
    let dir = Path::new(run);
    let (run_id, run_dir) = if dir.join(RUN_FILE).is_file() {
        let file = dir.join(RUN_FILE);
        let info: Result<Value, String> = std::fs::read_to_string(&file)
            .map_err(|e| e.to_string())
            .and_then(|text| serde_json::from_str(&text).map_err(|e| e.to_string()));
        match info {
            Ok(info) => (
                info["run_id"].as_str().unwrap_or_default().to_owned(),
                Some(std::path::absolute(dir).unwrap_or_else(|_| dir.to_owned())),
            ),
            Err(e) => {
                eprintln!("error: {}: {e}", file.display());
                return ExitCode::from(2);
            }
        }
    } else {
        (run.to_owned(), None)
    };
    let namespace = match RunNamespace::new(&run_id) {
        Ok(namespace) => namespace,
        Err(e) => {
            eprintln!("error: {run}: neither a run directory (with {RUN_FILE}) nor a run id: {e}");
            return ExitCode::from(2);
        }
    };
    let mut vars = vec![
        ("FLEETLAB_RUN_ID", run_id.clone()),
        ("FLEETLAB_IOX2_PREFIX", namespace.prefix()),
        ("FLEETLAB_IOX2_ROOT_PATH", root_path(&namespace)),
    ];
    if let Some(dir) = run_dir {
        let config: PathBuf = dir.join(ICEORYX_CONFIG_FILE);
        vars.push(("FLEETLAB_RUN_DIR", dir.display().to_string()));
        if config.is_file() {
            vars.push(("FLEETLAB_IOX2_CONFIG", config.display().to_string()));
        }
    }
    for (name, value) in vars {
        say!("export {name}={}", quoted(&value));
    }
    ExitCode::SUCCESS
}

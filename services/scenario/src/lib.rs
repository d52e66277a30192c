//! The scenario file format: what a fleetlab run contains, as serde types with
//! validation. The world process, the vehicle processes and the supervisor all load
//! scenarios through [`Scenario::from_path`]; the supervisor starts the processes
//! of [`Scenario::processes`].
//!
//! Loading reports every mistake at once, each located like a rustc diagnostic:
//!
//! ```text
//! scenarios/x.toml:12:11: vehicles[1].sensors.mocap.rate_hz: must be > 0 (got -5)
//! ```
//!
//! Checking happens in layers, each reported completely before the next runs:
//! TOML syntax, then types and unknown fields (serde), then ranges and
//! cross-field rules. The field reference is `scenarios/README.md`.

mod chaos;
mod components;
mod document;
mod error;
mod faults;
mod generate;
mod placement;
mod plan;
mod record;
mod schema;
mod validate;

use std::path::{Path, PathBuf};

pub use chaos::{CHAOS_ACTIONS, Chaos, ChaosFault};
pub use error::{ScenarioError, ScenarioErrors};
pub use faults::{MOCAP_STATION, ProcessFault, ProcessFaultKind};
pub use generate::{
    FieldKind, Footprint, Generate, ObstacleField, PointRegion, Region, Scene, StartRegion,
    TaskPoint,
};
pub use plan::{PlannedProcess, Supervision};
pub use record::{RECORDER_PROCESS, Record};
pub use schema::{
    Avoidance, AvoidanceVariant, Axis, Battery, Bounds, Check, ClockMode, Comparison, Control,
    DepthCamera, Failsafe, Fan, Fault, FaultAction, FigureEightPath, Formation, FormationComponent,
    Gps, InitialPose, InstanceOverride, Lidar, LinkAssignment, Metric, Mission, Mocap, ModelParams,
    Network, Obstacle, Oscillation, PathFollowing, PathFollowingStep, PidGains, PositionController,
    PositionHoldGains, ProcessEntry, ProcessRole, RestartPolicy, Scenario, Sensors, Statistic,
    SupervisionSettings, UavTask, UgvTask, Ultrasonic, Vehicle, VehicleKind, VehicleModel,
    Waveform, World,
};
pub use validate::{MAX_CLOUD_POINTS, MAX_NAME_LEN, MAX_PROCESSES, MAX_SUPERVISION_S};

use document::{Document, Problem};
use error::LineIndex;
use validate::Violation;

impl Scenario {
    /// Reads and checks the scenario file at `path`.
    pub fn from_path(path: &Path) -> Result<Self, ScenarioErrors> {
        Self::from_path_with(path, |_| Vec::new())
    }

    /// Like [`Scenario::from_path`], with further checks: once the built-in
    /// validation passes, `extra` returns its own violations as (field path,
    /// message) pairs, reported exactly like the built-in ones.
    pub fn from_path_with(
        path: &Path,
        extra: impl FnOnce(&Scenario) -> Vec<(String, String)>,
    ) -> Result<Self, ScenarioErrors> {
        let file = path.display().to_string();
        match std::fs::read_to_string(path) {
            Ok(text) => Self::from_str_with(&text, &file, extra),
            Err(e) => Err(ScenarioErrors::new(vec![ScenarioError {
                file,
                line: 0,
                column: 0,
                field: None,
                message: format!("cannot read the scenario: {e}"),
            }])),
        }
    }

    /// Parses and checks scenario `text`; `origin` names it in error messages.
    pub fn from_str(text: &str, origin: &str) -> Result<Self, ScenarioErrors> {
        Self::from_str_with(text, origin, |_| Vec::new())
    }

    /// Like [`Scenario::from_str`], with the further checks of
    /// [`Scenario::from_path_with`].
    pub fn from_str_with(
        text: &str,
        origin: &str,
        extra: impl FnOnce(&Scenario) -> Vec<(String, String)>,
    ) -> Result<Self, ScenarioErrors> {
        let located = |problems: Vec<Problem>| {
            let lines = LineIndex::new(text);
            let errors = problems
                .into_iter()
                .map(|problem| {
                    let (line, column) = lines.position(problem.span.start);
                    ScenarioError {
                        file: origin.to_owned(),
                        line,
                        column,
                        field: problem.field,
                        message: problem.message,
                    }
                })
                .collect();
            ScenarioErrors::new(errors)
        };
        let document = Document::parse(text).map_err(located)?;
        let scenario: Self = document.deserialize().map_err(located)?;
        let mut violations = validate::validate(&scenario);
        if violations.is_empty() {
            violations = extra(&scenario)
                .into_iter()
                .map(|(field, message)| Violation { field, message })
                .collect();
        }
        if violations.is_empty() {
            return Ok(scenario);
        }
        Err(located(
            violations
                .into_iter()
                .map(|v| Problem {
                    span: document.span_of(&v.field),
                    field: Some(v.field),
                    message: v.message,
                })
                .collect(),
        ))
    }

    /// The scenario as a run with `seed` runs it: `[generate]` drawn with `seed`
    /// (see [`generate`](crate::Generate)), `seed` set, as TOML that loads to the same
    /// run. `text` is the file this scenario was loaded from, `origin` its name.
    pub fn resolve(&self, text: &str, origin: &str, seed: u64) -> Result<String, ScenarioErrors> {
        let scene = match &self.generate {
            Some(generate) => generate::draw(self, generate, seed).map_err(|v| {
                let lines = LineIndex::new(text);
                let span = Document::parse(text)
                    .map(|d| d.span_of(&v.field))
                    .unwrap_or(0..0);
                let (line, column) = lines.position(span.start);
                ScenarioErrors::new(vec![ScenarioError {
                    file: origin.to_owned(),
                    line,
                    column,
                    field: Some(v.field),
                    message: format!("{} (seed {seed})", v.message),
                }])
            })?,
            None => Scene::default(),
        };
        let faults = match &self.chaos {
            Some(chaos) => chaos::draw(self, chaos, &self.fault_targets(), seed),
            None => Vec::new(),
        };
        let written = (|| {
            let mut document: toml::Table =
                toml::from_str(text).map_err(|e| format!("the scenario is not TOML: {e}"))?;
            let seed = i64::try_from(seed)
                .map_err(|_| format!("seed {seed} does not fit a TOML integer"))?;
            document.insert("seed".into(), toml::Value::Integer(seed));
            generate::write(&mut document, &scene)?;
            chaos::write(&mut document, &faults)?;
            let origin_dir = Path::new(origin).parent().unwrap_or(Path::new(""));
            rebase_comparisons(&mut document, origin_dir);
            toml::to_string(&document)
                .map_err(|e| format!("cannot write the resolved scenario: {e}"))
        })();
        let header = format!("# {origin} resolved for seed {seed} by lab run\n");
        written.map(|body| header + &body).map_err(|message| {
            ScenarioErrors::new(vec![ScenarioError {
                file: origin.to_owned(),
                line: 0,
                column: 0,
                field: None,
                message,
            }])
        })
    }

    /// The processes a process fault may hit: every process of the run but the
    /// world.
    pub fn fault_targets(&self) -> Vec<String> {
        plan::expand(self)
            .into_iter()
            .filter(|p| p.role != ProcessRole::World)
            .map(|p| p.name)
            .collect()
    }

    /// The vehicle called `name`.
    pub fn vehicle(&self, name: &str) -> Option<&Vehicle> {
        self.vehicles.iter().find(|v| v.name == name)
    }
}

/// The file a check's `compare.scenario` names, for a scenario loaded from
/// `origin` (relative paths start from its directory).
pub fn comparison_path(origin: &Path, comparison: &Comparison) -> PathBuf {
    let path = Path::new(&comparison.scenario);
    let dir = origin.parent().unwrap_or(Path::new(""));
    std::path::absolute(dir.join(path)).unwrap_or_else(|_| dir.join(path))
}

/// Makes every check's `compare.scenario` absolute, from `base`, so that the
/// scenario written elsewhere (a run's resolved file, a sweep's grid point)
/// still names the same files.
fn rebase_comparisons(document: &mut toml::Table, base: &Path) {
    let Some(toml::Value::Array(checks)) = document.get_mut("checks") else {
        return;
    };
    for check in checks {
        if let Some(toml::Value::String(file)) =
            check.get_mut("compare").and_then(|c| c.get_mut("scenario"))
        {
            let joined = base.join(&*file);
            *file = std::path::absolute(&joined)
                .unwrap_or(joined)
                .display()
                .to_string();
        }
    }
}

/// [`rebase_comparisons`] on a scenario's text, for a copy of a file loaded from
/// `origin` written elsewhere. Text without comparisons is returned as it is.
pub fn rebase_comparisons_text(text: &str, origin: &Path) -> Result<String, String> {
    let mut document: toml::Table =
        toml::from_str(text).map_err(|e| format!("the scenario is not TOML: {e}"))?;
    let compares = |check: &toml::Value| check.get("compare").is_some();
    if !matches!(document.get("checks"), Some(toml::Value::Array(checks)) if checks.iter().any(compares))
    {
        return Ok(text.to_owned());
    }
    rebase_comparisons(&mut document, origin.parent().unwrap_or(Path::new("")));
    toml::to_string(&document).map_err(|e| format!("cannot write the scenario: {e}"))
}

impl World {
    /// Duration of one control/lockstep tick (ns); exact, as `tick_hz` divides 10⁹.
    pub fn tick_period_ns(&self) -> u64 {
        1_000_000_000 / u64::from(self.tick_hz)
    }

    /// RK4 steps per tick; exact, as `physics_hz` is a multiple of `tick_hz`.
    pub fn physics_steps_per_tick(&self) -> u32 {
        self.physics_hz / self.tick_hz
    }
}

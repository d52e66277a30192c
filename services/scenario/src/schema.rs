//! The scenario file's types: every field, its unit and its default.
//!
//! Units are SI; angles are in degrees only where the field name ends in `_deg`.
//! The world frame is right-handed with z up and yaw counter-clockwise from +x
//! (REP 103). The floor is the plane z = 0.
//!
//! Tables with a `kind` key (`[[world.obstacles]]`, `[vehicles.control]`) are enums
//! whose variant `kind` names. They are written internally tagged in the file and
//! deserialised through [`crate::Scenario::from_str`], which keeps each field's
//! location for error messages; the serde derives below therefore describe the
//! externally tagged form `{ box = { center = … } }` that the loader feeds them.

use std::collections::BTreeMap;

use serde::Deserialize;

/// A whole scenario file: one fleetlab run.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short identifier of the run.
    pub name: String,
    /// What the scenario reproduces; free text.
    #[serde(default)]
    pub description: String,
    /// Run seed: every random stream of the run is derived from it. Default 0.
    #[serde(default)]
    pub seed: u64,
    /// Simulated duration of the run (s).
    pub duration_s: f64,
    /// The simulated lab.
    pub world: World,
    /// The robots, in file order.
    #[serde(default)]
    pub vehicles: Vec<Vehicle>,
    /// Supervision defaults for every process.
    #[serde(default)]
    pub supervision: SupervisionSettings,
    /// Processes started after the world, in start order; see
    /// [`Scenario::processes`] for the complete plan.
    #[serde(default)]
    pub processes: Vec<ProcessEntry>,
    /// Conditions on the run's metrics; the run passes only if all hold.
    #[serde(default)]
    pub checks: Vec<Check>,
    /// The lab's Wi-Fi: link profiles and the links they apply to.
    #[serde(default)]
    pub network: Network,
    /// Faults injected at given sim times, in any order.
    #[serde(default)]
    pub faults: Vec<Fault>,
    /// The mission server's mission (uav-ugv-leader-follower Fig. 3.5), if the run
    /// has one.
    pub mission: Option<Mission>,
    /// A formation flight (quadral-fuzzy-formation), if the run has one.
    pub formation: Option<Formation>,
    /// A UGV-UAV path-following formation (ugv-uav-path-following-landing), if the
    /// run has one.
    pub path_following: Option<PathFollowing>,
    /// Parts of the scene drawn from the run seed; `lab run` resolves them.
    pub generate: Option<crate::generate::Generate>,
    /// Faults drawn from the run seed; `lab run` resolves them into `faults`.
    pub chaos: Option<crate::chaos::Chaos>,
    /// The run is recorded to `RUN_DIR/record.mcap` (`lab run --record` adds it).
    pub record: Option<crate::record::Record>,
}

/// `[formation]`: a leader with a depth camera flies to a goal; the workers keep
/// the places in the formation that the leader computes and sends them
/// (quadral-fuzzy-formation §III).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Formation {
    /// The drone with the 3D sensor (a vehicle with `kind = "formation"` control
    /// and a `[vehicles.sensors.depth_camera]`).
    pub leader: String,
    /// The workers, in their order in the formation: left to right along the
    /// cruiser formation's back line, front to back in the safe line.
    pub workers: Vec<String>,
    /// Where the leader flies [x, y, z] (m); inside the world bounds.
    pub goal: [f64; 3],
    /// The leader has arrived within this distance of the goal (m). Default 1.2:
    /// the paper's fuzzy position control (Tables 1–2) stops the leader about
    /// 1 m short (`control::formation::leader`), so a smaller one is never met.
    #[serde(default = "default_goal_tolerance")]
    pub goal_tolerance_m: f64,
    /// Each worker's distance from the leader in the cruiser formation (m).
    /// Default 1.5.
    #[serde(default = "default_formation_spacing")]
    pub spacing_m: f64,
    /// Angle the cruiser formation's back line spans, seen from the leader
    /// (degrees, in [0, 180]): the workers stand on an arc behind it, equally
    /// spaced, the first at its left end. Default 90.
    #[serde(default = "default_arc")]
    pub arc_deg: f64,
    /// Distance between consecutive drones of the safe line formation (m).
    /// Default 1.0.
    #[serde(default = "default_line_spacing")]
    pub line_spacing_m: f64,
    /// Half the edge of each worker's security cube (m; §III-C): another drone
    /// inside it can make the worker detour. Default 1.
    #[serde(default = "default_security_cube")]
    pub security_cube_half_m: f64,
    /// Rate of the desired positions the leader sends each worker (Hz). Default 20.
    #[serde(default = "default_reference_rate")]
    pub reference_rate_hz: f64,
    /// Period of the position samples the formation metrics are computed on (s).
    /// Default 0.2, as the paper's §IV.
    #[serde(default = "default_sample_period")]
    pub sample_period_s: f64,
    /// Settling time of a regroup after a switch between the cruiser and the
    /// line (s, at most 2): the samples from the switch until the worker farthest
    /// from its new place could reach it at a worker's top speed, plus this, are
    /// left out of the formation metrics. Default 2.
    #[serde(default = "default_settle")]
    pub settle_s: f64,
}

fn default_goal_tolerance() -> f64 {
    1.2
}

fn default_formation_spacing() -> f64 {
    1.5
}

fn default_security_cube() -> f64 {
    1.0
}

fn default_arc() -> f64 {
    90.0
}

fn default_line_spacing() -> f64 {
    1.0
}

fn default_reference_rate() -> f64 {
    20.0
}

fn default_sample_period() -> f64 {
    0.2
}

fn default_settle() -> f64 {
    2.0
}

impl Formation {
    /// The leader and the workers, leader first.
    pub fn members(&self) -> impl Iterator<Item = &str> {
        std::iter::once(self.leader.as_str()).chain(self.workers.iter().map(String::as_str))
    }
}

/// `[path_following]`: a ground robot and a drone as one virtual structure,
/// following a path and landing on the ground robot (ugv-uav-path-following-landing
/// §III–V). The ground station (a `[[processes]]` entry with role =
/// "ground-station") reads both vehicles' motion capture and commands both over
/// the lab's Wi-Fi every `control_period_s`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathFollowing {
    /// The ground robot, the formation's virtual robot (a vehicle with
    /// `kind = "station"` control).
    pub ugv: String,
    /// The drone (a Bebop with `kind = "station"` control).
    pub uav: String,
    /// The path; default the paper's figure eight (§V-A).
    #[serde(default)]
    pub path: FigureEightPath,
    /// V_d, or V_dmax with `cautious` (m/s), > 0 and at most the ground robot's
    /// top speed.
    pub speed_mps: f64,
    /// Cautious navigation (eq. 20): V_d = V_dmax / (1 + |ψ̇₁|) while |ψ̇₁| > 0.5
    /// rad/s. Default false: V_d constant.
    #[serde(default)]
    pub cautious: bool,
    /// e_c of eq. (7) (m): farther from the path than this, the virtual robot
    /// goes back to it instead of moving along it. Default 0.5
    /// (`control::path_following::station::DEFAULT_PATH_ERROR_THRESHOLD_M`).
    #[serde(default = "default_path_error_threshold")]
    pub path_error_threshold_m: f64,
    /// The station's control period (s); a whole number of world ticks. Default
    /// 0.1 (§IV-E).
    #[serde(default = "default_control_period")]
    pub control_period_s: f64,
    /// The drone's descent rate during the final touchdown (m/s). Default 0.3.
    #[serde(default = "default_touchdown_descent")]
    pub touchdown_descent_mps: f64,
    /// The landing formation is reached when the drone is within this distance of
    /// its place in it (m); the touchdown then begins. Default 0.05.
    #[serde(default = "default_approach_tolerance")]
    pub approach_tolerance_m: f64,
    /// The mission, in order.
    pub steps: Vec<PathFollowingStep>,
}

fn default_path_error_threshold() -> f64 {
    control::path_following::station::DEFAULT_PATH_ERROR_THRESHOLD_M
}

fn default_control_period() -> f64 {
    control::path_following::station::CONTROL_PERIOD_S
}

fn default_touchdown_descent() -> f64 {
    control::path_following::station::DEFAULT_TOUCHDOWN_DESCENT_MPS
}

fn default_approach_tolerance() -> f64 {
    control::path_following::station::DEFAULT_APPROACH_TOLERANCE_M
}

/// `path = { … }`: c(s) = (A_x sin(2πs/P), A_y sin(πs/P), 0), ugv-uav-path-following-landing §V-A.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FigureEightPath {
    /// A_x (m). Default 0.8.
    pub x_amplitude_m: f64,
    /// A_y (m). Default 1.2.
    pub y_amplitude_m: f64,
    /// P, in units of s. Default 100.
    pub period: f64,
}

impl Default for FigureEightPath {
    fn default() -> Self {
        Self {
            x_amplitude_m: 0.8,
            y_amplitude_m: 1.2,
            period: 100.0,
        }
    }
}

/// One `[[path_following.steps]]` entry.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathFollowingStep {
    /// `"navigate"`: the navigation formation q_dn (a landed drone takes off);
    /// `"land"`: the landing formation q_dl, then the touchdown.
    pub uav: UavTask,
    /// `"follow"`: the ground robot moves along the path at V_d; `"stop"`: V_d = 0.
    pub ugv: UgvTask,
    /// How long the step lasts (s): a navigation, from its start; a landing, from
    /// the touchdown. Required on every step but the last, which then lasts until
    /// the run ends.
    pub for_s: Option<f64>,
}

/// What the drone does in a path-following step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UavTask {
    Navigate,
    Land,
}

/// What the ground robot does in a path-following step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UgvTask {
    Follow,
    Stop,
}

/// `[mission]`: a drone leads through waypoints, a ground robot follows its x-y;
/// the mission server releases the next waypoint only once the follower is close.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mission {
    /// The drone (a vehicle with `kind = "mission"` control).
    pub leader: String,
    /// The ground robot following the leader's x-y (`kind = "mission"` control);
    /// none: the drone flies the waypoints alone.
    pub follower: Option<String>,
    /// Waypoints [x, y, z] (m), in order; inside the world bounds.
    pub waypoints: Vec<[f64; 3]>,
    /// Height the drone climbs to before the mission starts (m), ≥ 0.5 as the
    /// paper's takeoff check. Default 0.5.
    #[serde(default = "default_takeoff_altitude")]
    pub takeoff_altitude_m: f64,
    /// The leader counts as at a waypoint within this distance (m). Default 0.1.
    #[serde(default = "default_waypoint_tolerance")]
    pub waypoint_tolerance_m: f64,
    /// The next waypoint is released once the follower is this close to the
    /// leader's x-y (m). Default 0.25 (§3.4).
    #[serde(default = "default_release_distance")]
    pub release_distance_m: f64,
    /// Where the drone lands at the mission's end [x, y] (m): the workspace's
    /// centre. Default [0, 0].
    #[serde(default)]
    pub landing: [f64; 2],
    /// Rate of the orders the mission server sends (Hz). Default 50.
    #[serde(default = "default_order_rate")]
    pub order_rate_hz: f64,
    /// No mission progress (takeoff, a release, a reach, the landing) for this long
    /// is a stall: the server records it as an event (s). Default 15.
    #[serde(default = "default_stall_timeout")]
    pub stall_timeout_s: f64,
    /// What a stall leads to: `"report"` (record it, keep waiting: the thesis's
    /// server), `"skip"` (release the next waypoint, or the mission end, whatever
    /// the follower's distance) or `"land"` (end the mission: land at `landing`).
    /// Default `"report"`.
    #[serde(default)]
    pub stall_policy: control::mission_server::StallPolicy,
}

fn default_stall_timeout() -> f64 {
    15.0
}

fn default_takeoff_altitude() -> f64 {
    0.5
}

fn default_waypoint_tolerance() -> f64 {
    0.1
}

fn default_release_distance() -> f64 {
    0.25
}

fn default_order_rate() -> f64 {
    50.0
}

/// The simulated lab: clock, physics, space, obstacles and disturbances.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct World {
    /// How simulated time advances. Default lockstep.
    #[serde(default)]
    pub mode: ClockMode,
    /// Control tick: the world's publication and lockstep rate (Hz). Default 100.
    #[serde(default = "default_tick_hz")]
    pub tick_hz: u32,
    /// Internal RK4 integration rate (Hz); a multiple of `tick_hz`, at least 1000.
    /// Default 1000.
    #[serde(default = "default_physics_hz")]
    pub physics_hz: u32,
    /// Gravitational acceleration along -z (m/s²). Default 9.81.
    #[serde(default = "default_gravity")]
    pub gravity: f64,
    /// The box every body, obstacle and setpoint must stay inside.
    pub bounds: Bounds,
    /// Static obstacles.
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// When set, obstacles whose heights overlap must stand at least this far apart
    /// in x-y (m), so `lab check` rejects a scene where they touch or interpenetrate.
    /// Unset: obstacles may overlap (a wall built of boxes).
    pub obstacle_gap_m: Option<f64>,
    /// Pedestal fans blowing horizontally (airflow disturbance).
    #[serde(default)]
    pub fans: Vec<Fan>,
    /// An outdoor wind over the whole site; none: still air.
    pub wind: Option<Wind>,
}

/// `[world.wind]`: a steady wind with gusts (uniform over the site).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wind {
    /// Mean horizontal wind velocity `[vx, vy]` (m/s; where the air goes).
    pub mean_mps: [f64; 2],
    /// σ of the horizontal gusts per axis (m/s; the vertical a third). Default 0.
    #[serde(default)]
    pub gust_sigma_mps: f64,
    /// Correlation time of the gusts (s). Default 3.
    #[serde(default = "default_gust_tau_s")]
    pub gust_tau_s: f64,
}

fn default_gust_tau_s() -> f64 {
    3.0
}

fn default_tick_hz() -> u32 {
    100
}

fn default_physics_hz() -> u32 {
    1000
}

fn default_gravity() -> f64 {
    9.81
}

/// How simulated time advances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ClockMode {
    /// Tick k+1 starts only once every participant acknowledged tick k:
    /// reproducible and debugger-friendly.
    #[default]
    Lockstep,
    /// Ticks are paced by the wall clock.
    Realtime,
}

/// An axis-aligned box in the world frame (m).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// Lowest corner [x, y, z].
    pub min: [f64; 3],
    /// Highest corner [x, y, z].
    pub max: [f64; 3],
}

impl Bounds {
    /// Whether `point` lies inside the box or on its boundary.
    pub fn contains(&self, point: [f64; 3]) -> bool {
        (0..3).all(|axis| self.min[axis] <= point[axis] && point[axis] <= self.max[axis])
    }
}

/// A static obstacle; `kind` selects the shape.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum Obstacle {
    /// A box, possibly rotated about z.
    Box {
        /// Centre [x, y, z] (m).
        center: [f64; 3],
        /// Full extents [x, y, z] along the box's own axes (m).
        size: [f64; 3],
        /// Rotation about z (degrees, CCW). Default 0.
        #[serde(default)]
        yaw_deg: f64,
    },
    /// A vertical cylinder standing on the floor (a tree trunk).
    Cylinder {
        /// Centre of the base [x, y] (m).
        base: [f64; 2],
        /// Radius (m).
        radius: f64,
        /// Height above the floor (m).
        height: f64,
    },
    /// A straight wall standing on the floor.
    Wall {
        /// One end of the wall's centre line [x, y] (m).
        from: [f64; 2],
        /// The other end [x, y] (m).
        to: [f64; 2],
        /// Height above the floor (m).
        height: f64,
        /// Thickness across the centre line (m). Default 0.1.
        #[serde(default = "default_wall_thickness")]
        thickness: f64,
    },
    /// A sphere.
    Sphere {
        /// Centre [x, y, z] (m).
        center: [f64; 3],
        /// Radius (m).
        radius: f64,
    },
}

fn default_wall_thickness() -> f64 {
    0.1
}

/// A pedestal fan: a horizontal jet that disturbs flying vehicles
/// (uav-ugv-leader-follower §4.3, Table 4.2: Polaris PSF 40, 400 mm, 1350 rpm).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fan {
    /// Hub centre [x, y, z] (m).
    pub position: [f64; 3],
    /// Heading of the airflow in the horizontal plane (degrees, CCW from +x).
    pub direction_deg: f64,
    /// Propeller diameter (m). Default 0.4 (Table 4.2).
    #[serde(default = "default_fan_diameter")]
    pub diameter: f64,
    /// Mean air speed at the outlet (m/s). Default 4.0, an estimate for a 40 cm
    /// pedestal fan at full speed (the paper gives no airflow figure).
    #[serde(default = "default_fan_outlet_speed")]
    pub outlet_speed: f64,
    /// Turbulence intensity: standard deviation of the air speed over its mean,
    /// in [0, 1]. Default 0.1.
    #[serde(default = "default_fan_turbulence_intensity")]
    pub turbulence_intensity: f64,
}

fn default_fan_diameter() -> f64 {
    0.4
}

fn default_fan_outlet_speed() -> f64 {
    4.0
}

fn default_fan_turbulence_intensity() -> f64 {
    0.1
}

/// One robot of the fleet.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    /// Unique name, `[a-z0-9-]+`; names the vehicle's process and services.
    pub name: String,
    /// Which robot this is.
    pub model: VehicleModel,
    /// Pose at the start of the run.
    pub initial: InitialPose,
    /// Overrides of the model's nominal physical parameters.
    #[serde(default)]
    pub params: ModelParams,
    /// Sensors carried; absent tables mean the sensor is not fitted.
    #[serde(default)]
    pub sensors: Sensors,
    /// What the onboard computer runs; `None`: no controller (the vehicle idles).
    pub control: Option<Control>,
    /// The onboard computer's failsafes (sim-time timeouts).
    #[serde(default)]
    pub failsafe: Failsafe,
    /// A ground robot's obstacle avoidance (uav-ugv-leader-follower §3.5).
    #[serde(default)]
    pub avoidance: Avoidance,
    /// `[vehicles.serial.PORT]`: serial lines between the vehicle's boards, timed
    /// as their reader reads them (`netem::SerialPort`; its defaults are the
    /// Arduino → Pixhawk port of lidar-tree-avoidance-sdnlc §4.1).
    #[serde(default)]
    pub serial: BTreeMap<String, netem::SerialPort>,
    /// `[vehicles.companion]`: a companion board (the paper's Arduino Mega) that
    /// filters the LiDAR's laps and writes the kept points to the autopilot over a
    /// serial port; it runs as the process `<vehicle>-companion`.
    pub companion: Option<Companion>,
}

impl Vehicle {
    /// The name of the vehicle's companion-board process, if it has one.
    pub fn companion_process(&self) -> Option<String> {
        self.companion
            .as_ref()
            .map(|_| format!("{}-companion", self.name))
    }
}

/// `[vehicles.companion]`: the companion board (lidar-tree-avoidance-sdnlc §4.1).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Companion {
    /// The `[vehicles.serial.PORT]` it writes to. Default `"lidar"`.
    pub port: String,
}

impl Default for Companion {
    fn default() -> Self {
        Self {
            port: "lidar".to_owned(),
        }
    }
}

/// `[vehicles.avoidance]`: the ground robot's obstacle avoidance.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Avoidance {
    /// `"paper"`: §3.5 as written (it keeps marking a wall while it decelerates in
    /// front of it); `"corrected"`: fleetlab's fix (the default).
    pub variant: AvoidanceVariant,
}

/// Which obstacle-avoidance algorithm a ground robot runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AvoidanceVariant {
    Paper,
    #[default]
    Corrected,
}

/// `[vehicles.failsafe]`: what the onboard computer does when its inputs go
/// stale, modelled on PX4 (the state machines are `control::failsafe`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Failsafe {
    /// Silence of the pose source (motion capture) before the vehicle holds on its
    /// last estimate (s; PX4 COM_POS_FS_DELAY). Default 0.2.
    pub pose_timeout_s: f64,
    /// Time holding on the estimate before it lands (s). Default 1.
    pub estimate_hold_s: f64,
    /// Rate of the landing without a pose (m/s). Default 0.3.
    pub blind_descent_rate_mps: f64,
    /// Silence of the mission server before the vehicle holds position (s; PX4
    /// COM_DL_LOSS_T). Default 1.
    pub datalink_loss_timeout_s: f64,
    /// Time holding before it lands (s; then NAV_DLL_ACT = Land). Default 5.
    pub datalink_hold_then_land_s: f64,
    /// Oldest mission order acted upon (s); older ones, and ones not newer than the
    /// last accepted (a healed link's backlog), are never acted upon. Default 0.5.
    pub command_max_age_s: f64,
}

impl Default for Failsafe {
    fn default() -> Self {
        Self {
            pose_timeout_s: 0.2,
            estimate_hold_s: 1.0,
            blind_descent_rate_mps: 0.3,
            datalink_loss_timeout_s: 1.0,
            datalink_hold_then_land_s: 5.0,
            command_max_age_s: 0.5,
        }
    }
}

impl Vehicle {
    /// Aerial or ground, from the model.
    pub fn kind(&self) -> VehicleKind {
        self.model.kind()
    }
}

/// The robot models of the papers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VehicleModel {
    /// Quanser QDrone quadrotor (uav-ugv-leader-follower).
    Qdrone,
    /// Parrot Bebop 2 quadrotor (ugv-uav-path-following-landing).
    Bebop,
    /// Quanser QBot 2e differential-drive robot (uav-ugv-leader-follower).
    Qbot2e,
    /// Adept Pioneer 3-DX differential-drive robot (ugv-uav-path-following-landing).
    Pioneer3dx,
    /// 550 mm carbon X-frame quadrotor with a Pixhawk, GPS and a Sweep LiDAR
    /// (lidar-tree-avoidance-sdnlc §5, Table 1); thrust/torque like the QDrone.
    X550,
}

impl VehicleModel {
    /// Whether the model flies or drives.
    pub fn kind(self) -> VehicleKind {
        match self {
            Self::Qdrone | Self::Bebop | Self::X550 => VehicleKind::Aerial,
            Self::Qbot2e | Self::Pioneer3dx => VehicleKind::Ground,
        }
    }
}

/// Whether a vehicle flies or drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VehicleKind {
    /// A multirotor.
    Aerial,
    /// A wheeled robot on the floor.
    Ground,
}

/// A pose at the start of the run.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialPose {
    /// Position [x, y, z] (m); inside the world bounds.
    pub position: [f64; 3],
    /// Heading (degrees, CCW from +x). Default 0.
    #[serde(default)]
    pub yaw_deg: f64,
}

/// Overrides of a model's nominal parameters; `None` keeps the model's value.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelParams {
    /// Total mass (kg).
    pub mass: Option<f64>,
    /// Principal moments of inertia [Jxx, Jyy, Jzz] (kg·m²).
    pub inertia: Option<[f64; 3]>,
    /// Maximum horizontal speed (m/s).
    pub max_speed: Option<f64>,
    /// Time constant of a velocity autopilot's horizontal response (s; Bebop
    /// only), keeping the model's top speeds. Default Table I's (1/K₂ ≈ 5.5 s
    /// forward, 1/K₄ ≈ 5.8 s lateral, identified on a real Bebop 2).
    pub horizontal_time_constant_s: Option<f64>,
}

/// The sensors a vehicle carries; each table present fits that sensor, and an
/// empty table fits it with the defaults below.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sensors {
    /// Motion-capture pose, delivered over the lab's Wi-Fi.
    pub mocap: Option<Mocap>,
    /// GNSS position.
    pub gps: Option<Gps>,
    /// Time-of-flight depth camera (point cloud).
    pub depth_camera: Option<DepthCamera>,
    /// 360° planar scanning LiDAR.
    pub lidar: Option<Lidar>,
    /// Forward ultrasonic range finder.
    pub ultrasonic: Option<Ultrasonic>,
    /// Barometric altimeter (the Pixhawk's MS5611).
    pub barometer: Option<Barometer>,
    /// Battery state of charge.
    pub battery: Option<Battery>,
}

/// Motion capture (OptiTrack in uav-ugv-leader-follower §3.3).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Mocap {
    /// Pose rate (Hz). Default 100.
    pub rate_hz: f64,
    /// Position noise, standard deviation per axis (m). Default 0.002 (the
    /// manufacturer's 2 mm accuracy).
    pub noise_m: f64,
    /// Probability that a pose sample is lost, in [0, 1). Default 0.
    pub dropout_probability: f64,
}

impl Default for Mocap {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            noise_m: 0.002,
            dropout_probability: 0.0,
        }
    }
}

/// GNSS receiver (the outdoor flights of lidar-tree-avoidance-sdnlc).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Gps {
    /// Fix rate (Hz), at most 20. Default 5.
    pub rate_hz: f64,
    /// Horizontal position noise, standard deviation per axis (m). Default 1.0.
    pub noise_m: f64,
}

impl Default for Gps {
    fn default() -> Self {
        Self {
            rate_hz: 5.0,
            noise_m: 1.0,
        }
    }
}

/// Barometric altimeter (the Pixhawk's MS5611 in lidar-tree-avoidance-sdnlc §5:
/// "a barometer to estimate the height").
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Barometer {
    /// Sample rate (Hz). Default 50.
    pub rate_hz: f64,
    /// Altitude noise, standard deviation (m), of each reading and of the slow
    /// drift alike. Default 0.1, the MS5611's resolution at its highest
    /// oversampling (0.012 mbar).
    pub noise_m: f64,
}

impl Default for Barometer {
    fn default() -> Self {
        Self {
            rate_hz: 50.0,
            noise_m: 0.1,
        }
    }
}

/// Time-of-flight depth camera (Mesa SR4000 in quadral-fuzzy-formation).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DepthCamera {
    /// Frame rate (Hz), at most 54 (the SR4000's maximum). Default 20.
    pub rate_hz: f64,
    /// Pixels per row. Default 176.
    pub width: u32,
    /// Rows. Default 144.
    pub height: u32,
    /// Horizontal field of view (degrees), below 180. Default 69.
    pub h_fov_deg: f64,
    /// Vertical field of view (degrees), below 180. Default 56.
    pub v_fov_deg: f64,
    /// Maximum range (m), at most 10. Default 10.
    pub max_range_m: f64,
    /// Range noise, standard deviation (m). Default 0.01.
    pub noise_m: f64,
}

impl Default for DepthCamera {
    fn default() -> Self {
        Self {
            rate_hz: 20.0,
            width: 176,
            height: 144,
            h_fov_deg: 69.0,
            v_fov_deg: 56.0,
            max_range_m: 10.0,
            noise_m: 0.01,
        }
    }
}

/// Scanning LiDAR (Scanse Sweep v1 in lidar-tree-avoidance-sdnlc).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Lidar {
    /// Rotation rate: one full scan per turn (Hz), 2 to 10. Default 5.
    pub rate_hz: f64,
    /// Angle between beams (degrees), in (0, 360]. Default 1.
    pub resolution_deg: f64,
    /// Maximum range (m), at most 40. Default 40.
    pub max_range_m: f64,
    /// Range noise, standard deviation (m). Default 0.01.
    pub noise_m: f64,
}

impl Default for Lidar {
    fn default() -> Self {
        Self {
            rate_hz: 5.0,
            resolution_deg: 1.0,
            max_range_m: 40.0,
            noise_m: 0.01,
        }
    }
}

/// Ultrasonic range finder (HC-SR04 in uav-ugv-leader-follower §3.5).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Ultrasonic {
    /// Measurement rate (Hz), at most 20 (a ping cycle takes at least 50 ms).
    /// Default 20.
    pub rate_hz: f64,
    /// Full opening angle of the beam (degrees), below 180. Default 15.
    pub cone_deg: f64,
    /// Shortest measurable range (m), at least 0.02. Default 0.02.
    pub min_m: f64,
    /// Longest measurable range (m), at most 4. Default 4.
    pub max_m: f64,
}

impl Default for Ultrasonic {
    fn default() -> Self {
        Self {
            rate_hz: 20.0,
            cone_deg: 15.0,
            min_m: 0.02,
            max_m: 4.0,
        }
    }
}

/// Battery model.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Battery {
    /// Usable energy when full (Wh). Default 30 (a 3S 2700 mAh pack).
    pub capacity_wh: f64,
    /// State of charge at the start, in (0, 1]. Default 1.
    pub initial_fraction: f64,
}

impl Default for Battery {
    fn default() -> Self {
        Self {
            capacity_wh: 30.0,
            initial_fraction: 1.0,
        }
    }
}

/// The onboard controller; `kind` selects it.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum Control {
    /// Fly or drive to a point and hold it.
    PositionHold {
        /// Position to hold [x, y, z] (m); inside the world bounds.
        setpoint: [f64; 3],
        /// Heading to hold (degrees, CCW from +x). Default 0.
        #[serde(default)]
        yaw_deg: f64,
        /// PID gains replacing the controller's defaults, per axis.
        gains: Option<PositionHoldGains>,
        /// The position controller (uav-ugv-leader-follower §3.6). Default cascade.
        #[serde(default)]
        controller: PositionController,
        /// Moves one coordinate of the setpoint back and forth over time (the
        /// position-control test, Fig. 3.12); none: a fixed setpoint.
        oscillation: Option<Oscillation>,
    },
    /// Fly the mission server's orders (`fleetlab/mission/<vehicle>`, over the
    /// lab's Wi-Fi) under the command-age gate and the datalink failsafe; idle on
    /// the floor until the first order.
    Mission {
        /// PID gains replacing the position loop's defaults, per axis.
        gains: Option<PositionHoldGains>,
        /// The position controller flying the orders (uav-ugv-leader-follower
        /// §3.6, §4.3: the PID and the fuzzy mission runs). Default cascade.
        #[serde(default)]
        controller: PositionController,
    },
    /// Fly in the scenario's `[formation]`: its leader to the goal, a worker to
    /// the place the leader sends it (over the lab's Wi-Fi).
    Formation {},
    /// Fly a straight line at a constant altitude on GPS and the barometer, round
    /// the trees the companion board reports over the serial port, under the
    /// SDNLC (lidar-tree-avoidance-sdnlc §3–4, §6); the line starts where the
    /// vehicle takes off.
    TreeAvoidance {
        /// The line's end, `[x, y]` (m).
        goal: [f64; 2],
        /// The flight altitude z_p (m). Default 1 (§6).
        #[serde(default = "default_tree_altitude_m")]
        altitude_m: f64,
        /// The reference's speed along the line and the arcs (m/s). Default 0.5.
        #[serde(default = "default_tree_cruise_speed_mps")]
        cruise_speed_mps: f64,
        /// Δr: how far outside l_s the repulsion ends and the arc runs (m).
        /// Default 0.3.
        #[serde(default = "default_tree_extra_radius_m")]
        extra_radius_m: f64,
        /// `"scan-time"`: late laps are projected from the pose the vehicle had
        /// when they were taken (default); `"current"`: from the current pose, as
        /// the paper does.
        #[serde(default)]
        obstacle_pose: ObstaclePose,
    },
    /// Act on the ground station's commands (`[path_following]`, over the lab's
    /// Wi-Fi): a Bebop passes its normalised autopilot input on, a ground robot
    /// turns its control point's velocity reference into (v, ω); both hold (hover,
    /// stop) when the commands go stale, and a Bebop lands after the datalink
    /// failsafe's hold.
    Station {},
}

/// Where a tree-avoidance autopilot projects a late lap from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObstaclePose {
    #[default]
    ScanTime,
    Current,
}

fn default_tree_altitude_m() -> f64 {
    1.0
}

fn default_tree_cruise_speed_mps() -> f64 {
    control::lidar_avoidance::planner::DEFAULT_CRUISE_SPEED_MPS
}

fn default_tree_extra_radius_m() -> f64 {
    control::lidar_avoidance::planner::DEFAULT_EXTRA_RADIUS_M
}

impl Control {
    /// The position loop's gains the file sets, if any.
    pub fn gains(&self) -> Option<PositionHoldGains> {
        match *self {
            Self::PositionHold { gains, .. } | Self::Mission { gains, .. } => gains,
            Self::Formation {} | Self::Station {} | Self::TreeAvoidance { .. } => None,
        }
    }
}

/// `oscillation = { … }` of a position hold: the setpoint's `axis` coordinate is
/// `setpoint ± amplitude` along a waveform.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Oscillation {
    pub axis: Axis,
    /// `"sine"` or `"square"`.
    pub waveform: Waveform,
    /// Peak offset (m; degrees for yaw).
    pub amplitude: f64,
    /// Period (s), > 0.
    pub period_s: f64,
    /// When the oscillation starts (s of sim time). Default 10.
    #[serde(default = "default_oscillation_start")]
    pub start_s: f64,
}

fn default_oscillation_start() -> f64 {
    10.0
}

impl Oscillation {
    /// The controller's moving target around a hold at `setpoint`, `yaw_deg`.
    pub fn moving_target(
        &self,
        setpoint: [f64; 3],
        yaw_deg: f64,
    ) -> control::reference::MovingTarget {
        use control::reference::{self as reference, TargetAxis};
        let (axis, scale) = match self.axis {
            Axis::X => (TargetAxis::X, 1.0),
            Axis::Y => (TargetAxis::Y, 1.0),
            Axis::Z => (TargetAxis::Z, 1.0),
            Axis::Yaw => (TargetAxis::Yaw, std::f64::consts::PI / 180.0),
        };
        reference::MovingTarget {
            base: control::position_hold::PositionTarget {
                position_m: nalgebra::Vector3::from(setpoint),
                yaw_rad: yaw_deg.to_radians(),
            },
            axis,
            oscillation: reference::Oscillation {
                waveform: match self.waveform {
                    Waveform::Sine => reference::Waveform::Sine,
                    Waveform::Square => reference::Waveform::Square,
                },
                amplitude: self.amplitude * scale,
                period_s: self.period_s,
                start_s: self.start_s,
            },
        }
    }
}

/// The shape of an [`Oscillation`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Waveform {
    Sine,
    Square,
}

/// The drone's position controller: the position error and its rate per axis in,
/// thrust and attitude commands to the onboard stabilizer out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PositionController {
    /// fleetlab's PID cascade (eq. 3.9) on a reference model that shapes setpoint
    /// steps (a smooth takeoff, no overshoot).
    #[default]
    Cascade,
    /// The paper's PID per axis (eq. 3.9) on the raw setpoint.
    Pid,
    /// The fuzzy PD of Table 3.2 per axis.
    Fuzzy,
    /// The fuzzy PD on a prefiltered reference.
    FuzzyPrefilter,
}

/// Per-axis PID gains of the position-hold controller's outer loops; absent axes
/// keep the controller's defaults. Heading is held by the attitude loop, which has
/// no PID to tune here.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PositionHoldGains {
    /// Horizontal position, both axes (error in m).
    pub xy: Option<PidGains>,
    /// Altitude (error in m).
    pub z: Option<PidGains>,
}

/// Gains of one PID loop, acting on the error in SI units.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidGains {
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain.
    pub ki: f64,
    /// Derivative gain.
    pub kd: f64,
}

/// A `supervision` table: how a process is restarted and watched. Every field is
/// optional; an unset one falls through to the next, less specific table (instance
/// override → process entry → top-level `[supervision]` → built-in default).
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupervisionSettings {
    /// When the process is restarted. Default temporary for the world (a restart
    /// would lose the run's physics), permanent for every other process.
    pub restart: Option<RestartPolicy>,
    /// Delay before the second restart in a row (s; the first is immediate, as
    /// OTP's); doubles with each further one. Default 0.1.
    pub backoff_initial_s: Option<f64>,
    /// Cap of the restart delay (s). Default 5.
    pub backoff_max_s: Option<f64>,
    /// More restarts than this within `restart_period_s` fail the run instead of
    /// flapping. Default 5.
    pub max_restarts: Option<u32>,
    /// Window of the restart intensity limit (s). Default 10.
    pub restart_period_s: Option<f64>,
    /// Time from start to the ready report before the start fails (s). Default 10.
    pub ready_timeout_s: Option<f64>,
    /// Longest silence between two heartbeats before the process is killed (s).
    /// Default 1.
    pub heartbeat_deadline_s: Option<f64>,
    /// Time between SIGTERM and SIGKILL when stopping (s). Default 3.
    pub stop_grace_s: Option<f64>,
}

/// When a process that exited is restarted (Erlang/OTP meanings).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RestartPolicy {
    /// Always.
    Permanent,
    /// Only after an abnormal exit: a non-zero status, or a signal other than the
    /// supervisor's own stop.
    Transient,
    /// Never.
    Temporary,
}

/// One `[[processes]]` entry: a process, or with `count` a fleet of them.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProcessEntry {
    /// `[a-z0-9-]+`; with `count`, instances are named `NAME-1` … `NAME-count`.
    pub name: String,
    /// What the process is to the run.
    pub role: ProcessRole,
    /// Executable: a file name looked up beside `lab`, or a path. Default by role:
    /// "sim-world" for the world, by the vehicle's model for a vehicle ("drone" or
    /// "ugv"), "mission-server", "ground-station"; required for a service.
    pub binary: Option<String>,
    /// Extra command-line arguments.
    #[serde(default)]
    pub args: Vec<String>,
    /// Extra environment variables.
    #[serde(default)]
    pub env: BTreeMap<String, String>,
    /// Number of instances of a fleet template; `None`: a single process named `name`.
    pub count: Option<u32>,
    /// Whether the lockstep clock waits for this process every tick. Default true
    /// for the vehicle and mission-server roles, false for a service.
    pub lockstep: Option<bool>,
    /// Supervision of this entry's processes.
    #[serde(default)]
    pub supervision: SupervisionSettings,
    /// Per-instance overrides of a fleet template.
    #[serde(default)]
    pub instances: Vec<InstanceOverride>,
}

/// What a process is to the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProcessRole {
    /// The simulator; always present, started first.
    World,
    /// A vehicle's onboard computer; named after its vehicle.
    Vehicle,
    /// The mission server.
    MissionServer,
    /// The ground station of a `[path_following]` run.
    GroundStation,
    /// A vehicle's companion board (`[vehicles.companion]`), named
    /// `<vehicle>-companion`.
    Companion,
    /// The recorder of a `[record]` run, named `recorder`: added by the lab,
    /// never declared.
    #[serde(skip_deserializing)]
    Recorder,
    /// Any other program.
    Service,
}

/// Overrides for one instance of a fleet template.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InstanceOverride {
    /// Which instance, 1-based, at most the entry's `count`.
    pub index: u32,
    /// Replaces the entry's `args`.
    pub args: Option<Vec<String>>,
    /// Merged over the entry's `env`.
    #[serde(default)]
    pub env: BTreeMap<String, String>,
    /// Merged over the entry's `supervision`.
    #[serde(default)]
    pub supervision: SupervisionSettings,
}

/// A named condition on one metric of the run.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Check {
    /// Unique, non-empty; names the check in the run's summary.
    pub name: String,
    /// What is measured.
    pub metric: Metric,
    /// The vehicle measured: required by the setpoint metrics, an optional filter
    /// of the contact and rejected-command counts (all vehicles when absent).
    pub vehicle: Option<String>,
    /// The process whose restarts are counted; required by, and only for, `restarts`.
    pub process: Option<String>,
    /// Start of the time window of a setpoint metric (s of sim time). Default 0.
    pub from_s: Option<f64>,
    /// End of the time window of a setpoint metric (s of sim time). Default: the
    /// run's `duration_s`.
    pub to_s: Option<f64>,
    /// Largest value that passes.
    pub max: Option<f64>,
    /// Smallest value that passes.
    pub min: Option<f64>,
    /// `axis_error`, `tree_tracking_error_m`, `tree_truth_error`: the axis of the
    /// error.
    pub axis: Option<Axis>,
    /// `axis_error`, `path_formation_error`, `tree_tracking_error_m`,
    /// `tree_truth_error`: the statistic of the error over the window.
    pub statistic: Option<Statistic>,
    /// `path_formation_error`: which formation variable's error.
    pub component: Option<FormationComponent>,
    /// The paper's value of the same measurement, printed beside fleetlab's (e.g.
    /// from uav-ugv-leader-follower Table 4.3); it does not decide the check.
    pub paper: Option<f64>,
    /// `mission_release_violations`: how far beyond the release rule the ground
    /// truth may be (m), for a rule a process applies to its own noisy measurement;
    /// requires `tolerance_basis`.
    pub tolerance_m: Option<f64>,
    /// Why the tolerance is what it is (the measurement's documented noise bound).
    pub tolerance_basis: Option<String>,
    /// Holds the value against the same measurement (metric, vehicle, window) in
    /// a run of another scenario with the same seed, which `lab run` runs after
    /// this one: a claim a paper makes between two of its experiments.
    pub compare: Option<Comparison>,
}

/// `compare = { scenario = "…", relation = "above", factor = 1.0 }` of a check.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Comparison {
    /// The other scenario's file, relative to this file's directory.
    pub scenario: String,
    /// `"above"`: the value must exceed `factor` × the other run's; `"below"`: be
    /// under it.
    pub relation: Relation,
    /// Default 1.
    #[serde(default = "default_factor")]
    pub factor: f64,
}

fn default_factor() -> f64 {
    1.0
}

/// How a compared value must lie against the other run's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Relation {
    Above,
    Below,
}

impl Comparison {
    /// Whether `value` lies as required against `baseline`.
    pub fn holds(&self, value: f64, baseline: f64) -> bool {
        match self.relation {
            Relation::Above => value > self.factor * baseline,
            Relation::Below => value < self.factor * baseline,
        }
    }

    /// The requirement in words, e.g. `> 1 × path-following-0.45.toml's`.
    pub fn describe(&self) -> String {
        let sign = match self.relation {
            Relation::Above => ">",
            Relation::Below => "<",
        };
        let file = std::path::Path::new(&self.scenario)
            .file_name()
            .map_or_else(
                || self.scenario.clone(),
                |f| f.to_string_lossy().into_owned(),
            );
        format!("{sign} {} × {file}'s (same seed)", self.factor)
    }
}

/// An axis of a vehicle's error from its setpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    X,
    Y,
    Z,
    Yaw,
}

impl Axis {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::X => "x",
            Self::Y => "y",
            Self::Z => "z",
            Self::Yaw => "yaw",
        }
    }
}

/// A formation variable of ugv-uav-path-following-landing's virtual structure,
/// q = [x_f y_f z_f ρ_f α_f β_f] (§III).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FormationComponent {
    X,
    Y,
    Z,
    Rho,
    Alpha,
    Beta,
}

impl FormationComponent {
    /// Its index in q.
    pub fn index(self) -> usize {
        self as usize
    }

    pub fn as_str(self) -> &'static str {
        ["x", "y", "z", "rho", "alpha", "beta"][self.index()]
    }
}

/// A statistic of an error signal over a window (Table 4.3's rows).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Statistic {
    Max,
    Min,
    /// Peak to peak: max − min.
    P2p,
    Mean,
    Median,
    /// Root mean square.
    Rmse,
}

impl Statistic {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Max => "max",
            Self::Min => "min",
            Self::P2p => "p2p",
            Self::Mean => "mean",
            Self::Median => "median",
            Self::Rmse => "rmse",
        }
    }
}

/// The metrics a check can bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
pub enum Metric {
    /// Largest distance between a vehicle and its position-hold setpoint (m).
    #[serde(rename = "setpoint_error_max_m")]
    SetpointErrorMax,
    /// Root mean square of that distance (m).
    #[serde(rename = "setpoint_error_rms_m")]
    SetpointErrorRms,
    /// A statistic (`statistic`) of one axis (`axis`) of the signed error, position
    /// minus setpoint (m; yaw in rad, wrapped), over the window.
    #[serde(rename = "axis_error")]
    AxisError,
    /// Number of contacts begun: touches, landings and collisions.
    #[serde(rename = "contacts")]
    Contacts,
    /// Number of hard contacts: closing speed above the world's hard-impact speed
    /// (1 m/s), i.e. hard landings and crashes.
    #[serde(rename = "hard_contacts")]
    HardContacts,
    /// Contacts begun with an obstacle.
    #[serde(rename = "obstacle_contacts")]
    ObstacleContacts,
    /// Contacts begun between two vehicles.
    #[serde(rename = "vehicle_contacts")]
    VehicleContacts,
    /// Contacts begun with the floor: take-offs from rest, landings, falls.
    #[serde(rename = "ground_contacts")]
    GroundContacts,
    /// Highest altitude of one vehicle over the window (m).
    #[serde(rename = "altitude_max_m")]
    AltitudeMax,
    /// Lowest altitude of one vehicle over the window (m).
    #[serde(rename = "altitude_min_m")]
    AltitudeMin,
    /// Sim time spent outside the world bounds over the window (s), summed over the
    /// vehicles (or of one).
    #[serde(rename = "out_of_bounds_s")]
    OutOfBounds,
    /// Largest distance outside the world bounds over the window (m); 0 inside.
    #[serde(rename = "out_of_bounds_max_m")]
    OutOfBoundsMax,
    /// Number of vehicle commands the world rejected.
    #[serde(rename = "rejected_commands")]
    RejectedCommands,
    /// Number of restarts of one process.
    #[serde(rename = "restarts")]
    Restarts,
    /// Simulated time reached (s).
    #[serde(rename = "sim_time_s")]
    SimTime,
    /// Simulated time over wall-clock time.
    #[serde(rename = "real_time_factor")]
    RealTimeFactor,
    /// `[mission]`: how many waypoints the leader reached in their order (the
    /// mission server's record).
    #[serde(rename = "mission_waypoints_reached")]
    MissionWaypointsReached,
    /// `[mission]`: releases of a waypoint (or of the landing) at which the
    /// follower was not within the release distance of the leader's x-y, measured
    /// on the world's ground truth at the release's sim time.
    #[serde(rename = "mission_release_violations")]
    MissionReleaseViolations,
    /// `[mission]`: distance of the leader's final position from the landing
    /// point on the floor (m).
    #[serde(rename = "mission_landing_error_m")]
    MissionLandingError,
    /// `[mission]`: stalls the mission server recorded (no progress for
    /// `stall_timeout_s`).
    #[serde(rename = "mission_stalls")]
    MissionStalls,
    /// `[mission]`: what the stall policy gave up: waypoints released, or the
    /// mission ended, outside the release rule after a stall.
    #[serde(rename = "mission_skips")]
    MissionSkips,
    /// `[mission]`: sim time at which the mission server saw the leader land (s);
    /// no value when it never did.
    #[serde(rename = "mission_finish_s")]
    MissionFinish,
    /// `[mission]`: root mean square of the leader's distance from the waypoint
    /// it holds, from reaching it to the next release (m), on the ground truth:
    /// the drone's repositioning accuracy of §4.3 (Figs. 4.18–4.19).
    #[serde(rename = "mission_hold_error_rms_m")]
    MissionHoldErrorRms,
    /// `[formation]`: the leader's final distance from the goal (m).
    #[serde(rename = "formation_goal_error_m")]
    FormationGoalError,
    /// `[formation]`: the largest |distance − nominal distance in the current
    /// shape| of a pair (m), over the position samples from the first reference
    /// to the arrival, deviations and detours included, regroups after a change
    /// of shape left out (§IV, Fig. 15); with `vehicle`, only the pairs it is in.
    #[serde(rename = "formation_distance_error_max_m")]
    FormationDistanceErrorMax,
    /// `[formation]`: the smallest distance between two drones of the formation
    /// over every position sample (m).
    #[serde(rename = "formation_separation_min_m")]
    FormationSeparationMin,
    /// `[formation]`: number of switches between the cruiser and the safe
    /// formation.
    #[serde(rename = "formation_mode_switches")]
    FormationModeSwitches,
    /// `[path_following]`: largest distance ñ of the ground robot's control point
    /// from the path over the window (m), on the world's ground truth.
    #[serde(rename = "path_deviation_max_m")]
    PathDeviationMax,
    /// `[path_following]`: root mean square of ñ over the window (m).
    #[serde(rename = "path_deviation_rms_m")]
    PathDeviationRms,
    /// `[path_following]`: a statistic (`statistic`: max, mean or rmse) of the
    /// magnitude of one formation error |q̃| (`component`) over the window, as the
    /// ground station computed it each control period (Figs. 7, 11, 15); periods
    /// with the drone landed, when the shape has no meaning, are left out.
    #[serde(rename = "path_formation_error")]
    PathFormationError,
    /// `[path_following]`: number of touchdowns of the drone on the ground robot.
    #[serde(rename = "touchdowns")]
    Touchdowns,
    /// `[path_following]`: largest horizontal distance between the drone's and the
    /// ground robot's centres at a touchdown (m).
    #[serde(rename = "touchdown_offset_max_m")]
    TouchdownOffsetMax,
    /// `[path_following]`: largest vertical speed relative to the ground robot at a
    /// touchdown (m/s).
    #[serde(rename = "touchdown_speed_max_mps")]
    TouchdownSpeedMax,
    /// `[path_following]`: largest |α̃| in the ground station's last control
    /// period before a touchdown (rad; the landing line of Figs. 7, 11, 15): how
    /// well the landing formation had brought the drone behind the ground robot.
    #[serde(rename = "touchdown_alpha_error_max_rad")]
    TouchdownAlphaErrorMax,
    /// `[path_following]`: number of mission steps the ground station started.
    #[serde(rename = "path_steps_started")]
    PathStepsStarted,
    /// Tree avoidance: a statistic (`statistic`: max, mean or rmse) of one axis's
    /// |reference − the autopilot's GPS and barometer estimate| (`axis`: x, y or z)
    /// over the mission (from the end of the take-off, within the window): the
    /// paper's error "measured by the GPS" (§6, Fig. 13).
    #[serde(rename = "tree_tracking_error_m")]
    TreeTrackingError,
    /// Tree avoidance: the same of |reference − ground truth| (`axis` x, y, z, or
    /// yaw against the reference heading, rad).
    #[serde(rename = "tree_truth_error")]
    TreeTruthError,
    /// Tree avoidance: the largest |ẋ|, |ẏ| or |ż| over the mission, on the
    /// ground truth (m/s; Fig. 12).
    #[serde(rename = "tree_speed_max_mps")]
    TreeSpeedMax,
    /// Tree avoidance: repulsions the planner started (§4.2 step 5).
    #[serde(rename = "tree_repulsions")]
    TreeRepulsions,
    /// Tree avoidance: mean time from the companion's write of a lap with points
    /// to the autopilot's reading of its last byte (s; §4.1's ≈ 1.5 s).
    #[serde(rename = "tree_lap_delay_mean_s")]
    TreeLapDelayMean,
    /// Tree avoidance: the largest such delay (s).
    #[serde(rename = "tree_lap_delay_max_s")]
    TreeLapDelayMax,
    /// Tree avoidance: the largest change of the thrust between two control
    /// periods over the mission (N; §6, Fig. 14: "no sudden changes").
    #[serde(rename = "tree_thrust_step_max_n")]
    TreeThrustStepMax,
    /// Tree avoidance: the same of any body torque (N·m).
    #[serde(rename = "tree_torque_step_max_nm")]
    TreeTorqueStepMax,
    /// Tree avoidance: the vehicle's final horizontal distance from the goal,
    /// on the ground truth (m).
    #[serde(rename = "tree_goal_distance_m")]
    TreeGoalDistance,
    /// Tree avoidance: the smallest horizontal distance from the vehicle's centre
    /// to a trunk's surface (a cylinder obstacle) over the mission, on the ground
    /// truth (m; the X550 touches at its 0.4 m radius).
    #[serde(rename = "tree_clearance_min_m")]
    TreeClearanceMin,
}

impl Metric {
    /// The metric's name in the file, e.g. `setpoint_error_max_m`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::SetpointErrorMax => "setpoint_error_max_m",
            Self::SetpointErrorRms => "setpoint_error_rms_m",
            Self::AxisError => "axis_error",
            Self::Contacts => "contacts",
            Self::HardContacts => "hard_contacts",
            Self::ObstacleContacts => "obstacle_contacts",
            Self::VehicleContacts => "vehicle_contacts",
            Self::GroundContacts => "ground_contacts",
            Self::AltitudeMax => "altitude_max_m",
            Self::AltitudeMin => "altitude_min_m",
            Self::OutOfBounds => "out_of_bounds_s",
            Self::OutOfBoundsMax => "out_of_bounds_max_m",
            Self::RejectedCommands => "rejected_commands",
            Self::Restarts => "restarts",
            Self::SimTime => "sim_time_s",
            Self::RealTimeFactor => "real_time_factor",
            Self::MissionWaypointsReached => "mission_waypoints_reached",
            Self::MissionReleaseViolations => "mission_release_violations",
            Self::MissionLandingError => "mission_landing_error_m",
            Self::MissionFinish => "mission_finish_s",
            Self::MissionHoldErrorRms => "mission_hold_error_rms_m",
            Self::MissionStalls => "mission_stalls",
            Self::MissionSkips => "mission_skips",
            Self::FormationGoalError => "formation_goal_error_m",
            Self::FormationDistanceErrorMax => "formation_distance_error_max_m",
            Self::FormationSeparationMin => "formation_separation_min_m",
            Self::FormationModeSwitches => "formation_mode_switches",
            Self::PathDeviationMax => "path_deviation_max_m",
            Self::PathDeviationRms => "path_deviation_rms_m",
            Self::PathFormationError => "path_formation_error",
            Self::Touchdowns => "touchdowns",
            Self::TouchdownOffsetMax => "touchdown_offset_max_m",
            Self::TouchdownSpeedMax => "touchdown_speed_max_mps",
            Self::TouchdownAlphaErrorMax => "touchdown_alpha_error_max_rad",
            Self::PathStepsStarted => "path_steps_started",
            Self::TreeTrackingError => "tree_tracking_error_m",
            Self::TreeTruthError => "tree_truth_error",
            Self::TreeSpeedMax => "tree_speed_max_mps",
            Self::TreeRepulsions => "tree_repulsions",
            Self::TreeLapDelayMean => "tree_lap_delay_mean_s",
            Self::TreeLapDelayMax => "tree_lap_delay_max_s",
            Self::TreeThrustStepMax => "tree_thrust_step_max_n",
            Self::TreeTorqueStepMax => "tree_torque_step_max_nm",
            Self::TreeGoalDistance => "tree_goal_distance_m",
            Self::TreeClearanceMin => "tree_clearance_min_m",
        }
    }

    /// Whether the metric measures the scenario's `[mission]`.
    pub fn is_mission(self) -> bool {
        matches!(
            self,
            Self::MissionWaypointsReached
                | Self::MissionReleaseViolations
                | Self::MissionLandingError
                | Self::MissionFinish
                | Self::MissionStalls
                | Self::MissionSkips
                | Self::MissionHoldErrorRms
        )
    }

    /// Whether the metric measures the scenario's `[formation]`.
    pub fn is_formation(self) -> bool {
        matches!(
            self,
            Self::FormationGoalError
                | Self::FormationDistanceErrorMax
                | Self::FormationSeparationMin
                | Self::FormationModeSwitches
        )
    }

    /// Whether the metric measures the scenario's `[path_following]`.
    pub fn is_path_following(self) -> bool {
        matches!(
            self,
            Self::PathDeviationMax
                | Self::PathDeviationRms
                | Self::PathFormationError
                | Self::Touchdowns
                | Self::TouchdownOffsetMax
                | Self::TouchdownSpeedMax
                | Self::TouchdownAlphaErrorMax
                | Self::PathStepsStarted
        )
    }

    /// Whether the metric measures the scenario's tree-avoidance vehicle.
    pub fn is_tree_avoidance(self) -> bool {
        matches!(
            self,
            Self::TreeTrackingError
                | Self::TreeTruthError
                | Self::TreeSpeedMax
                | Self::TreeRepulsions
                | Self::TreeLapDelayMean
                | Self::TreeLapDelayMax
                | Self::TreeThrustStepMax
                | Self::TreeTorqueStepMax
                | Self::TreeGoalDistance
                | Self::TreeClearanceMin
        )
    }

    /// Whether the metric measures a vehicle against its position-hold setpoint:
    /// it needs a `vehicle` and may have a time window.
    pub fn is_setpoint_error(self) -> bool {
        matches!(
            self,
            Self::SetpointErrorMax | Self::SetpointErrorRms | Self::AxisError
        )
    }

    /// Whether the metric measures one vehicle's altitude.
    pub fn is_altitude(self) -> bool {
        matches!(self, Self::AltitudeMax | Self::AltitudeMin)
    }

    /// Whether the metric needs a `vehicle`.
    pub fn needs_vehicle(self) -> bool {
        self.is_setpoint_error() || self.is_altitude()
    }

    /// Whether the metric is measured on the ground truth over a time window
    /// (`from_s`, `to_s`).
    pub fn has_window(self) -> bool {
        self.needs_vehicle()
            || matches!(
                self,
                Self::OutOfBounds
                    | Self::OutOfBoundsMax
                    | Self::PathDeviationMax
                    | Self::PathDeviationRms
                    | Self::PathFormationError
                    | Self::TreeTrackingError
                    | Self::TreeTruthError
                    | Self::TreeSpeedMax
                    | Self::TreeThrustStepMax
                    | Self::TreeTorqueStepMax
                    | Self::TreeClearanceMin
            )
    }

    /// Whether the metric can be measured for one vehicle.
    pub fn is_per_vehicle(self) -> bool {
        self.has_window()
            || matches!(
                self,
                Self::Contacts
                    | Self::HardContacts
                    | Self::ObstacleContacts
                    | Self::VehicleContacts
                    | Self::GroundContacts
                    | Self::RejectedCommands
                    | Self::FormationDistanceErrorMax
            )
    }
}

/// The lab network (`[network]`): named link profiles (tc-netem semantics, see the
/// `netem` crate) and their assignment to directed links. Only Wi-Fi services are
/// ever affected: a vehicle's link to its own body and the control plane (clock,
/// lockstep, heartbeats) are perfect whatever the file says.
#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Network {
    /// Profiles by name, e.g. `[network.profiles.lab_wifi]`.
    #[serde(default)]
    pub profiles: BTreeMap<String, netem::LinkProfile>,
    /// Profile assignments; where several match a link, the last one applies.
    #[serde(default)]
    pub links: Vec<LinkAssignment>,
}

/// `[[network.links]]`: a profile for every link that matches.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkAssignment {
    /// `"FROM -> TO"` (one direction) or `"A <-> B"` (both). Names are process
    /// names with `*` wildcards; `mocap` is the motion-capture station, the sender
    /// of every `fleetlab/mocap/…` service.
    pub link: String,
    /// Service name pattern (`*` wildcards). Default `*`.
    #[serde(default = "any_service")]
    pub service: String,
    /// Name of a profile of `[network.profiles]`.
    pub profile: String,
}

pub(crate) fn any_service() -> String {
    "*".to_owned()
}

/// `[[faults]]`: one fault at a sim time. Which fields apply depends on `action`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fault {
    /// When the fault begins (s of sim time), in `[0, duration_s)`.
    pub at_s: f64,
    /// What happens.
    pub action: FaultAction,
    /// The process hit by `kill`, `terminate`, `pause`, `crash_loop`, `slow_start`.
    pub process: Option<String>,
    /// The links hit by `partition` and `set_link`, written as in
    /// [`LinkAssignment::link`].
    pub link: Option<String>,
    /// Service name pattern for `partition` and `set_link`. Default `*`.
    #[serde(default = "any_service")]
    pub service: String,
    /// Duration (s of sim time): required by `partition` and `pause`; for
    /// `set_link`, optional (default: to the end of the run).
    pub for_s: Option<f64>,
    /// `partition`: what happens to samples sent while it lasts. Default drop.
    pub mode: Option<netem::OutageMode>,
    /// `set_link`: the profile the links switch to.
    pub profile: Option<String>,
    /// `crash_loop`: how many starts after the kill crash at once. Default 3.
    pub times: Option<u32>,
    /// `slow_start`: how late the process reports ready (s of wall time: readiness
    /// is about the machine, and sim time does not pass before the start).
    pub delay_s: Option<f64>,
}

/// What a [`Fault`] does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultAction {
    /// The links stop carrying samples for `for_s`.
    Partition,
    /// The links switch to another profile.
    SetLink,
    /// SIGKILL: the process dies at once; its restart policy applies.
    Kill,
    /// SIGTERM: the process ends cleanly; its restart policy applies.
    Terminate,
    /// SIGSTOP, and SIGCONT `for_s` later: the process misses that sim time.
    Pause,
    /// SIGKILL, then the next `times` starts crash during start-up.
    CrashLoop,
    /// The first start at or after `at_s` reports ready `delay_s` late
    /// (`at_s = 0`: the run's initial start).
    SlowStart,
}

impl FaultAction {
    /// The action's name in the file, e.g. `crash_loop`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Partition => "partition",
            Self::SetLink => "set_link",
            Self::Kill => "kill",
            Self::Terminate => "terminate",
            Self::Pause => "pause",
            Self::CrashLoop => "crash_loop",
            Self::SlowStart => "slow_start",
        }
    }
}

//! # ipc-schema
//!
//! Every sample type that crosses a process boundary in fleetlab, the services they
//! travel on, and each service's QoS. No control logic lives here: the runtime
//! (`services/runtime`) opens services from these specifications, so every process
//! opens a service identically and iceoryx2's "open fails if the existing service is
//! smaller" rule never bites.
//!
//! The types are safe for any language (fixed-size integers and floats, `bool` and
//! enums as [`Byte`]s, no implicit padding) and each is described field by field
//! ([`wire`]); the C and Python declarations are generated from those descriptions
//! ([`bindings`]).
//!
//! Conventions: SI units; one right-handed world frame, z up, yaw counter-clockwise
//! from +x (REP 103); body frame x forward, y left, z up. Orientations are unit
//! quaternions stored `[w, x, y, z]`. Times are simulated nanoseconds since the start
//! of the run.
//!
//! Field order, sizes and enum discriminants are part of the wire format: change
//! them only together with [`SCHEMA_VERSION`], and regenerate the bindings.

use core::marker::PhantomData;

use iceoryx2::prelude::ZeroCopySend;

pub mod bindings;
pub mod services;
pub mod wire;

pub use services::{Link, Qos, ServiceSpec};
pub use wire::{Byte, ByteCode, WireType};
use wire::{byte_codes, wire};

/// Version of this schema. Every service is created with it as an attribute and every
/// process requires it when opening, so two processes built from different schemas
/// fail with an error naming the service and both versions instead of misreading
/// each other's bytes.
pub const SCHEMA_VERSION: u32 = 3;

/// Longest vehicle or process name that fits a [`FixedName`].
pub const MAX_NAME_LEN: usize = 31;

/// Most returns a [`LaserScan`] holds (0.5° resolution over 360°).
pub const MAX_LASER_RETURNS: usize = 720;

/// Most ultrasonic rangers one [`UltrasonicRanges`] sample reports.
pub const MAX_ULTRASONIC_RANGERS: usize = 4;

/// Largest point cloud a publisher can loan: the MESA SR4000 of quadral-fuzzy-formation
/// has 176 × 144 = 25 344 points; the bound leaves room for denser simulated sensors.
pub const MAX_CLOUD_POINTS: usize = 262_144;

wire! {
/// A process or body name in a fixed, shared-memory-safe buffer (UTF-8, zero padded).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[type_name("fleetlab::FixedName")]
pub struct FixedName {
    len: u8,
    bytes: [u8; MAX_NAME_LEN],
}
}

impl FixedName {
    /// `None` when `name` is longer than [`MAX_NAME_LEN`] bytes.
    pub fn new(name: &str) -> Option<Self> {
        let mut bytes = [0u8; MAX_NAME_LEN];
        bytes
            .get_mut(..name.len())?
            .copy_from_slice(name.as_bytes());
        Some(Self {
            len: name.len() as u8,
            bytes,
        })
    }

    /// The name; a buffer that is not valid UTF-8 (a foreign writer) reads as `"?"`.
    pub fn as_str(&self) -> &str {
        let len = usize::from(self.len).min(MAX_NAME_LEN);
        core::str::from_utf8(&self.bytes[..len]).unwrap_or("?")
    }
}

wire! {
/// The header every sample carries. The fault layer decides a sample's fate from it
/// (source, sequence number) and the sim clock; receivers use it to reject stale and
/// duplicated data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[type_name("fleetlab::Header")]
pub struct Header {
    /// Stable id of the sending process (a hash of its name, see the runtime).
    pub source: u64,
    /// Per (publisher, service) sequence number, starting at 0 for each incarnation.
    pub seq: u64,
    /// How many times the sending process has been started before this one.
    pub incarnation: u32,
    _reserved: u32,
    /// Simulated time at which the sample was produced, in ns.
    pub stamp_ns: u64,
}
}

impl Header {
    /// The header at the front of a sample's bytes (every sample, and a cloud's
    /// user header, starts with its `Header`); `None` if there are too few.
    pub fn of_sample_bytes(bytes: &[u8]) -> Option<Self> {
        let word = |at: usize| -> Option<u64> {
            Some(u64::from_le_bytes(bytes.get(at..at + 8)?.try_into().ok()?))
        };
        Some(Self::new(word(0)?, word(8)?, word(16)? as u32, word(24)?))
    }

    pub fn new(source: u64, seq: u64, incarnation: u32, stamp_ns: u64) -> Self {
        Self {
            source,
            seq,
            incarnation,
            _reserved: 0,
            stamp_ns,
        }
    }
}

wire! {
/// A pose in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::Pose")]
pub struct Pose {
    pub position: [f64; 3],
    /// Unit quaternion `[w, x, y, z]`.
    pub orientation: [f64; 4],
}
}

wire! {
/// A motion-capture (OptiTrack-like) measurement of one rigid body.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::MocapPose")]
pub struct MocapPose {
    pub header: Header,
    pub body: FixedName,
    pub pose: Pose,
    /// `false` when the body was not tracked in this frame (occlusion, dropout): the
    /// pose is then the last one seen and must not be trusted.
    pub valid: Byte<bool>,
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: [u8; 7],
}
}

wire! {
/// The onboard attitude and heading reference (IMU) of a drone: what its flight
/// controller's stabilizer flies on, independent of motion capture.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::AttitudeSample")]
pub struct AttitudeSample {
    pub header: Header,
    /// Unit quaternion `[w, x, y, z]`, body to world.
    pub orientation: [f64; 4],
    /// Body angular velocity (FLU, rad/s).
    pub body_rates: [f64; 3],
    /// The accelerometer: specific force in the body frame (FLU, m/s²), `+g`
    /// upwards at rest.
    pub specific_force: [f64; 3],
}
}

byte_codes! {
/// Where a [`PositionEstimate`] comes from.
pub enum EstimateSource {
    #[default]
    Gps = 0,
    Odometry = 1,
}
}

wire! {
/// A position estimate from GPS or odometry, with its 1-σ accuracy.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::PositionEstimate")]
pub struct PositionEstimate {
    pub header: Header,
    pub position: [f64; 3],
    pub std_dev_m: f64,
    pub source: Byte<EstimateSource>,
    pub valid: Byte<bool>,
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: [u8; 6],
}
}

wire! {
/// A barometric altitude (m above the world's z = 0).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::BarometerSample")]
pub struct BarometerSample {
    pub header: Header,
    pub altitude_m: f64,
}
}

wire! {
/// One point of a depth/ToF cloud, in the sensor frame (x forward, y left, z up).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::Point")]
pub struct Point {
    pub x: f32,
    pub y: f32,
    pub z: f32,
    pub intensity: f32,
}
}

wire! {
/// User header of a point cloud sample; the payload is a `[Point]` slice.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::CloudHeader")]
pub struct CloudHeader {
    pub header: Header,
    /// Pose of the sensor in the world frame when the cloud was taken.
    pub sensor_pose: Pose,
    /// Image layout of an organised cloud (width × height), or `height = 1`.
    pub width: u32,
    pub height: u32,
}
}

wire! {
/// One return of a scanning LiDAR.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::LaserReturn")]
pub struct LaserReturn {
    pub range_m: f32,
    /// Bearing in the sensor frame, counter-clockwise from +x.
    pub angle_rad: f32,
    /// The Sweep's signal strength H_i: 1 (noise) … 254 (most reliable); 0 when
    /// nothing was within range (`range_m` is then meaningless).
    pub health: u8,
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: [u8; 3],
}
}

wire! {
/// A 360° scan (the Sweep v1 of lidar-tree-avoidance-sdnlc: 1°, 5 Hz, 40 m).
#[derive(Debug, Clone, Copy, PartialEq)]
#[type_name("fleetlab::LaserScan")]
pub struct LaserScan {
    pub header: Header,
    pub sensor_pose: Pose,
    /// Number of valid entries at the front of `returns`.
    pub len: u32,
    pub returns: [LaserReturn; MAX_LASER_RETURNS],
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: u32,
}
}

impl Default for LaserScan {
    fn default() -> Self {
        Self {
            header: Header::default(),
            sensor_pose: Pose::default(),
            len: 0,
            returns: [LaserReturn::default(); MAX_LASER_RETURNS],
            _reserved: 0,
        }
    }
}

/// Most bytes one [`SerialChunk`] carries: a full Sweep lap of 6-byte frames
/// (360 points) and its end-of-lap frame.
pub const MAX_SERIAL_CHUNK_BYTES: usize = 6 * (MAX_LASER_RETURNS + 1);

wire! {
/// The bytes of one write to an onboard serial port (e.g. the companion board's
/// frames to the autopilot). The port's link model times the sample by `len`, the
/// bytes that cross the wire, not by the sample's size in shared memory.
#[derive(Debug, Clone, Copy, PartialEq)]
#[type_name("fleetlab::SerialChunk")]
pub struct SerialChunk {
    pub header: Header,
    /// Number of valid bytes at the front of `bytes`.
    pub len: u32,
    pub bytes: [u8; MAX_SERIAL_CHUNK_BYTES],
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: [u8; 6],
}
}

impl Default for SerialChunk {
    fn default() -> Self {
        Self {
            header: Header::default(),
            len: 0,
            bytes: [0; MAX_SERIAL_CHUNK_BYTES],
            _reserved: [0; 6],
        }
    }
}

impl SerialChunk {
    /// The valid bytes (a `len` past the buffer is cut at its end).
    pub fn data(&self) -> &[u8] {
        &self.bytes[..(self.len as usize).min(MAX_SERIAL_CHUNK_BYTES)]
    }
}

wire! {
/// One ultrasonic ranger's reading (HC-SR04: 2–400 cm, ≈15° cone).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::UltrasonicReturn")]
pub struct UltrasonicReturn {
    pub range_m: f32,
    /// `false` when nothing was within range (the echo timed out).
    pub valid: Byte<bool>,
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: [u8; 3],
}
}

wire! {
/// The forward ultrasonic rangers of a ground robot, in mounting order (left first).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::UltrasonicRanges")]
pub struct UltrasonicRanges {
    pub header: Header,
    pub len: u32,
    pub rangers: [UltrasonicReturn; MAX_ULTRASONIC_RANGERS],
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: u32,
}
}

byte_codes! {
/// The frame a [`VelocityCommand`] is expressed in.
pub enum CommandFrame {
    #[default]
    Body = 0,
    World = 1,
}
}

wire! {
/// A velocity command to an onboard velocity autopilot (Bebop) or, with `vy = vz = 0`,
/// to a ground robot (v = vx, ω = yaw_rate).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::VelocityCommand")]
pub struct VelocityCommand {
    pub header: Header,
    pub frame: Byte<CommandFrame>,
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: [u8; 7],
    pub vx: f64,
    pub vy: f64,
    pub vz: f64,
    pub yaw_rate: f64,
}
}

wire! {
/// The normalised input of a velocity autopilot, as the Parrot Bebop 2's takes it
/// (ugv-uav-path-following-landing §II): each component in [−1, 1], where ±1 is the
/// autopilot's configured tilt (5°) forward or left, its vertical speed (1 m/s) up
/// and its yaw rate (100°/s) counter-clockwise.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::AutopilotInput")]
pub struct AutopilotInput {
    pub header: Header,
    pub forward: f64,
    pub left: f64,
    pub up: f64,
    pub yaw: f64,
    /// Hover: the autopilot ignores `forward` and `left` and holds its horizontal
    /// position itself (the ARSDK piloting command's flag = 0).
    pub hover: Byte<bool>,
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: [u8; 7],
}
}

wire! {
/// Total thrust and body torques for a thrust/torque quadrotor (the QDrone's
/// u, τφ, τθ, τψ of uav-ugv-leader-follower eq. 3.2).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::ThrustTorqueCommand")]
pub struct ThrustTorqueCommand {
    pub header: Header,
    pub thrust_n: f64,
    pub roll_torque_nm: f64,
    pub pitch_torque_nm: f64,
    pub yaw_torque_nm: f64,
}
}

byte_codes! {
/// What a [`MissionCommand`] orders.
pub enum MissionCommandKind {
    #[default]
    Hold = 0,
    Takeoff = 1,
    GotoWaypoint = 2,
    Land = 3,
    MissionEnd = 4,
}
}

wire! {
/// A mission server's order to one vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::MissionCommand")]
pub struct MissionCommand {
    pub header: Header,
    pub kind: Byte<MissionCommandKind>,
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: [u8; 3],
    pub waypoint_index: u32,
    /// Target position (takeoff altitude in z, the waypoint, or the landing point).
    pub target: [f64; 3],
    pub target_yaw_rad: f64,
}
}

byte_codes! {
/// Formation mode of quadral-fuzzy-formation §III-D.
pub enum FormationMode {
    #[default]
    Cruiser = 0,
    /// The line formation used in narrow passages.
    Safe = 1,
}
}

wire! {
/// A vehicle's desired place in the formation, sent leader (or mission server) → member.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::FormationReference")]
pub struct FormationReference {
    pub header: Header,
    pub member: FixedName,
    pub mode: Byte<FormationMode>,
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: [u8; 7],
    pub desired_position: [f64; 3],
    pub desired_yaw_rad: f64,
    /// Feed-forward velocity of the reference point, world frame.
    pub desired_velocity: [f64; 3],
    /// The leader's pose when the reference was computed.
    pub leader_pose: Pose,
}
}

byte_codes! {
/// Flight or drive mode reported in [`VehicleStatus`].
pub enum VehicleMode {
    #[default]
    Idle = 0,
    TakingOff = 1,
    Mission = 2,
    Holding = 3,
    Landing = 4,
    Landed = 5,
}
}

byte_codes! {
/// Failsafe state of a vehicle (PX4-like; the state machines live in `control`).
pub enum FailsafeState {
    #[default]
    Nominal = 0,
    /// Link or pose source lost: holding position on the last estimate.
    Hold = 1,
    /// Lost for too long: landing.
    Land = 2,
    /// A ground robot stopped because its command or target is stale.
    Stopped = 3,
}
}

wire! {
/// A vehicle's health and mode, published by its onboard process.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::VehicleStatus")]
pub struct VehicleStatus {
    pub header: Header,
    pub vehicle: FixedName,
    /// State of charge, 0..=1.
    pub battery_fraction: f32,
    pub battery_voltage_v: f32,
    pub mode: Byte<VehicleMode>,
    pub failsafe: Byte<FailsafeState>,
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: [u8; 6],
}
}

wire! {
/// Battery state measured by the world (the truth a vehicle's power monitor reads).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::BatteryState")]
pub struct BatteryState {
    pub header: Header,
    pub fraction: f32,
    pub voltage_v: f32,
}
}

wire! {
/// The world's true state of a vehicle, for metrics and results (never for control).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::TruthState")]
pub struct TruthState {
    pub header: Header,
    pub pose: Pose,
    /// World-frame linear velocity.
    pub velocity: [f64; 3],
    /// Body-frame angular velocity.
    pub angular_velocity: [f64; 3],
    /// Commands the world rejected so far (non-finite or of the wrong kind).
    pub rejected_commands: u64,
}
}

byte_codes! {
/// Whether a contact began or ended.
pub enum ContactPhase {
    #[default]
    Begin = 0,
    End = 1,
}
}

wire! {
/// A contact between two bodies (vehicle–obstacle, vehicle–vehicle, vehicle–ground).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[type_name("fleetlab::ContactEvent")]
pub struct ContactEvent {
    pub header: Header,
    pub phase: Byte<ContactPhase>,
    /// The vehicle involved.
    pub body_a: FixedName,
    /// The other vehicle, the obstacle (`obstacle-N`) or `ground`.
    pub body_b: FixedName,
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: [u8; 7],
    pub position: [f64; 3],
    /// Speed of approach along the contact normal, m/s.
    pub normal_speed_m_s: f64,
}
}

byte_codes! {
/// Clock modes of the world.
pub enum ClockMode {
    /// Tick k+1 only after every participant acknowledged tick k.
    #[default]
    Lockstep = 0,
    /// Ticks paced to the wall clock; nobody waits.
    Realtime = 1,
}
}

wire! {
/// One tick of the world's clock. Sensor samples for the tick are published before it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[type_name("fleetlab::ClockTick")]
pub struct ClockTick {
    pub header: Header,
    pub tick: u64,
    pub sim_time_ns: u64,
    pub tick_period_ns: u64,
    pub mode: Byte<ClockMode>,
    /// The world is stopping: this is the last tick.
    pub final_tick: Byte<bool>,
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: [u8; 6],
}
}

wire! {
/// A participant's acknowledgement that it has finished its work for `tick`
/// (its commands for the tick are already published), or, with `tick` =
/// [`LockstepAck::JOIN`], that its subscribers exist and the run may begin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[type_name("fleetlab::LockstepAck")]
pub struct LockstepAck {
    pub header: Header,
    pub participant: FixedName,
    pub tick: u64,
}
}

impl LockstepAck {
    /// The `tick` of a participant's announcement that it has joined.
    pub const JOIN: u64 = u64::MAX;
}

byte_codes! {
/// What a live fault request (`lab fault`) asks of the supervisor.
pub enum LiveFault {
    #[default]
    Kill = 0,
    Terminate = 1,
    /// SIGSTOP, SIGCONT `for_ns` of sim time later (realtime runs only: in lockstep a
    /// stopped participant stops the clock).
    Pause = 2,
    /// The links carry nothing for `for_ns` (0: until the end).
    Partition = 3,
    /// The links switch to the scenario profile `profile` for `for_ns` (0: to the end).
    SetLink = 4,
}
}

wire! {
/// `lab fault` → the supervisor of a running lab.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[type_name("fleetlab::FaultRequest")]
pub struct FaultRequest {
    pub header: Header,
    pub fault: Byte<LiveFault>,
    /// The process of a process fault.
    pub process: FixedName,
    /// Link ends (process-name patterns, `mocap` for the motion-capture station).
    pub from: FixedName,
    pub to: FixedName,
    /// Both directions (`A <-> B`).
    pub both_ways: Byte<bool>,
    /// Service-name pattern.
    pub service: FixedName,
    pub profile: FixedName,
    /// A partition holds what is sent and releases it when it ends.
    pub hold: Byte<bool>,
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: [u8; 5],
    pub for_ns: u64,
}
}

wire! {
/// Supervisor → `lab fault`: what became of a request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[type_name("fleetlab::FaultReply")]
pub struct FaultReply {
    pub header: Header,
    /// The request's sender and sequence number.
    pub request_source: u64,
    pub request_seq: u64,
    pub accepted: Byte<bool>,
    message_len: u8,
    message: [u8; FaultReply::MESSAGE_LEN],
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: [u8; 6],
}
}

impl Default for FaultReply {
    fn default() -> Self {
        Self {
            header: Header::default(),
            request_source: 0,
            request_seq: 0,
            accepted: Byte::new(false),
            message_len: 0,
            message: [0; Self::MESSAGE_LEN],
            _reserved: [0; 6],
        }
    }
}

impl FaultReply {
    pub const MESSAGE_LEN: usize = 200;

    /// A reply to `request`; `message` is cut at [`Self::MESSAGE_LEN`] bytes (on a
    /// character boundary).
    pub fn new(request: &Header, accepted: bool, message: &str) -> Self {
        let mut end = message.len().min(Self::MESSAGE_LEN);
        while !message.is_char_boundary(end) {
            end -= 1;
        }
        let mut reply = Self {
            request_source: request.source,
            request_seq: request.seq,
            accepted: accepted.into(),
            message_len: end as u8,
            ..Self::default()
        };
        reply.message[..end].copy_from_slice(&message.as_bytes()[..end]);
        reply
    }

    pub fn message(&self) -> &str {
        let len = usize::from(self.message_len).min(Self::MESSAGE_LEN);
        std::str::from_utf8(&self.message[..len]).unwrap_or("?")
    }
}

wire! {
/// Supervisor → every process: a rule added to the lab network while the run goes.
/// It applies to the samples sent during `for_ns` (0: to the end) from the sim time
/// the receiving process learns of it: a live change is not part of the
/// deterministic schedule, but on each link it lasts exactly what it says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[type_name("fleetlab::LinkOverride")]
pub struct LinkOverride {
    pub header: Header,
    pub from: FixedName,
    pub to: FixedName,
    pub service: FixedName,
    /// A scenario profile; empty: the link is down.
    pub profile: FixedName,
    /// For a down link: hold what is sent and release it when the rule ends.
    pub hold: Byte<bool>,
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: [u8; 7],
    pub for_ns: u64,
}
}

byte_codes! {
/// Lifecycle state reported in a [`Heartbeat`].
pub enum ProcessState {
    #[default]
    Starting = 0,
    /// Services are up: the next process may start.
    Ready = 1,
    Stopping = 2,
}
}

wire! {
/// Liveness beat of a lab process, watched by the supervisor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[type_name("fleetlab::Heartbeat")]
pub struct Heartbeat {
    pub header: Header,
    pub process: FixedName,
    pub pid: u32,
    pub state: Byte<ProcessState>,
    /// Zero: makes the padding explicit, so every byte of a sample is defined.
    pub _reserved: [u8; 3],
}
}

/// The bytes of a sample, or of a slice payload, as it lies in shared memory: what
/// a recording keeps ([`WireType::as_bytes`] for one sample of a known type).
pub fn sample_bytes<T: ZeroCopySend + ?Sized>(sample: &T) -> &[u8] {
    // SAFETY: a sample type is a wire type or a slice of one: no padding, integer
    // and float fields only (`wire`), so every byte is initialised.
    unsafe { core::slice::from_raw_parts((sample as *const T).cast::<u8>(), size_of_val(sample)) }
}

/// A sample from its bytes (a recording's); `None` if their length is not the
/// type's. Any bytes make a `T` (coded bytes are checked where they are read,
/// [`wire::first_invalid`]).
pub fn sample_from_bytes<T: WireType>(bytes: &[u8]) -> Option<T> {
    (bytes.len() == size_of::<T>())
        // SAFETY: the length is checked, and a wire type has only integer and float
        // fields, for which every bit pattern is a value.
        .then(|| unsafe { core::ptr::read_unaligned(bytes.as_ptr().cast::<T>()) })
}

/// A sample that carries a [`Header`]; the runtime stamps it on send and reads it on
/// receive.
pub trait Stamped: WireType {
    fn header(&self) -> &Header;
    fn header_mut(&mut self) -> &mut Header;
    /// The bytes the sample occupies on its link, for rate-limited link models.
    fn wire_bytes(&self) -> u64
    where
        Self: Sized,
    {
        size_of::<Self>() as u64
    }
}

macro_rules! stamped {
    ($($t:ty),* $(,)?) => {$(
        impl Stamped for $t {
            fn header(&self) -> &Header { &self.header }
            fn header_mut(&mut self) -> &mut Header { &mut self.header }
        }
    )*};
}

stamped!(
    MocapPose,
    AttitudeSample,
    PositionEstimate,
    BarometerSample,
    CloudHeader,
    LaserScan,
    UltrasonicRanges,
    VelocityCommand,
    AutopilotInput,
    ThrustTorqueCommand,
    MissionCommand,
    FormationReference,
    VehicleStatus,
    BatteryState,
    TruthState,
    ContactEvent,
    ClockTick,
    LockstepAck,
    Heartbeat,
    FaultRequest,
    FaultReply,
    LinkOverride,
);

impl Stamped for SerialChunk {
    fn header(&self) -> &Header {
        &self.header
    }
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
    fn wire_bytes(&self) -> u64 {
        self.data().len() as u64
    }
}

/// Type marker for services whose payload has no user header.
pub type NoHeader = ();

/// Keeps `PhantomData` in the public API of [`ServiceSpec`] documented in one place.
pub(crate) type Marker<P, H> = PhantomData<fn() -> (*const P, H)>;

// Sizes, alignments and a few offsets, pinned: they are the wire format (the
// generated bindings assert every offset).
const _: () = {
    macro_rules! pin {
        ($($t:ty: $size:literal, $align:literal;)*) => {$(
            assert!(size_of::<$t>() == $size && align_of::<$t>() == $align);
        )*};
    }
    pin! {
        FixedName: 32, 1;
        Header: 32, 8;
        Pose: 56, 8;
        MocapPose: 128, 8;
        AttitudeSample: 112, 8;
        PositionEstimate: 72, 8;
        BarometerSample: 40, 8;
        Point: 16, 4;
        CloudHeader: 96, 8;
        LaserReturn: 12, 4;
        LaserScan: 8736, 8;
        SerialChunk: 4368, 8;
        UltrasonicReturn: 8, 4;
        UltrasonicRanges: 72, 8;
        VelocityCommand: 72, 8;
        AutopilotInput: 72, 8;
        ThrustTorqueCommand: 64, 8;
        MissionCommand: 72, 8;
        FormationReference: 184, 8;
        VehicleStatus: 80, 8;
        BatteryState: 40, 8;
        TruthState: 144, 8;
        ContactEvent: 136, 8;
        ClockTick: 64, 8;
        LockstepAck: 72, 8;
        FaultRequest: 208, 8;
        FaultReply: 256, 8;
        LinkOverride: 176, 8;
        Heartbeat: 72, 8;
    }
    use core::mem::offset_of;
    assert!(offset_of!(Header, stamp_ns) == 24);
    assert!(offset_of!(MocapPose, body) == 32);
    assert!(offset_of!(MocapPose, pose) == 64);
    assert!(offset_of!(MocapPose, valid) == 120);
    assert!(offset_of!(ClockTick, mode) == 56);
    assert!(offset_of!(ClockTick, final_tick) == 57);
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_name_round_trips_and_rejects_long_names() {
        assert_eq!(FixedName::new("drone-1").unwrap().as_str(), "drone-1");
        assert_eq!(FixedName::new("").unwrap().as_str(), "");
        assert!(FixedName::new(&"x".repeat(MAX_NAME_LEN)).is_some());
        assert!(FixedName::new(&"x".repeat(MAX_NAME_LEN + 1)).is_none());
    }

    #[test]
    fn wire_descriptions_match_the_layout() {
        assert_eq!(MocapPose::INFO.type_name, "fleetlab::MocapPose");
        assert_eq!(MocapPose::INFO.size, size_of::<MocapPose>());
        let offsets: Vec<(&str, usize)> = MocapPose::INFO
            .fields
            .iter()
            .map(|f| (f.name, f.offset))
            .collect();
        assert_eq!(
            offsets,
            [
                ("header", 0),
                ("body", 32),
                ("pose", 64),
                ("valid", 120),
                ("_reserved", 121)
            ]
        );
        // SAFETY: reading the iceoryx2 type name has no preconditions.
        let iceoryx_name = unsafe { <MocapPose as ZeroCopySend>::type_name() };
        assert_eq!(iceoryx_name, MocapPose::INFO.type_name);
    }

    #[test]
    fn byte_codes_round_trip() {
        for kind in [MissionCommandKind::Hold, MissionCommandKind::MissionEnd] {
            assert_eq!(Byte::new(kind).get(), Some(kind));
        }
        assert_eq!(Byte::<MissionCommandKind>::from_raw(5).get(), None);
        assert_eq!(
            Byte::<MissionCommandKind>::from_raw(5).value(),
            MissionCommandKind::Hold
        );
        assert!(Byte::new(ClockMode::Realtime) == ClockMode::Realtime);
        assert_eq!(MissionCommandKind::CODES.values[2], ("GotoWaypoint", 2));
    }
}

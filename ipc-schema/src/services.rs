//! The lab's services: names, payload types, QoS and link class, defined once.
//!
//! Every publish-subscribe service has a paired event service of the same name on
//! which publishers notify after each send, so receivers wait on a WaitSet instead of
//! polling (iceoryx2 cannot attach subscribers to a WaitSet directly).

use core::marker::PhantomData;

use crate::wire::{TypeInfo, WireType};
use crate::{
    AttitudeSample, AutopilotInput, BarometerSample, BatteryState, ClockTick, CloudHeader,
    ContactEvent, FaultReply, FaultRequest, FormationReference, Heartbeat, LaserScan, LinkOverride,
    LockstepAck, MAX_CLOUD_POINTS, Marker, MissionCommand, MocapPose, NoHeader, Point,
    PositionEstimate, SerialChunk, Stamped, ThrustTorqueCommand, TruthState, UltrasonicRanges,
    VehicleStatus, VelocityCommand,
};
use iceoryx2::prelude::ZeroCopySend;

/// Most processes (participants, vehicles, the supervisor) one run supports.
pub const MAX_PROCESSES: usize = 128;

/// The attribute key under which every service records the
/// [`SCHEMA_VERSION`](crate::SCHEMA_VERSION) it was created with, as a decimal string.
pub const SCHEMA_ATTRIBUTE: &str = "fleetlab.schema_version";

/// Which part of the lab a service's samples cross. The fault layer applies link
/// models to [`Link::Wifi`] services only.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Link {
    /// A vehicle's onboard bus (its computer ↔ its own body in the world): never faulted.
    Onboard,
    /// The lab's Wi-Fi (mocap → vehicles, mission server ↔ vehicles, leader → workers).
    Wifi,
    /// Clock, lockstep, heartbeats, ground truth and supervisor control: never faulted.
    ControlPlane,
    /// A serial line between two boards of one vehicle (companion → autopilot):
    /// timed by the port the scenario declares on the vehicle, never faulted.
    Serial,
}

/// QoS of a publish-subscribe service. Creators and openers use the same numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Qos {
    /// Samples a late subscriber receives on connect.
    pub history_size: usize,
    /// Samples buffered per subscriber before the oldest is overwritten.
    pub subscriber_max_buffer_size: usize,
    pub subscriber_max_borrowed_samples: usize,
    pub publisher_max_loaned_samples: usize,
    pub max_publishers: usize,
    pub max_subscribers: usize,
    /// Largest slice a publisher may loan (slice payloads only).
    pub max_slice_len: Option<usize>,
}

impl Qos {
    /// Nodes that may hold the service open at once.
    pub fn max_nodes(&self) -> usize {
        self.max_publishers + self.max_subscribers
    }
}

/// A service: its name, payload and user-header types, QoS and link class.
pub struct ServiceSpec<Payload: ?Sized, UserHeader = NoHeader> {
    pub name: String,
    pub qos: Qos,
    pub link: Link,
    _types: Marker<Payload, UserHeader>,
}

impl<P: ?Sized, H> Clone for ServiceSpec<P, H> {
    fn clone(&self) -> Self {
        Self {
            name: self.name.clone(),
            qos: self.qos,
            link: self.link,
            _types: PhantomData,
        }
    }
}

impl<P: ?Sized, H> core::fmt::Debug for ServiceSpec<P, H> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("ServiceSpec")
            .field("name", &self.name)
            .field("qos", &self.qos)
            .field("link", &self.link)
            .finish()
    }
}

fn spec<P: ?Sized, H>(name: String, link: Link, qos: Qos) -> ServiceSpec<P, H> {
    ServiceSpec {
        name,
        qos,
        link,
        _types: PhantomData,
    }
}

/// A stream of state samples where only the latest matters, read by many.
const STATE_STREAM: Qos = Qos {
    history_size: 1,
    subscriber_max_buffer_size: 8,
    subscriber_max_borrowed_samples: 2,
    publisher_max_loaned_samples: 2,
    // A second slot lets a respawned publisher start while its dead predecessor's
    // slot awaits cleanup.
    max_publishers: 2,
    max_subscribers: MAX_PROCESSES,
    max_slice_len: None,
};

/// A vehicle's onboard bus: one producer, the vehicle process and an observer.
const ONBOARD: Qos = Qos {
    max_subscribers: 4,
    ..STATE_STREAM
};

/// Many producers, one or two consumers that must see every sample of a tick.
const FAN_IN: Qos = Qos {
    history_size: 0,
    subscriber_max_buffer_size: 2 * MAX_PROCESSES,
    subscriber_max_borrowed_samples: 2,
    publisher_max_loaned_samples: 2,
    max_publishers: MAX_PROCESSES,
    max_subscribers: 4,
    max_slice_len: None,
};

/// The world's clock. History 1: a process that (re)connects gets the current tick.
pub fn clock() -> ServiceSpec<ClockTick> {
    spec("fleetlab/clock".into(), Link::ControlPlane, STATE_STREAM)
}

/// Lockstep acknowledgements, participants → world.
pub fn lockstep_ack() -> ServiceSpec<LockstepAck> {
    spec("fleetlab/lockstep/ack".into(), Link::ControlPlane, FAN_IN)
}

/// Live fault requests, `lab fault` → supervisor.
pub fn fault_requests() -> ServiceSpec<FaultRequest> {
    spec("fleetlab/control/faults".into(), Link::ControlPlane, FAN_IN)
}

/// What became of each live fault request, supervisor → `lab fault`.
pub fn fault_replies() -> ServiceSpec<FaultReply> {
    spec(
        "fleetlab/control/faults/replies".into(),
        Link::ControlPlane,
        FAN_IN,
    )
}

/// Link rules added while the run goes, supervisor → every process. History: a
/// process that (re)starts gets the recent ones.
pub fn link_overrides() -> ServiceSpec<LinkOverride> {
    spec(
        "fleetlab/control/network".into(),
        Link::ControlPlane,
        Qos {
            history_size: 16,
            subscriber_max_buffer_size: 16,
            ..STATE_STREAM
        },
    )
}

/// Liveness beats, every process → supervisor.
pub fn heartbeat() -> ServiceSpec<Heartbeat> {
    spec("fleetlab/heartbeat".into(), Link::ControlPlane, FAN_IN)
}

/// Contacts detected by the world (collisions are measured, never hidden).
pub fn contacts() -> ServiceSpec<ContactEvent> {
    spec(
        "fleetlab/world/contacts".into(),
        Link::ControlPlane,
        Qos {
            history_size: 0,
            subscriber_max_buffer_size: 64,
            ..ONBOARD
        },
    )
}

/// Ground-truth state of a vehicle, for metrics and results only.
pub fn truth(vehicle: &str) -> ServiceSpec<TruthState> {
    spec(
        format!("fleetlab/world/truth/{vehicle}"),
        Link::ControlPlane,
        ONBOARD,
    )
}

/// Motion-capture pose of a body, broadcast over the lab's Wi-Fi.
pub fn mocap(body: &str) -> ServiceSpec<MocapPose> {
    spec(format!("fleetlab/mocap/{body}"), Link::Wifi, STATE_STREAM)
}

/// GPS-like position estimate of a vehicle.
pub fn position_estimate(vehicle: &str) -> ServiceSpec<PositionEstimate> {
    spec(
        format!("fleetlab/vehicle/{vehicle}/position"),
        Link::Onboard,
        ONBOARD,
    )
}

/// Attitude of a drone from its onboard IMU, every tick.
pub fn attitude(vehicle: &str) -> ServiceSpec<AttitudeSample> {
    spec(
        format!("fleetlab/vehicle/{vehicle}/attitude"),
        Link::Onboard,
        ONBOARD,
    )
}

/// Depth/ToF point cloud of a vehicle's 3D sensor: a `[Point]` slice.
pub fn depth_cloud(vehicle: &str) -> ServiceSpec<[Point], CloudHeader> {
    spec(
        format!("fleetlab/vehicle/{vehicle}/depth_cloud"),
        Link::Onboard,
        // Clouds are large: keep the preallocated sample count small.
        Qos {
            subscriber_max_buffer_size: 2,
            subscriber_max_borrowed_samples: 1,
            publisher_max_loaned_samples: 1,
            max_subscribers: 2,
            max_slice_len: Some(MAX_CLOUD_POINTS),
            ..ONBOARD
        },
    )
}

/// A vehicle's depth cloud streamed over the Wi-Fi to the ground (offboard mapping,
/// visualisation): the cloud link that the lab network can delay, limit and drop.
pub fn cloud_downlink(vehicle: &str) -> ServiceSpec<[Point], CloudHeader> {
    spec(
        format!("fleetlab/downlink/{vehicle}/depth_cloud"),
        Link::Wifi,
        // A receiver may hold clouds the link delays: a few borrowed, a few buffered.
        Qos {
            subscriber_max_buffer_size: 4,
            subscriber_max_borrowed_samples: 8,
            publisher_max_loaned_samples: 1,
            max_subscribers: 2,
            max_slice_len: Some(MAX_CLOUD_POINTS),
            ..STATE_STREAM
        },
    )
}

/// Barometric altitude of a vehicle.
pub fn barometer(vehicle: &str) -> ServiceSpec<BarometerSample> {
    spec(
        format!("fleetlab/vehicle/{vehicle}/barometer"),
        Link::Onboard,
        ONBOARD,
    )
}

/// 360° LiDAR scan of a vehicle.
pub fn laser_scan(vehicle: &str) -> ServiceSpec<LaserScan> {
    spec(
        format!("fleetlab/vehicle/{vehicle}/scan"),
        Link::Onboard,
        ONBOARD,
    )
}

/// The serial port `port` of a vehicle: its companion board's writes, read by
/// its autopilot.
pub fn serial(vehicle: &str, port: &str) -> ServiceSpec<SerialChunk> {
    spec(
        format!("fleetlab/vehicle/{vehicle}/serial/{port}"),
        Link::Serial,
        ONBOARD,
    )
}

/// Forward ultrasonic rangers of a vehicle.
pub fn ultrasonic(vehicle: &str) -> ServiceSpec<UltrasonicRanges> {
    spec(
        format!("fleetlab/vehicle/{vehicle}/ultrasonic"),
        Link::Onboard,
        ONBOARD,
    )
}

/// Battery state of a vehicle.
pub fn battery(vehicle: &str) -> ServiceSpec<BatteryState> {
    spec(
        format!("fleetlab/vehicle/{vehicle}/battery"),
        Link::Onboard,
        ONBOARD,
    )
}

/// Thrust/torque command, vehicle process → its body in the world.
pub fn thrust_torque_command(vehicle: &str) -> ServiceSpec<ThrustTorqueCommand> {
    spec(
        format!("fleetlab/vehicle/{vehicle}/cmd/thrust_torque"),
        Link::Onboard,
        ONBOARD,
    )
}

/// Velocity command, vehicle process → its autopilot or drive in the world.
pub fn velocity_command(vehicle: &str) -> ServiceSpec<VelocityCommand> {
    spec(
        format!("fleetlab/vehicle/{vehicle}/cmd/velocity"),
        Link::Onboard,
        ONBOARD,
    )
}

/// Normalised autopilot input, vehicle process → its autopilot in the world.
pub fn autopilot_input(vehicle: &str) -> ServiceSpec<AutopilotInput> {
    spec(
        format!("fleetlab/vehicle/{vehicle}/cmd/autopilot"),
        Link::Onboard,
        ONBOARD,
    )
}

/// A ground robot's velocity reference from the ground station (its control
/// point's, body frame: `vx` forward, `vy` left), over Wi-Fi.
pub fn station_reference(vehicle: &str) -> ServiceSpec<VelocityCommand> {
    spec(
        format!("fleetlab/station/{vehicle}/reference"),
        Link::Wifi,
        STATE_STREAM,
    )
}

/// A drone's normalised autopilot input from the ground station, over Wi-Fi.
pub fn station_input(vehicle: &str) -> ServiceSpec<AutopilotInput> {
    spec(
        format!("fleetlab/station/{vehicle}/input"),
        Link::Wifi,
        STATE_STREAM,
    )
}

/// Mission orders, mission server → vehicle, over Wi-Fi.
pub fn mission_command(vehicle: &str) -> ServiceSpec<MissionCommand> {
    spec(
        format!("fleetlab/mission/{vehicle}"),
        Link::Wifi,
        Qos {
            history_size: 1,
            max_subscribers: 8,
            ..STATE_STREAM
        },
    )
}

/// Formation reference, leader → member, over Wi-Fi.
pub fn formation_reference(member: &str) -> ServiceSpec<FormationReference> {
    spec(
        format!("fleetlab/formation/{member}"),
        Link::Wifi,
        Qos {
            max_subscribers: 8,
            ..STATE_STREAM
        },
    )
}

/// Vehicle status, vehicle → mission server and supervisor, over Wi-Fi.
pub fn vehicle_status(vehicle: &str) -> ServiceSpec<VehicleStatus> {
    spec(
        format!("fleetlab/status/{vehicle}"),
        Link::Wifi,
        Qos {
            max_subscribers: 8,
            ..STATE_STREAM
        },
    )
}

/// A service payload's element type; `slice` for a `[T]` payload.
pub trait Payload {
    const INFO: &'static TypeInfo;
    const SLICE: bool;
}

impl<T: WireType> Payload for T {
    const INFO: &'static TypeInfo = &<T as WireType>::INFO;
    const SLICE: bool = false;
}

impl<T: WireType> Payload for [T] {
    const INFO: &'static TypeInfo = &<T as WireType>::INFO;
    const SLICE: bool = true;
}

/// A service's user header: none ([`NoHeader`]) or a wire type.
pub trait UserHeader {
    const INFO: Option<&'static TypeInfo>;
}

impl UserHeader for NoHeader {
    const INFO: Option<&'static TypeInfo> = None;
}

impl UserHeader for CloudHeader {
    const INFO: Option<&'static TypeInfo> = Some(&<CloudHeader as WireType>::INFO);
}

/// A service as a client in another language must open it: its name pattern
/// (`{vehicle}`, `{body}`, … stand for names), types, QoS and link.
#[derive(Debug, Clone)]
pub struct ServiceInfo {
    /// The function of this module that specifies it.
    pub function: &'static str,
    pub pattern: String,
    pub payload: &'static TypeInfo,
    /// The payload is a slice of `payload`.
    pub slice: bool,
    pub user_header: Option<&'static TypeInfo>,
    pub qos: Qos,
    pub link: Link,
}

fn describe<P: Payload + ?Sized, H: UserHeader>(
    function: &'static str,
    spec: ServiceSpec<P, H>,
) -> ServiceInfo {
    ServiceInfo {
        function,
        pattern: spec.name,
        payload: P::INFO,
        slice: P::SLICE,
        user_header: H::INFO,
        qos: spec.qos,
        link: spec.link,
    }
}

/// Every service of this module, from its specification (for the bindings and a
/// run's `run.json`).
pub fn catalog() -> Vec<ServiceInfo> {
    let (v, body, member) = ("{vehicle}", "{body}", "{member}");
    vec![
        describe("clock", clock()),
        describe("lockstep_ack", lockstep_ack()),
        describe("fault_requests", fault_requests()),
        describe("fault_replies", fault_replies()),
        describe("link_overrides", link_overrides()),
        describe("heartbeat", heartbeat()),
        describe("contacts", contacts()),
        describe("truth", truth(v)),
        describe("mocap", mocap(body)),
        describe("position_estimate", position_estimate(v)),
        describe("attitude", attitude(v)),
        describe("depth_cloud", depth_cloud(v)),
        describe("cloud_downlink", cloud_downlink(v)),
        describe("barometer", barometer(v)),
        describe("laser_scan", laser_scan(v)),
        describe("serial", serial(v, "{port}")),
        describe("ultrasonic", ultrasonic(v)),
        describe("battery", battery(v)),
        describe("thrust_torque_command", thrust_torque_command(v)),
        describe("velocity_command", velocity_command(v)),
        describe("autopilot_input", autopilot_input(v)),
        describe("station_reference", station_reference(v)),
        describe("station_input", station_input(v)),
        describe("mission_command", mission_command(v)),
        describe("formation_reference", formation_reference(member)),
        describe("vehicle_status", vehicle_status(v)),
    ]
}

/// A service of a run named by what it is: the inverse of the constructors above,
/// so that a tool that lists a run's services (the recorder, a replay) knows each
/// one's specification, payload type and the vehicle, body or port it belongs to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ServiceId {
    Clock,
    LockstepAck,
    FaultRequests,
    FaultReplies,
    LinkOverrides,
    Heartbeat,
    Contacts,
    Truth(String),
    Mocap(String),
    PositionEstimate(String),
    Attitude(String),
    DepthCloud(String),
    CloudDownlink(String),
    Barometer(String),
    LaserScan(String),
    Serial { vehicle: String, port: String },
    Ultrasonic(String),
    Battery(String),
    ThrustTorqueCommand(String),
    VelocityCommand(String),
    AutopilotInput(String),
    StationReference(String),
    StationInput(String),
    MissionCommand(String),
    FormationReference(String),
    VehicleStatus(String),
}

impl ServiceId {
    /// The service's name, as its constructor gives it.
    pub fn name(&self) -> String {
        match self {
            Self::Clock => clock().name,
            Self::LockstepAck => lockstep_ack().name,
            Self::FaultRequests => fault_requests().name,
            Self::FaultReplies => fault_replies().name,
            Self::LinkOverrides => link_overrides().name,
            Self::Heartbeat => heartbeat().name,
            Self::Contacts => contacts().name,
            Self::Truth(v) => truth(v).name,
            Self::Mocap(body) => mocap(body).name,
            Self::PositionEstimate(v) => position_estimate(v).name,
            Self::Attitude(v) => attitude(v).name,
            Self::DepthCloud(v) => depth_cloud(v).name,
            Self::CloudDownlink(v) => cloud_downlink(v).name,
            Self::Barometer(v) => barometer(v).name,
            Self::LaserScan(v) => laser_scan(v).name,
            Self::Serial { vehicle, port } => serial(vehicle, port).name,
            Self::Ultrasonic(v) => ultrasonic(v).name,
            Self::Battery(v) => battery(v).name,
            Self::ThrustTorqueCommand(v) => thrust_torque_command(v).name,
            Self::VelocityCommand(v) => velocity_command(v).name,
            Self::AutopilotInput(v) => autopilot_input(v).name,
            Self::StationReference(v) => station_reference(v).name,
            Self::StationInput(v) => station_input(v).name,
            Self::MissionCommand(v) => mission_command(v).name,
            Self::FormationReference(member) => formation_reference(member).name,
            Self::VehicleStatus(v) => vehicle_status(v).name,
        }
    }

    /// The service a name belongs to, if it is one of the lab's. Vehicle, body and
    /// port names never contain `/`.
    pub fn parse(name: &str) -> Option<Self> {
        let rest = name.strip_prefix("fleetlab/")?;
        let parts: Vec<&str> = rest.split('/').collect();
        let one = |s: &str| (!s.is_empty()).then(|| s.to_owned());
        Some(match parts.as_slice() {
            ["clock"] => Self::Clock,
            ["lockstep", "ack"] => Self::LockstepAck,
            ["control", "faults"] => Self::FaultRequests,
            ["control", "faults", "replies"] => Self::FaultReplies,
            ["control", "network"] => Self::LinkOverrides,
            ["heartbeat"] => Self::Heartbeat,
            ["world", "contacts"] => Self::Contacts,
            ["world", "truth", v] => Self::Truth(one(v)?),
            ["mocap", body] => Self::Mocap(one(body)?),
            ["vehicle", v, "position"] => Self::PositionEstimate(one(v)?),
            ["vehicle", v, "attitude"] => Self::Attitude(one(v)?),
            ["vehicle", v, "depth_cloud"] => Self::DepthCloud(one(v)?),
            ["downlink", v, "depth_cloud"] => Self::CloudDownlink(one(v)?),
            ["vehicle", v, "barometer"] => Self::Barometer(one(v)?),
            ["vehicle", v, "scan"] => Self::LaserScan(one(v)?),
            ["vehicle", v, "serial", port] => Self::Serial {
                vehicle: one(v)?,
                port: one(port)?,
            },
            ["vehicle", v, "ultrasonic"] => Self::Ultrasonic(one(v)?),
            ["vehicle", v, "battery"] => Self::Battery(one(v)?),
            ["vehicle", v, "cmd", "thrust_torque"] => Self::ThrustTorqueCommand(one(v)?),
            ["vehicle", v, "cmd", "velocity"] => Self::VelocityCommand(one(v)?),
            ["vehicle", v, "cmd", "autopilot"] => Self::AutopilotInput(one(v)?),
            ["station", v, "reference"] => Self::StationReference(one(v)?),
            ["station", v, "input"] => Self::StationInput(one(v)?),
            ["mission", v] => Self::MissionCommand(one(v)?),
            ["formation", member] => Self::FormationReference(one(member)?),
            ["status", v] => Self::VehicleStatus(one(v)?),
            _ => return None,
        })
    }

    /// The supervisor's own traffic and the wall-paced beats: kept out of a
    /// recording unless asked for by name (a heartbeat's count depends on the
    /// machine's speed, not on the run).
    pub fn is_lab_control(&self) -> bool {
        matches!(
            self,
            Self::LockstepAck
                | Self::FaultRequests
                | Self::FaultReplies
                | Self::LinkOverrides
                | Self::Heartbeat
        )
    }
}

/// A fixed-size sample type of the lab's services.
pub trait SampleType: core::fmt::Debug + Copy + ZeroCopySend + Stamped + Send + 'static {}

impl<T: core::fmt::Debug + Copy + ZeroCopySend + Stamped + Send + 'static> SampleType for T {}

/// Something done to a service whatever its payload type, given its typed
/// specification ([`ServiceId::visit`]): how a tool opens ports on services it
/// knows only by name.
pub trait ServiceVisitor {
    type Output;
    fn samples<P: SampleType>(self, spec: ServiceSpec<P>) -> Self::Output;
    fn clouds(self, spec: ServiceSpec<[Point], CloudHeader>) -> Self::Output;
}

impl ServiceId {
    /// Calls `visitor` with this service's typed specification.
    pub fn visit<V: ServiceVisitor>(&self, visitor: V) -> V::Output {
        match self {
            Self::Clock => visitor.samples(clock()),
            Self::LockstepAck => visitor.samples(lockstep_ack()),
            Self::FaultRequests => visitor.samples(fault_requests()),
            Self::FaultReplies => visitor.samples(fault_replies()),
            Self::LinkOverrides => visitor.samples(link_overrides()),
            Self::Heartbeat => visitor.samples(heartbeat()),
            Self::Contacts => visitor.samples(contacts()),
            Self::Truth(v) => visitor.samples(truth(v)),
            Self::Mocap(body) => visitor.samples(mocap(body)),
            Self::PositionEstimate(v) => visitor.samples(position_estimate(v)),
            Self::Attitude(v) => visitor.samples(attitude(v)),
            Self::DepthCloud(v) => visitor.clouds(depth_cloud(v)),
            Self::CloudDownlink(v) => visitor.clouds(cloud_downlink(v)),
            Self::Barometer(v) => visitor.samples(barometer(v)),
            Self::LaserScan(v) => visitor.samples(laser_scan(v)),
            Self::Serial { vehicle, port } => visitor.samples(serial(vehicle, port)),
            Self::Ultrasonic(v) => visitor.samples(ultrasonic(v)),
            Self::Battery(v) => visitor.samples(battery(v)),
            Self::ThrustTorqueCommand(v) => visitor.samples(thrust_torque_command(v)),
            Self::VelocityCommand(v) => visitor.samples(velocity_command(v)),
            Self::AutopilotInput(v) => visitor.samples(autopilot_input(v)),
            Self::StationReference(v) => visitor.samples(station_reference(v)),
            Self::StationInput(v) => visitor.samples(station_input(v)),
            Self::MissionCommand(v) => visitor.samples(mission_command(v)),
            Self::FormationReference(member) => visitor.samples(formation_reference(member)),
            Self::VehicleStatus(v) => visitor.samples(vehicle_status(v)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::ServiceId;

    #[test]
    fn every_service_name_parses_back_to_its_service() {
        let v = || "qdrone-1".to_owned();
        let all = [
            ServiceId::Clock,
            ServiceId::LockstepAck,
            ServiceId::FaultRequests,
            ServiceId::FaultReplies,
            ServiceId::LinkOverrides,
            ServiceId::Heartbeat,
            ServiceId::Contacts,
            ServiceId::Truth(v()),
            ServiceId::Mocap(v()),
            ServiceId::PositionEstimate(v()),
            ServiceId::Attitude(v()),
            ServiceId::DepthCloud(v()),
            ServiceId::CloudDownlink(v()),
            ServiceId::Barometer(v()),
            ServiceId::LaserScan(v()),
            ServiceId::Serial {
                vehicle: v(),
                port: "lidar".into(),
            },
            ServiceId::Ultrasonic(v()),
            ServiceId::Battery(v()),
            ServiceId::ThrustTorqueCommand(v()),
            ServiceId::VelocityCommand(v()),
            ServiceId::AutopilotInput(v()),
            ServiceId::StationReference(v()),
            ServiceId::StationInput(v()),
            ServiceId::MissionCommand(v()),
            ServiceId::FormationReference(v()),
            ServiceId::VehicleStatus(v()),
        ];
        for id in all {
            assert_eq!(ServiceId::parse(&id.name()), Some(id.clone()), "{id:?}");
        }
    }

    #[test]
    fn names_outside_the_lab_parse_to_nothing() {
        for name in [
            "clock",
            "fleetlab/mocap",
            "fleetlab/mocap/",
            "fleetlab/vehicle/a/unknown",
            "other/mocap/a",
        ] {
            assert_eq!(ServiceId::parse(name), None, "{name}");
        }
    }
}

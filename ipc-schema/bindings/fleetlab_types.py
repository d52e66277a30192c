"""fleetlab wire types for the `iceoryx2` package (ctypes payloads).

Generated from ipc-schema's wire types: do not edit; regenerate with
`cargo run -p ipc-schema --example gen-bindings`.
"""

import ctypes
import enum

SCHEMA_VERSION = 3
SCHEMA_ATTRIBUTE = "fleetlab.schema_version"
MAX_CLOUD_POINTS = 262144


class ClockMode(enum.IntEnum):
    """A uint8 field's values (any other byte is rejected)."""

    LOCKSTEP = 0
    REALTIME = 1


class LiveFault(enum.IntEnum):
    """A uint8 field's values (any other byte is rejected)."""

    KILL = 0
    TERMINATE = 1
    PAUSE = 2
    PARTITION = 3
    SET_LINK = 4


class ProcessState(enum.IntEnum):
    """A uint8 field's values (any other byte is rejected)."""

    STARTING = 0
    READY = 1
    STOPPING = 2


class ContactPhase(enum.IntEnum):
    """A uint8 field's values (any other byte is rejected)."""

    BEGIN = 0
    END = 1


class EstimateSource(enum.IntEnum):
    """A uint8 field's values (any other byte is rejected)."""

    GPS = 0
    ODOMETRY = 1


class CommandFrame(enum.IntEnum):
    """A uint8 field's values (any other byte is rejected)."""

    BODY = 0
    WORLD = 1


class MissionCommandKind(enum.IntEnum):
    """A uint8 field's values (any other byte is rejected)."""

    HOLD = 0
    TAKEOFF = 1
    GOTO_WAYPOINT = 2
    LAND = 3
    MISSION_END = 4


class FormationMode(enum.IntEnum):
    """A uint8 field's values (any other byte is rejected)."""

    CRUISER = 0
    SAFE = 1


class VehicleMode(enum.IntEnum):
    """A uint8 field's values (any other byte is rejected)."""

    IDLE = 0
    TAKING_OFF = 1
    MISSION = 2
    HOLDING = 3
    LANDING = 4
    LANDED = 5


class FailsafeState(enum.IntEnum):
    """A uint8 field's values (any other byte is rejected)."""

    NOMINAL = 0
    HOLD = 1
    LAND = 2
    STOPPED = 3


class Header(ctypes.Structure):
    _fields_ = [
        ("source", ctypes.c_uint64),
        ("seq", ctypes.c_uint64),
        ("incarnation", ctypes.c_uint32),
        ("_reserved", ctypes.c_uint32),
        ("stamp_ns", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::Header"


class ClockTick(ctypes.Structure):
    """uint8 fields: mode: ClockMode, final_tick: bool."""

    _fields_ = [
        ("header", Header),
        ("tick", ctypes.c_uint64),
        ("sim_time_ns", ctypes.c_uint64),
        ("tick_period_ns", ctypes.c_uint64),
        ("mode", ctypes.c_uint8),
        ("final_tick", ctypes.c_uint8),
        ("_reserved", ctypes.c_uint8 * 6),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::ClockTick"


class FixedName(ctypes.Structure):
    _fields_ = [
        ("len", ctypes.c_uint8),
        ("bytes", ctypes.c_uint8 * 31),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::FixedName"


class LockstepAck(ctypes.Structure):
    _fields_ = [
        ("header", Header),
        ("participant", FixedName),
        ("tick", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::LockstepAck"


class FaultRequest(ctypes.Structure):
    """uint8 fields: fault: LiveFault, both_ways: bool, hold: bool."""

    _fields_ = [
        ("header", Header),
        ("fault", ctypes.c_uint8),
        ("process", FixedName),
        ("from", FixedName),
        ("to", FixedName),
        ("both_ways", ctypes.c_uint8),
        ("service", FixedName),
        ("profile", FixedName),
        ("hold", ctypes.c_uint8),
        ("_reserved", ctypes.c_uint8 * 5),
        ("for_ns", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::FaultRequest"


class FaultReply(ctypes.Structure):
    """uint8 fields: accepted: bool."""

    _fields_ = [
        ("header", Header),
        ("request_source", ctypes.c_uint64),
        ("request_seq", ctypes.c_uint64),
        ("accepted", ctypes.c_uint8),
        ("message_len", ctypes.c_uint8),
        ("message", ctypes.c_uint8 * 200),
        ("_reserved", ctypes.c_uint8 * 6),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::FaultReply"


class LinkOverride(ctypes.Structure):
    """uint8 fields: hold: bool."""

    _fields_ = [
        ("header", Header),
        ("from", FixedName),
        ("to", FixedName),
        ("service", FixedName),
        ("profile", FixedName),
        ("hold", ctypes.c_uint8),
        ("_reserved", ctypes.c_uint8 * 7),
        ("for_ns", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::LinkOverride"


class Heartbeat(ctypes.Structure):
    """uint8 fields: state: ProcessState."""

    _fields_ = [
        ("header", Header),
        ("process", FixedName),
        ("pid", ctypes.c_uint32),
        ("state", ctypes.c_uint8),
        ("_reserved", ctypes.c_uint8 * 3),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::Heartbeat"


class ContactEvent(ctypes.Structure):
    """uint8 fields: phase: ContactPhase."""

    _fields_ = [
        ("header", Header),
        ("phase", ctypes.c_uint8),
        ("body_a", FixedName),
        ("body_b", FixedName),
        ("_reserved", ctypes.c_uint8 * 7),
        ("position", ctypes.c_double * 3),
        ("normal_speed_m_s", ctypes.c_double),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::ContactEvent"


class Pose(ctypes.Structure):
    _fields_ = [
        ("position", ctypes.c_double * 3),
        ("orientation", ctypes.c_double * 4),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::Pose"


class TruthState(ctypes.Structure):
    _fields_ = [
        ("header", Header),
        ("pose", Pose),
        ("velocity", ctypes.c_double * 3),
        ("angular_velocity", ctypes.c_double * 3),
        ("rejected_commands", ctypes.c_uint64),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::TruthState"


class MocapPose(ctypes.Structure):
    """uint8 fields: valid: bool."""

    _fields_ = [
        ("header", Header),
        ("body", FixedName),
        ("pose", Pose),
        ("valid", ctypes.c_uint8),
        ("_reserved", ctypes.c_uint8 * 7),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::MocapPose"


class PositionEstimate(ctypes.Structure):
    """uint8 fields: source: EstimateSource, valid: bool."""

    _fields_ = [
        ("header", Header),
        ("position", ctypes.c_double * 3),
        ("std_dev_m", ctypes.c_double),
        ("source", ctypes.c_uint8),
        ("valid", ctypes.c_uint8),
        ("_reserved", ctypes.c_uint8 * 6),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::PositionEstimate"


class AttitudeSample(ctypes.Structure):
    _fields_ = [
        ("header", Header),
        ("orientation", ctypes.c_double * 4),
        ("body_rates", ctypes.c_double * 3),
        ("specific_force", ctypes.c_double * 3),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::AttitudeSample"


class CloudHeader(ctypes.Structure):
    _fields_ = [
        ("header", Header),
        ("sensor_pose", Pose),
        ("width", ctypes.c_uint32),
        ("height", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::CloudHeader"


class Point(ctypes.Structure):
    _fields_ = [
        ("x", ctypes.c_float),
        ("y", ctypes.c_float),
        ("z", ctypes.c_float),
        ("intensity", ctypes.c_float),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::Point"


class BarometerSample(ctypes.Structure):
    _fields_ = [
        ("header", Header),
        ("altitude_m", ctypes.c_double),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::BarometerSample"


class LaserReturn(ctypes.Structure):
    _fields_ = [
        ("range_m", ctypes.c_float),
        ("angle_rad", ctypes.c_float),
        ("health", ctypes.c_uint8),
        ("_reserved", ctypes.c_uint8 * 3),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::LaserReturn"


class LaserScan(ctypes.Structure):
    _fields_ = [
        ("header", Header),
        ("sensor_pose", Pose),
        ("len", ctypes.c_uint32),
        ("returns", LaserReturn * 720),
        ("_reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::LaserScan"


class SerialChunk(ctypes.Structure):
    _fields_ = [
        ("header", Header),
        ("len", ctypes.c_uint32),
        ("bytes", ctypes.c_uint8 * 4326),
        ("_reserved", ctypes.c_uint8 * 6),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::SerialChunk"


class UltrasonicReturn(ctypes.Structure):
    """uint8 fields: valid: bool."""

    _fields_ = [
        ("range_m", ctypes.c_float),
        ("valid", ctypes.c_uint8),
        ("_reserved", ctypes.c_uint8 * 3),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::UltrasonicReturn"


class UltrasonicRanges(ctypes.Structure):
    _fields_ = [
        ("header", Header),
        ("len", ctypes.c_uint32),
        ("rangers", UltrasonicReturn * 4),
        ("_reserved", ctypes.c_uint32),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::UltrasonicRanges"


class BatteryState(ctypes.Structure):
    _fields_ = [
        ("header", Header),
        ("fraction", ctypes.c_float),
        ("voltage_v", ctypes.c_float),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::BatteryState"


class ThrustTorqueCommand(ctypes.Structure):
    _fields_ = [
        ("header", Header),
        ("thrust_n", ctypes.c_double),
        ("roll_torque_nm", ctypes.c_double),
        ("pitch_torque_nm", ctypes.c_double),
        ("yaw_torque_nm", ctypes.c_double),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::ThrustTorqueCommand"


class VelocityCommand(ctypes.Structure):
    """uint8 fields: frame: CommandFrame."""

    _fields_ = [
        ("header", Header),
        ("frame", ctypes.c_uint8),
        ("_reserved", ctypes.c_uint8 * 7),
        ("vx", ctypes.c_double),
        ("vy", ctypes.c_double),
        ("vz", ctypes.c_double),
        ("yaw_rate", ctypes.c_double),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::VelocityCommand"


class AutopilotInput(ctypes.Structure):
    """uint8 fields: hover: bool."""

    _fields_ = [
        ("header", Header),
        ("forward", ctypes.c_double),
        ("left", ctypes.c_double),
        ("up", ctypes.c_double),
        ("yaw", ctypes.c_double),
        ("hover", ctypes.c_uint8),
        ("_reserved", ctypes.c_uint8 * 7),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::AutopilotInput"


class MissionCommand(ctypes.Structure):
    """uint8 fields: kind: MissionCommandKind."""

    _fields_ = [
        ("header", Header),
        ("kind", ctypes.c_uint8),
        ("_reserved", ctypes.c_uint8 * 3),
        ("waypoint_index", ctypes.c_uint32),
        ("target", ctypes.c_double * 3),
        ("target_yaw_rad", ctypes.c_double),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::MissionCommand"


class FormationReference(ctypes.Structure):
    """uint8 fields: mode: FormationMode."""

    _fields_ = [
        ("header", Header),
        ("member", FixedName),
        ("mode", ctypes.c_uint8),
        ("_reserved", ctypes.c_uint8 * 7),
        ("desired_position", ctypes.c_double * 3),
        ("desired_yaw_rad", ctypes.c_double),
        ("desired_velocity", ctypes.c_double * 3),
        ("leader_pose", Pose),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::FormationReference"


class VehicleStatus(ctypes.Structure):
    """uint8 fields: mode: VehicleMode, failsafe: FailsafeState."""

    _fields_ = [
        ("header", Header),
        ("vehicle", FixedName),
        ("battery_fraction", ctypes.c_float),
        ("battery_voltage_v", ctypes.c_float),
        ("mode", ctypes.c_uint8),
        ("failsafe", ctypes.c_uint8),
        ("_reserved", ctypes.c_uint8 * 6),
    ]

    @staticmethod
    def type_name() -> str:
        """The iceoryx2 type name."""
        return "fleetlab::VehicleStatus"


# Size, alignment and field offsets of each type, as Rust lays them out.
_LAYOUT = {
    Header: (32, 8, {"source": 0, "seq": 8, "incarnation": 16, "_reserved": 20, "stamp_ns": 24}),
    ClockTick: (64, 8, {"header": 0, "tick": 32, "sim_time_ns": 40, "tick_period_ns": 48, "mode": 56, "final_tick": 57, "_reserved": 58}),
    FixedName: (32, 1, {"len": 0, "bytes": 1}),
    LockstepAck: (72, 8, {"header": 0, "participant": 32, "tick": 64}),
    FaultRequest: (208, 8, {"header": 0, "fault": 32, "process": 33, "from": 65, "to": 97, "both_ways": 129, "service": 130, "profile": 162, "hold": 194, "_reserved": 195, "for_ns": 200}),
    FaultReply: (256, 8, {"header": 0, "request_source": 32, "request_seq": 40, "accepted": 48, "message_len": 49, "message": 50, "_reserved": 250}),
    LinkOverride: (176, 8, {"header": 0, "from": 32, "to": 64, "service": 96, "profile": 128, "hold": 160, "_reserved": 161, "for_ns": 168}),
    Heartbeat: (72, 8, {"header": 0, "process": 32, "pid": 64, "state": 68, "_reserved": 69}),
    ContactEvent: (136, 8, {"header": 0, "phase": 32, "body_a": 33, "body_b": 65, "_reserved": 97, "position": 104, "normal_speed_m_s": 128}),
    Pose: (56, 8, {"position": 0, "orientation": 24}),
    TruthState: (144, 8, {"header": 0, "pose": 32, "velocity": 88, "angular_velocity": 112, "rejected_commands": 136}),
    MocapPose: (128, 8, {"header": 0, "body": 32, "pose": 64, "valid": 120, "_reserved": 121}),
    PositionEstimate: (72, 8, {"header": 0, "position": 32, "std_dev_m": 56, "source": 64, "valid": 65, "_reserved": 66}),
    AttitudeSample: (112, 8, {"header": 0, "orientation": 32, "body_rates": 64, "specific_force": 88}),
    CloudHeader: (96, 8, {"header": 0, "sensor_pose": 32, "width": 88, "height": 92}),
    Point: (16, 4, {"x": 0, "y": 4, "z": 8, "intensity": 12}),
    BarometerSample: (40, 8, {"header": 0, "altitude_m": 32}),
    LaserReturn: (12, 4, {"range_m": 0, "angle_rad": 4, "health": 8, "_reserved": 9}),
    LaserScan: (8736, 8, {"header": 0, "sensor_pose": 32, "len": 88, "returns": 92, "_reserved": 8732}),
    SerialChunk: (4368, 8, {"header": 0, "len": 32, "bytes": 36, "_reserved": 4362}),
    UltrasonicReturn: (8, 4, {"range_m": 0, "valid": 4, "_reserved": 5}),
    UltrasonicRanges: (72, 8, {"header": 0, "len": 32, "rangers": 36, "_reserved": 68}),
    BatteryState: (40, 8, {"header": 0, "fraction": 32, "voltage_v": 36}),
    ThrustTorqueCommand: (64, 8, {"header": 0, "thrust_n": 32, "roll_torque_nm": 40, "pitch_torque_nm": 48, "yaw_torque_nm": 56}),
    VelocityCommand: (72, 8, {"header": 0, "frame": 32, "_reserved": 33, "vx": 40, "vy": 48, "vz": 56, "yaw_rate": 64}),
    AutopilotInput: (72, 8, {"header": 0, "forward": 32, "left": 40, "up": 48, "yaw": 56, "hover": 64, "_reserved": 65}),
    MissionCommand: (72, 8, {"header": 0, "kind": 32, "_reserved": 33, "waypoint_index": 36, "target": 40, "target_yaw_rad": 64}),
    FormationReference: (184, 8, {"header": 0, "member": 32, "mode": 64, "_reserved": 65, "desired_position": 72, "desired_yaw_rad": 96, "desired_velocity": 104, "leader_pose": 128}),
    VehicleStatus: (80, 8, {"header": 0, "vehicle": 32, "battery_fraction": 64, "battery_voltage_v": 68, "mode": 72, "failsafe": 73, "_reserved": 74}),
}
for _type, (_size, _align, _offsets) in _LAYOUT.items():
    assert (ctypes.sizeof(_type), ctypes.alignment(_type)) == (_size, _align), _type
    for _name, _offset in _offsets.items():
        assert getattr(_type, _name).offset == _offset, (_type, _name)

# Service name patterns (inside the run's iceoryx2 namespace: `lab env`): payload,
# user header, whether the payload is a slice, and the QoS the service is created with.
SERVICES = {
    "clock": {"pattern": "fleetlab/clock", "payload": ClockTick, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 128, "max_nodes": 130},
    "lockstep_ack": {"pattern": "fleetlab/lockstep/ack", "payload": LockstepAck, "user_header": None, "slice": False, "history_size": 0, "subscriber_max_buffer_size": 256, "max_publishers": 128, "max_subscribers": 4, "max_nodes": 132},
    "fault_requests": {"pattern": "fleetlab/control/faults", "payload": FaultRequest, "user_header": None, "slice": False, "history_size": 0, "subscriber_max_buffer_size": 256, "max_publishers": 128, "max_subscribers": 4, "max_nodes": 132},
    "fault_replies": {"pattern": "fleetlab/control/faults/replies", "payload": FaultReply, "user_header": None, "slice": False, "history_size": 0, "subscriber_max_buffer_size": 256, "max_publishers": 128, "max_subscribers": 4, "max_nodes": 132},
    "link_overrides": {"pattern": "fleetlab/control/network", "payload": LinkOverride, "user_header": None, "slice": False, "history_size": 16, "subscriber_max_buffer_size": 16, "max_publishers": 2, "max_subscribers": 128, "max_nodes": 130},
    "heartbeat": {"pattern": "fleetlab/heartbeat", "payload": Heartbeat, "user_header": None, "slice": False, "history_size": 0, "subscriber_max_buffer_size": 256, "max_publishers": 128, "max_subscribers": 4, "max_nodes": 132},
    "contacts": {"pattern": "fleetlab/world/contacts", "payload": ContactEvent, "user_header": None, "slice": False, "history_size": 0, "subscriber_max_buffer_size": 64, "max_publishers": 2, "max_subscribers": 4, "max_nodes": 6},
    "truth": {"pattern": "fleetlab/world/truth/{vehicle}", "payload": TruthState, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 4, "max_nodes": 6},
    "mocap": {"pattern": "fleetlab/mocap/{body}", "payload": MocapPose, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 128, "max_nodes": 130},
    "position_estimate": {"pattern": "fleetlab/vehicle/{vehicle}/position", "payload": PositionEstimate, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 4, "max_nodes": 6},
    "attitude": {"pattern": "fleetlab/vehicle/{vehicle}/attitude", "payload": AttitudeSample, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 4, "max_nodes": 6},
    "depth_cloud": {"pattern": "fleetlab/vehicle/{vehicle}/depth_cloud", "payload": Point, "user_header": CloudHeader, "slice": True, "history_size": 1, "subscriber_max_buffer_size": 2, "max_publishers": 2, "max_subscribers": 2, "max_nodes": 4},
    "cloud_downlink": {"pattern": "fleetlab/downlink/{vehicle}/depth_cloud", "payload": Point, "user_header": CloudHeader, "slice": True, "history_size": 1, "subscriber_max_buffer_size": 4, "max_publishers": 2, "max_subscribers": 2, "max_nodes": 4},
    "barometer": {"pattern": "fleetlab/vehicle/{vehicle}/barometer", "payload": BarometerSample, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 4, "max_nodes": 6},
    "laser_scan": {"pattern": "fleetlab/vehicle/{vehicle}/scan", "payload": LaserScan, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 4, "max_nodes": 6},
    "serial": {"pattern": "fleetlab/vehicle/{vehicle}/serial/{port}", "payload": SerialChunk, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 4, "max_nodes": 6},
    "ultrasonic": {"pattern": "fleetlab/vehicle/{vehicle}/ultrasonic", "payload": UltrasonicRanges, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 4, "max_nodes": 6},
    "battery": {"pattern": "fleetlab/vehicle/{vehicle}/battery", "payload": BatteryState, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 4, "max_nodes": 6},
    "thrust_torque_command": {"pattern": "fleetlab/vehicle/{vehicle}/cmd/thrust_torque", "payload": ThrustTorqueCommand, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 4, "max_nodes": 6},
    "velocity_command": {"pattern": "fleetlab/vehicle/{vehicle}/cmd/velocity", "payload": VelocityCommand, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 4, "max_nodes": 6},
    "autopilot_input": {"pattern": "fleetlab/vehicle/{vehicle}/cmd/autopilot", "payload": AutopilotInput, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 4, "max_nodes": 6},
    "station_reference": {"pattern": "fleetlab/station/{vehicle}/reference", "payload": VelocityCommand, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 128, "max_nodes": 130},
    "station_input": {"pattern": "fleetlab/station/{vehicle}/input", "payload": AutopilotInput, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 128, "max_nodes": 130},
    "mission_command": {"pattern": "fleetlab/mission/{vehicle}", "payload": MissionCommand, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 8, "max_nodes": 10},
    "formation_reference": {"pattern": "fleetlab/formation/{member}", "payload": FormationReference, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 8, "max_nodes": 10},
    "vehicle_status": {"pattern": "fleetlab/status/{vehicle}", "payload": VehicleStatus, "user_header": None, "slice": False, "history_size": 1, "subscriber_max_buffer_size": 8, "max_publishers": 2, "max_subscribers": 8, "max_nodes": 10},
}

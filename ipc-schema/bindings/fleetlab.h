/* fleetlab wire types. Generated from ipc-schema's wire types: do not edit; regenerate with
 * `cargo run -p ipc-schema --example gen-bindings`. */
#ifndef FLEETLAB_H
#define FLEETLAB_H

#include <stddef.h>
#include <stdint.h>

#define FLEETLAB_SCHEMA_VERSION 3
/* Every service carries this attribute, the schema version in decimal. */
#define FLEETLAB_SCHEMA_ATTRIBUTE "fleetlab.schema_version"
#define FLEETLAB_MAX_CLOUD_POINTS 262144

/* ClockMode: a uint8_t holding one of these (any other byte is rejected). */
#define FLEETLAB_CLOCK_MODE_LOCKSTEP 0
#define FLEETLAB_CLOCK_MODE_REALTIME 1

/* bool: a uint8_t holding one of these (any other byte is rejected). */
#define FLEETLAB_BOOL_FALSE 0
#define FLEETLAB_BOOL_TRUE 1

/* LiveFault: a uint8_t holding one of these (any other byte is rejected). */
#define FLEETLAB_LIVE_FAULT_KILL 0
#define FLEETLAB_LIVE_FAULT_TERMINATE 1
#define FLEETLAB_LIVE_FAULT_PAUSE 2
#define FLEETLAB_LIVE_FAULT_PARTITION 3
#define FLEETLAB_LIVE_FAULT_SET_LINK 4

/* ProcessState: a uint8_t holding one of these (any other byte is rejected). */
#define FLEETLAB_PROCESS_STATE_STARTING 0
#define FLEETLAB_PROCESS_STATE_READY 1
#define FLEETLAB_PROCESS_STATE_STOPPING 2

/* ContactPhase: a uint8_t holding one of these (any other byte is rejected). */
#define FLEETLAB_CONTACT_PHASE_BEGIN 0
#define FLEETLAB_CONTACT_PHASE_END 1

/* EstimateSource: a uint8_t holding one of these (any other byte is rejected). */
#define FLEETLAB_ESTIMATE_SOURCE_GPS 0
#define FLEETLAB_ESTIMATE_SOURCE_ODOMETRY 1

/* CommandFrame: a uint8_t holding one of these (any other byte is rejected). */
#define FLEETLAB_COMMAND_FRAME_BODY 0
#define FLEETLAB_COMMAND_FRAME_WORLD 1

/* MissionCommandKind: a uint8_t holding one of these (any other byte is rejected). */
#define FLEETLAB_MISSION_COMMAND_KIND_HOLD 0
#define FLEETLAB_MISSION_COMMAND_KIND_TAKEOFF 1
#define FLEETLAB_MISSION_COMMAND_KIND_GOTO_WAYPOINT 2
#define FLEETLAB_MISSION_COMMAND_KIND_LAND 3
#define FLEETLAB_MISSION_COMMAND_KIND_MISSION_END 4

/* FormationMode: a uint8_t holding one of these (any other byte is rejected). */
#define FLEETLAB_FORMATION_MODE_CRUISER 0
#define FLEETLAB_FORMATION_MODE_SAFE 1

/* VehicleMode: a uint8_t holding one of these (any other byte is rejected). */
#define FLEETLAB_VEHICLE_MODE_IDLE 0
#define FLEETLAB_VEHICLE_MODE_TAKING_OFF 1
#define FLEETLAB_VEHICLE_MODE_MISSION 2
#define FLEETLAB_VEHICLE_MODE_HOLDING 3
#define FLEETLAB_VEHICLE_MODE_LANDING 4
#define FLEETLAB_VEHICLE_MODE_LANDED 5

/* FailsafeState: a uint8_t holding one of these (any other byte is rejected). */
#define FLEETLAB_FAILSAFE_STATE_NOMINAL 0
#define FLEETLAB_FAILSAFE_STATE_HOLD 1
#define FLEETLAB_FAILSAFE_STATE_LAND 2
#define FLEETLAB_FAILSAFE_STATE_STOPPED 3

#define FLEETLAB_HEADER_TYPE_NAME "fleetlab::Header"
typedef struct fleetlab_Header {
    uint64_t source;
    uint64_t seq;
    uint32_t incarnation;
    uint32_t _reserved;
    uint64_t stamp_ns;
} fleetlab_Header;
_Static_assert(sizeof(fleetlab_Header) == 32, "size of fleetlab_Header");
_Static_assert(_Alignof(fleetlab_Header) == 8, "alignment of fleetlab_Header");
_Static_assert(offsetof(fleetlab_Header, source) == 0, "offset of fleetlab_Header.source");
_Static_assert(offsetof(fleetlab_Header, seq) == 8, "offset of fleetlab_Header.seq");
_Static_assert(offsetof(fleetlab_Header, incarnation) == 16, "offset of fleetlab_Header.incarnation");
_Static_assert(offsetof(fleetlab_Header, _reserved) == 20, "offset of fleetlab_Header._reserved");
_Static_assert(offsetof(fleetlab_Header, stamp_ns) == 24, "offset of fleetlab_Header.stamp_ns");

#define FLEETLAB_CLOCK_TICK_TYPE_NAME "fleetlab::ClockTick"
typedef struct fleetlab_ClockTick {
    fleetlab_Header header;
    uint64_t tick;
    uint64_t sim_time_ns;
    uint64_t tick_period_ns;
    uint8_t mode; /* ClockMode: FLEETLAB_CLOCK_MODE_* */
    uint8_t final_tick; /* bool: FLEETLAB_BOOL_* */
    uint8_t _reserved[6];
} fleetlab_ClockTick;
_Static_assert(sizeof(fleetlab_ClockTick) == 64, "size of fleetlab_ClockTick");
_Static_assert(_Alignof(fleetlab_ClockTick) == 8, "alignment of fleetlab_ClockTick");
_Static_assert(offsetof(fleetlab_ClockTick, header) == 0, "offset of fleetlab_ClockTick.header");
_Static_assert(offsetof(fleetlab_ClockTick, tick) == 32, "offset of fleetlab_ClockTick.tick");
_Static_assert(offsetof(fleetlab_ClockTick, sim_time_ns) == 40, "offset of fleetlab_ClockTick.sim_time_ns");
_Static_assert(offsetof(fleetlab_ClockTick, tick_period_ns) == 48, "offset of fleetlab_ClockTick.tick_period_ns");
_Static_assert(offsetof(fleetlab_ClockTick, mode) == 56, "offset of fleetlab_ClockTick.mode");
_Static_assert(offsetof(fleetlab_ClockTick, final_tick) == 57, "offset of fleetlab_ClockTick.final_tick");
_Static_assert(offsetof(fleetlab_ClockTick, _reserved) == 58, "offset of fleetlab_ClockTick._reserved");

#define FLEETLAB_FIXED_NAME_TYPE_NAME "fleetlab::FixedName"
typedef struct fleetlab_FixedName {
    uint8_t len;
    uint8_t bytes[31];
} fleetlab_FixedName;
_Static_assert(sizeof(fleetlab_FixedName) == 32, "size of fleetlab_FixedName");
_Static_assert(_Alignof(fleetlab_FixedName) == 1, "alignment of fleetlab_FixedName");
_Static_assert(offsetof(fleetlab_FixedName, len) == 0, "offset of fleetlab_FixedName.len");
_Static_assert(offsetof(fleetlab_FixedName, bytes) == 1, "offset of fleetlab_FixedName.bytes");

#define FLEETLAB_LOCKSTEP_ACK_TYPE_NAME "fleetlab::LockstepAck"
typedef struct fleetlab_LockstepAck {
    fleetlab_Header header;
    fleetlab_FixedName participant;
    uint64_t tick;
} fleetlab_LockstepAck;
_Static_assert(sizeof(fleetlab_LockstepAck) == 72, "size of fleetlab_LockstepAck");
_Static_assert(_Alignof(fleetlab_LockstepAck) == 8, "alignment of fleetlab_LockstepAck");
_Static_assert(offsetof(fleetlab_LockstepAck, header) == 0, "offset of fleetlab_LockstepAck.header");
_Static_assert(offsetof(fleetlab_LockstepAck, participant) == 32, "offset of fleetlab_LockstepAck.participant");
_Static_assert(offsetof(fleetlab_LockstepAck, tick) == 64, "offset of fleetlab_LockstepAck.tick");

#define FLEETLAB_FAULT_REQUEST_TYPE_NAME "fleetlab::FaultRequest"
typedef struct fleetlab_FaultRequest {
    fleetlab_Header header;
    uint8_t fault; /* LiveFault: FLEETLAB_LIVE_FAULT_* */
    fleetlab_FixedName process;
    fleetlab_FixedName from;
    fleetlab_FixedName to;
    uint8_t both_ways; /* bool: FLEETLAB_BOOL_* */
    fleetlab_FixedName service;
    fleetlab_FixedName profile;
    uint8_t hold; /* bool: FLEETLAB_BOOL_* */
    uint8_t _reserved[5];
    uint64_t for_ns;
} fleetlab_FaultRequest;
_Static_assert(sizeof(fleetlab_FaultRequest) == 208, "size of fleetlab_FaultRequest");
_Static_assert(_Alignof(fleetlab_FaultRequest) == 8, "alignment of fleetlab_FaultRequest");
_Static_assert(offsetof(fleetlab_FaultRequest, header) == 0, "offset of fleetlab_FaultRequest.header");
_Static_assert(offsetof(fleetlab_FaultRequest, fault) == 32, "offset of fleetlab_FaultRequest.fault");
_Static_assert(offsetof(fleetlab_FaultRequest, process) == 33, "offset of fleetlab_FaultRequest.process");
_Static_assert(offsetof(fleetlab_FaultRequest, from) == 65, "offset of fleetlab_FaultRequest.from");
_Static_assert(offsetof(fleetlab_FaultRequest, to) == 97, "offset of fleetlab_FaultRequest.to");
_Static_assert(offsetof(fleetlab_FaultRequest, both_ways) == 129, "offset of fleetlab_FaultRequest.both_ways");
_Static_assert(offsetof(fleetlab_FaultRequest, service) == 130, "offset of fleetlab_FaultRequest.service");
_Static_assert(offsetof(fleetlab_FaultRequest, profile) == 162, "offset of fleetlab_FaultRequest.profile");
_Static_assert(offsetof(fleetlab_FaultRequest, hold) == 194, "offset of fleetlab_FaultRequest.hold");
_Static_assert(offsetof(fleetlab_FaultRequest, _reserved) == 195, "offset of fleetlab_FaultRequest._reserved");
_Static_assert(offsetof(fleetlab_FaultRequest, for_ns) == 200, "offset of fleetlab_FaultRequest.for_ns");

#define FLEETLAB_FAULT_REPLY_TYPE_NAME "fleetlab::FaultReply"
typedef struct fleetlab_FaultReply {
    fleetlab_Header header;
    uint64_t request_source;
    uint64_t request_seq;
    uint8_t accepted; /* bool: FLEETLAB_BOOL_* */
    uint8_t message_len;
    uint8_t message[200];
    uint8_t _reserved[6];
} fleetlab_FaultReply;
_Static_assert(sizeof(fleetlab_FaultReply) == 256, "size of fleetlab_FaultReply");
_Static_assert(_Alignof(fleetlab_FaultReply) == 8, "alignment of fleetlab_FaultReply");
_Static_assert(offsetof(fleetlab_FaultReply, header) == 0, "offset of fleetlab_FaultReply.header");
_Static_assert(offsetof(fleetlab_FaultReply, request_source) == 32, "offset of fleetlab_FaultReply.request_source");
_Static_assert(offsetof(fleetlab_FaultReply, request_seq) == 40, "offset of fleetlab_FaultReply.request_seq");
_Static_assert(offsetof(fleetlab_FaultReply, accepted) == 48, "offset of fleetlab_FaultReply.accepted");
_Static_assert(offsetof(fleetlab_FaultReply, message_len) == 49, "offset of fleetlab_FaultReply.message_len");
_Static_assert(offsetof(fleetlab_FaultReply, message) == 50, "offset of fleetlab_FaultReply.message");
_Static_assert(offsetof(fleetlab_FaultReply, _reserved) == 250, "offset of fleetlab_FaultReply._reserved");

#define FLEETLAB_LINK_OVERRIDE_TYPE_NAME "fleetlab::LinkOverride"
typedef struct fleetlab_LinkOverride {
    fleetlab_Header header;
    fleetlab_FixedName from;
    fleetlab_FixedName to;
    fleetlab_FixedName service;
    fleetlab_FixedName profile;
    uint8_t hold; /* bool: FLEETLAB_BOOL_* */
    uint8_t _reserved[7];
    uint64_t for_ns;
} fleetlab_LinkOverride;
_Static_assert(sizeof(fleetlab_LinkOverride) == 176, "size of fleetlab_LinkOverride");
_Static_assert(_Alignof(fleetlab_LinkOverride) == 8, "alignment of fleetlab_LinkOverride");
_Static_assert(offsetof(fleetlab_LinkOverride, header) == 0, "offset of fleetlab_LinkOverride.header");
_Static_assert(offsetof(fleetlab_LinkOverride, from) == 32, "offset of fleetlab_LinkOverride.from");
_Static_assert(offsetof(fleetlab_LinkOverride, to) == 64, "offset of fleetlab_LinkOverride.to");
_Static_assert(offsetof(fleetlab_LinkOverride, service) == 96, "offset of fleetlab_LinkOverride.service");
_Static_assert(offsetof(fleetlab_LinkOverride, profile) == 128, "offset of fleetlab_LinkOverride.profile");
_Static_assert(offsetof(fleetlab_LinkOverride, hold) == 160, "offset of fleetlab_LinkOverride.hold");
_Static_assert(offsetof(fleetlab_LinkOverride, _reserved) == 161, "offset of fleetlab_LinkOverride._reserved");
_Static_assert(offsetof(fleetlab_LinkOverride, for_ns) == 168, "offset of fleetlab_LinkOverride.for_ns");

#define FLEETLAB_HEARTBEAT_TYPE_NAME "fleetlab::Heartbeat"
typedef struct fleetlab_Heartbeat {
    fleetlab_Header header;
    fleetlab_FixedName process;
    uint32_t pid;
    uint8_t state; /* ProcessState: FLEETLAB_PROCESS_STATE_* */
    uint8_t _reserved[3];
} fleetlab_Heartbeat;
_Static_assert(sizeof(fleetlab_Heartbeat) == 72, "size of fleetlab_Heartbeat");
_Static_assert(_Alignof(fleetlab_Heartbeat) == 8, "alignment of fleetlab_Heartbeat");
_Static_assert(offsetof(fleetlab_Heartbeat, header) == 0, "offset of fleetlab_Heartbeat.header");
_Static_assert(offsetof(fleetlab_Heartbeat, process) == 32, "offset of fleetlab_Heartbeat.process");
_Static_assert(offsetof(fleetlab_Heartbeat, pid) == 64, "offset of fleetlab_Heartbeat.pid");
_Static_assert(offsetof(fleetlab_Heartbeat, state) == 68, "offset of fleetlab_Heartbeat.state");
_Static_assert(offsetof(fleetlab_Heartbeat, _reserved) == 69, "offset of fleetlab_Heartbeat._reserved");

#define FLEETLAB_CONTACT_EVENT_TYPE_NAME "fleetlab::ContactEvent"
typedef struct fleetlab_ContactEvent {
    fleetlab_Header header;
    uint8_t phase; /* ContactPhase: FLEETLAB_CONTACT_PHASE_* */
    fleetlab_FixedName body_a;
    fleetlab_FixedName body_b;
    uint8_t _reserved[7];
    double position[3];
    double normal_speed_m_s;
} fleetlab_ContactEvent;
_Static_assert(sizeof(fleetlab_ContactEvent) == 136, "size of fleetlab_ContactEvent");
_Static_assert(_Alignof(fleetlab_ContactEvent) == 8, "alignment of fleetlab_ContactEvent");
_Static_assert(offsetof(fleetlab_ContactEvent, header) == 0, "offset of fleetlab_ContactEvent.header");
_Static_assert(offsetof(fleetlab_ContactEvent, phase) == 32, "offset of fleetlab_ContactEvent.phase");
_Static_assert(offsetof(fleetlab_ContactEvent, body_a) == 33, "offset of fleetlab_ContactEvent.body_a");
_Static_assert(offsetof(fleetlab_ContactEvent, body_b) == 65, "offset of fleetlab_ContactEvent.body_b");
_Static_assert(offsetof(fleetlab_ContactEvent, _reserved) == 97, "offset of fleetlab_ContactEvent._reserved");
_Static_assert(offsetof(fleetlab_ContactEvent, position) == 104, "offset of fleetlab_ContactEvent.position");
_Static_assert(offsetof(fleetlab_ContactEvent, normal_speed_m_s) == 128, "offset of fleetlab_ContactEvent.normal_speed_m_s");

#define FLEETLAB_POSE_TYPE_NAME "fleetlab::Pose"
typedef struct fleetlab_Pose {
    double position[3];
    double orientation[4];
} fleetlab_Pose;
_Static_assert(sizeof(fleetlab_Pose) == 56, "size of fleetlab_Pose");
_Static_assert(_Alignof(fleetlab_Pose) == 8, "alignment of fleetlab_Pose");
_Static_assert(offsetof(fleetlab_Pose, position) == 0, "offset of fleetlab_Pose.position");
_Static_assert(offsetof(fleetlab_Pose, orientation) == 24, "offset of fleetlab_Pose.orientation");

#define FLEETLAB_TRUTH_STATE_TYPE_NAME "fleetlab::TruthState"
typedef struct fleetlab_TruthState {
    fleetlab_Header header;
    fleetlab_Pose pose;
    double velocity[3];
    double angular_velocity[3];
    uint64_t rejected_commands;
} fleetlab_TruthState;
_Static_assert(sizeof(fleetlab_TruthState) == 144, "size of fleetlab_TruthState");
_Static_assert(_Alignof(fleetlab_TruthState) == 8, "alignment of fleetlab_TruthState");
_Static_assert(offsetof(fleetlab_TruthState, header) == 0, "offset of fleetlab_TruthState.header");
_Static_assert(offsetof(fleetlab_TruthState, pose) == 32, "offset of fleetlab_TruthState.pose");
_Static_assert(offsetof(fleetlab_TruthState, velocity) == 88, "offset of fleetlab_TruthState.velocity");
_Static_assert(offsetof(fleetlab_TruthState, angular_velocity) == 112, "offset of fleetlab_TruthState.angular_velocity");
_Static_assert(offsetof(fleetlab_TruthState, rejected_commands) == 136, "offset of fleetlab_TruthState.rejected_commands");

#define FLEETLAB_MOCAP_POSE_TYPE_NAME "fleetlab::MocapPose"
typedef struct fleetlab_MocapPose {
    fleetlab_Header header;
    fleetlab_FixedName body;
    fleetlab_Pose pose;
    uint8_t valid; /* bool: FLEETLAB_BOOL_* */
    uint8_t _reserved[7];
} fleetlab_MocapPose;
_Static_assert(sizeof(fleetlab_MocapPose) == 128, "size of fleetlab_MocapPose");
_Static_assert(_Alignof(fleetlab_MocapPose) == 8, "alignment of fleetlab_MocapPose");
_Static_assert(offsetof(fleetlab_MocapPose, header) == 0, "offset of fleetlab_MocapPose.header");
_Static_assert(offsetof(fleetlab_MocapPose, body) == 32, "offset of fleetlab_MocapPose.body");
_Static_assert(offsetof(fleetlab_MocapPose, pose) == 64, "offset of fleetlab_MocapPose.pose");
_Static_assert(offsetof(fleetlab_MocapPose, valid) == 120, "offset of fleetlab_MocapPose.valid");
_Static_assert(offsetof(fleetlab_MocapPose, _reserved) == 121, "offset of fleetlab_MocapPose._reserved");

#define FLEETLAB_POSITION_ESTIMATE_TYPE_NAME "fleetlab::PositionEstimate"
typedef struct fleetlab_PositionEstimate {
    fleetlab_Header header;
    double position[3];
    double std_dev_m;
    uint8_t source; /* EstimateSource: FLEETLAB_ESTIMATE_SOURCE_* */
    uint8_t valid; /* bool: FLEETLAB_BOOL_* */
    uint8_t _reserved[6];
} fleetlab_PositionEstimate;
_Static_assert(sizeof(fleetlab_PositionEstimate) == 72, "size of fleetlab_PositionEstimate");
_Static_assert(_Alignof(fleetlab_PositionEstimate) == 8, "alignment of fleetlab_PositionEstimate");
_Static_assert(offsetof(fleetlab_PositionEstimate, header) == 0, "offset of fleetlab_PositionEstimate.header");
_Static_assert(offsetof(fleetlab_PositionEstimate, position) == 32, "offset of fleetlab_PositionEstimate.position");
_Static_assert(offsetof(fleetlab_PositionEstimate, std_dev_m) == 56, "offset of fleetlab_PositionEstimate.std_dev_m");
_Static_assert(offsetof(fleetlab_PositionEstimate, source) == 64, "offset of fleetlab_PositionEstimate.source");
_Static_assert(offsetof(fleetlab_PositionEstimate, valid) == 65, "offset of fleetlab_PositionEstimate.valid");
_Static_assert(offsetof(fleetlab_PositionEstimate, _reserved) == 66, "offset of fleetlab_PositionEstimate._reserved");

#define FLEETLAB_ATTITUDE_SAMPLE_TYPE_NAME "fleetlab::AttitudeSample"
typedef struct fleetlab_AttitudeSample {
    fleetlab_Header header;
    double orientation[4];
    double body_rates[3];
    double specific_force[3];
} fleetlab_AttitudeSample;
_Static_assert(sizeof(fleetlab_AttitudeSample) == 112, "size of fleetlab_AttitudeSample");
_Static_assert(_Alignof(fleetlab_AttitudeSample) == 8, "alignment of fleetlab_AttitudeSample");
_Static_assert(offsetof(fleetlab_AttitudeSample, header) == 0, "offset of fleetlab_AttitudeSample.header");
_Static_assert(offsetof(fleetlab_AttitudeSample, orientation) == 32, "offset of fleetlab_AttitudeSample.orientation");
_Static_assert(offsetof(fleetlab_AttitudeSample, body_rates) == 64, "offset of fleetlab_AttitudeSample.body_rates");
_Static_assert(offsetof(fleetlab_AttitudeSample, specific_force) == 88, "offset of fleetlab_AttitudeSample.specific_force");

#define FLEETLAB_CLOUD_HEADER_TYPE_NAME "fleetlab::CloudHeader"
typedef struct fleetlab_CloudHeader {
    fleetlab_Header header;
    fleetlab_Pose sensor_pose;
    uint32_t width;
    uint32_t height;
} fleetlab_CloudHeader;
_Static_assert(sizeof(fleetlab_CloudHeader) == 96, "size of fleetlab_CloudHeader");
_Static_assert(_Alignof(fleetlab_CloudHeader) == 8, "alignment of fleetlab_CloudHeader");
_Static_assert(offsetof(fleetlab_CloudHeader, header) == 0, "offset of fleetlab_CloudHeader.header");
_Static_assert(offsetof(fleetlab_CloudHeader, sensor_pose) == 32, "offset of fleetlab_CloudHeader.sensor_pose");
_Static_assert(offsetof(fleetlab_CloudHeader, width) == 88, "offset of fleetlab_CloudHeader.width");
_Static_assert(offsetof(fleetlab_CloudHeader, height) == 92, "offset of fleetlab_CloudHeader.height");

#define FLEETLAB_POINT_TYPE_NAME "fleetlab::Point"
typedef struct fleetlab_Point {
    float x;
    float y;
    float z;
    float intensity;
} fleetlab_Point;
_Static_assert(sizeof(fleetlab_Point) == 16, "size of fleetlab_Point");
_Static_assert(_Alignof(fleetlab_Point) == 4, "alignment of fleetlab_Point");
_Static_assert(offsetof(fleetlab_Point, x) == 0, "offset of fleetlab_Point.x");
_Static_assert(offsetof(fleetlab_Point, y) == 4, "offset of fleetlab_Point.y");
_Static_assert(offsetof(fleetlab_Point, z) == 8, "offset of fleetlab_Point.z");
_Static_assert(offsetof(fleetlab_Point, intensity) == 12, "offset of fleetlab_Point.intensity");

#define FLEETLAB_BAROMETER_SAMPLE_TYPE_NAME "fleetlab::BarometerSample"
typedef struct fleetlab_BarometerSample {
    fleetlab_Header header;
    double altitude_m;
} fleetlab_BarometerSample;
_Static_assert(sizeof(fleetlab_BarometerSample) == 40, "size of fleetlab_BarometerSample");
_Static_assert(_Alignof(fleetlab_BarometerSample) == 8, "alignment of fleetlab_BarometerSample");
_Static_assert(offsetof(fleetlab_BarometerSample, header) == 0, "offset of fleetlab_BarometerSample.header");
_Static_assert(offsetof(fleetlab_BarometerSample, altitude_m) == 32, "offset of fleetlab_BarometerSample.altitude_m");

#define FLEETLAB_LASER_RETURN_TYPE_NAME "fleetlab::LaserReturn"
typedef struct fleetlab_LaserReturn {
    float range_m;
    float angle_rad;
    uint8_t health;
    uint8_t _reserved[3];
} fleetlab_LaserReturn;
_Static_assert(sizeof(fleetlab_LaserReturn) == 12, "size of fleetlab_LaserReturn");
_Static_assert(_Alignof(fleetlab_LaserReturn) == 4, "alignment of fleetlab_LaserReturn");
_Static_assert(offsetof(fleetlab_LaserReturn, range_m) == 0, "offset of fleetlab_LaserReturn.range_m");
_Static_assert(offsetof(fleetlab_LaserReturn, angle_rad) == 4, "offset of fleetlab_LaserReturn.angle_rad");
_Static_assert(offsetof(fleetlab_LaserReturn, health) == 8, "offset of fleetlab_LaserReturn.health");
_Static_assert(offsetof(fleetlab_LaserReturn, _reserved) == 9, "offset of fleetlab_LaserReturn._reserved");

#define FLEETLAB_LASER_SCAN_TYPE_NAME "fleetlab::LaserScan"
typedef struct fleetlab_LaserScan {
    fleetlab_Header header;
    fleetlab_Pose sensor_pose;
    uint32_t len;
    fleetlab_LaserReturn returns[720];
    uint32_t _reserved;
} fleetlab_LaserScan;
_Static_assert(sizeof(fleetlab_LaserScan) == 8736, "size of fleetlab_LaserScan");
_Static_assert(_Alignof(fleetlab_LaserScan) == 8, "alignment of fleetlab_LaserScan");
_Static_assert(offsetof(fleetlab_LaserScan, header) == 0, "offset of fleetlab_LaserScan.header");
_Static_assert(offsetof(fleetlab_LaserScan, sensor_pose) == 32, "offset of fleetlab_LaserScan.sensor_pose");
_Static_assert(offsetof(fleetlab_LaserScan, len) == 88, "offset of fleetlab_LaserScan.len");
_Static_assert(offsetof(fleetlab_LaserScan, returns) == 92, "offset of fleetlab_LaserScan.returns");
_Static_assert(offsetof(fleetlab_LaserScan, _reserved) == 8732, "offset of fleetlab_LaserScan._reserved");

#define FLEETLAB_SERIAL_CHUNK_TYPE_NAME "fleetlab::SerialChunk"
typedef struct fleetlab_SerialChunk {
    fleetlab_Header header;
    uint32_t len;
    uint8_t bytes[4326];
    uint8_t _reserved[6];
} fleetlab_SerialChunk;
_Static_assert(sizeof(fleetlab_SerialChunk) == 4368, "size of fleetlab_SerialChunk");
_Static_assert(_Alignof(fleetlab_SerialChunk) == 8, "alignment of fleetlab_SerialChunk");
_Static_assert(offsetof(fleetlab_SerialChunk, header) == 0, "offset of fleetlab_SerialChunk.header");
_Static_assert(offsetof(fleetlab_SerialChunk, len) == 32, "offset of fleetlab_SerialChunk.len");
_Static_assert(offsetof(fleetlab_SerialChunk, bytes) == 36, "offset of fleetlab_SerialChunk.bytes");
_Static_assert(offsetof(fleetlab_SerialChunk, _reserved) == 4362, "offset of fleetlab_SerialChunk._reserved");

#define FLEETLAB_ULTRASONIC_RETURN_TYPE_NAME "fleetlab::UltrasonicReturn"
typedef struct fleetlab_UltrasonicReturn {
    float range_m;
    uint8_t valid; /* bool: FLEETLAB_BOOL_* */
    uint8_t _reserved[3];
} fleetlab_UltrasonicReturn;
_Static_assert(sizeof(fleetlab_UltrasonicReturn) == 8, "size of fleetlab_UltrasonicReturn");
_Static_assert(_Alignof(fleetlab_UltrasonicReturn) == 4, "alignment of fleetlab_UltrasonicReturn");
_Static_assert(offsetof(fleetlab_UltrasonicReturn, range_m) == 0, "offset of fleetlab_UltrasonicReturn.range_m");
_Static_assert(offsetof(fleetlab_UltrasonicReturn, valid) == 4, "offset of fleetlab_UltrasonicReturn.valid");
_Static_assert(offsetof(fleetlab_UltrasonicReturn, _reserved) == 5, "offset of fleetlab_UltrasonicReturn._reserved");

#define FLEETLAB_ULTRASONIC_RANGES_TYPE_NAME "fleetlab::UltrasonicRanges"
typedef struct fleetlab_UltrasonicRanges {
    fleetlab_Header header;
    uint32_t len;
    fleetlab_UltrasonicReturn rangers[4];
    uint32_t _reserved;
} fleetlab_UltrasonicRanges;
_Static_assert(sizeof(fleetlab_UltrasonicRanges) == 72, "size of fleetlab_UltrasonicRanges");
_Static_assert(_Alignof(fleetlab_UltrasonicRanges) == 8, "alignment of fleetlab_UltrasonicRanges");
_Static_assert(offsetof(fleetlab_UltrasonicRanges, header) == 0, "offset of fleetlab_UltrasonicRanges.header");
_Static_assert(offsetof(fleetlab_UltrasonicRanges, len) == 32, "offset of fleetlab_UltrasonicRanges.len");
_Static_assert(offsetof(fleetlab_UltrasonicRanges, rangers) == 36, "offset of fleetlab_UltrasonicRanges.rangers");
_Static_assert(offsetof(fleetlab_UltrasonicRanges, _reserved) == 68, "offset of fleetlab_UltrasonicRanges._reserved");

#define FLEETLAB_BATTERY_STATE_TYPE_NAME "fleetlab::BatteryState"
typedef struct fleetlab_BatteryState {
    fleetlab_Header header;
    float fraction;
    float voltage_v;
} fleetlab_BatteryState;
_Static_assert(sizeof(fleetlab_BatteryState) == 40, "size of fleetlab_BatteryState");
_Static_assert(_Alignof(fleetlab_BatteryState) == 8, "alignment of fleetlab_BatteryState");
_Static_assert(offsetof(fleetlab_BatteryState, header) == 0, "offset of fleetlab_BatteryState.header");
_Static_assert(offsetof(fleetlab_BatteryState, fraction) == 32, "offset of fleetlab_BatteryState.fraction");
_Static_assert(offsetof(fleetlab_BatteryState, voltage_v) == 36, "offset of fleetlab_BatteryState.voltage_v");

#define FLEETLAB_THRUST_TORQUE_COMMAND_TYPE_NAME "fleetlab::ThrustTorqueCommand"
typedef struct fleetlab_ThrustTorqueCommand {
    fleetlab_Header header;
    double thrust_n;
    double roll_torque_nm;
    double pitch_torque_nm;
    double yaw_torque_nm;
} fleetlab_ThrustTorqueCommand;
_Static_assert(sizeof(fleetlab_ThrustTorqueCommand) == 64, "size of fleetlab_ThrustTorqueCommand");
_Static_assert(_Alignof(fleetlab_ThrustTorqueCommand) == 8, "alignment of fleetlab_ThrustTorqueCommand");
_Static_assert(offsetof(fleetlab_ThrustTorqueCommand, header) == 0, "offset of fleetlab_ThrustTorqueCommand.header");
_Static_assert(offsetof(fleetlab_ThrustTorqueCommand, thrust_n) == 32, "offset of fleetlab_ThrustTorqueCommand.thrust_n");
_Static_assert(offsetof(fleetlab_ThrustTorqueCommand, roll_torque_nm) == 40, "offset of fleetlab_ThrustTorqueCommand.roll_torque_nm");
_Static_assert(offsetof(fleetlab_ThrustTorqueCommand, pitch_torque_nm) == 48, "offset of fleetlab_ThrustTorqueCommand.pitch_torque_nm");
_Static_assert(offsetof(fleetlab_ThrustTorqueCommand, yaw_torque_nm) == 56, "offset of fleetlab_ThrustTorqueCommand.yaw_torque_nm");

#define FLEETLAB_VELOCITY_COMMAND_TYPE_NAME "fleetlab::VelocityCommand"
typedef struct fleetlab_VelocityCommand {
    fleetlab_Header header;
    uint8_t frame; /* CommandFrame: FLEETLAB_COMMAND_FRAME_* */
    uint8_t _reserved[7];
    double vx;
    double vy;
    double vz;
    double yaw_rate;
} fleetlab_VelocityCommand;
_Static_assert(sizeof(fleetlab_VelocityCommand) == 72, "size of fleetlab_VelocityCommand");
_Static_assert(_Alignof(fleetlab_VelocityCommand) == 8, "alignment of fleetlab_VelocityCommand");
_Static_assert(offsetof(fleetlab_VelocityCommand, header) == 0, "offset of fleetlab_VelocityCommand.header");
_Static_assert(offsetof(fleetlab_VelocityCommand, frame) == 32, "offset of fleetlab_VelocityCommand.frame");
_Static_assert(offsetof(fleetlab_VelocityCommand, _reserved) == 33, "offset of fleetlab_VelocityCommand._reserved");
_Static_assert(offsetof(fleetlab_VelocityCommand, vx) == 40, "offset of fleetlab_VelocityCommand.vx");
_Static_assert(offsetof(fleetlab_VelocityCommand, vy) == 48, "offset of fleetlab_VelocityCommand.vy");
_Static_assert(offsetof(fleetlab_VelocityCommand, vz) == 56, "offset of fleetlab_VelocityCommand.vz");
_Static_assert(offsetof(fleetlab_VelocityCommand, yaw_rate) == 64, "offset of fleetlab_VelocityCommand.yaw_rate");

#define FLEETLAB_AUTOPILOT_INPUT_TYPE_NAME "fleetlab::AutopilotInput"
typedef struct fleetlab_AutopilotInput {
    fleetlab_Header header;
    double forward;
    double left;
    double up;
    double yaw;
    uint8_t hover; /* bool: FLEETLAB_BOOL_* */
    uint8_t _reserved[7];
} fleetlab_AutopilotInput;
_Static_assert(sizeof(fleetlab_AutopilotInput) == 72, "size of fleetlab_AutopilotInput");
_Static_assert(_Alignof(fleetlab_AutopilotInput) == 8, "alignment of fleetlab_AutopilotInput");
_Static_assert(offsetof(fleetlab_AutopilotInput, header) == 0, "offset of fleetlab_AutopilotInput.header");
_Static_assert(offsetof(fleetlab_AutopilotInput, forward) == 32, "offset of fleetlab_AutopilotInput.forward");
_Static_assert(offsetof(fleetlab_AutopilotInput, left) == 40, "offset of fleetlab_AutopilotInput.left");
_Static_assert(offsetof(fleetlab_AutopilotInput, up) == 48, "offset of fleetlab_AutopilotInput.up");
_Static_assert(offsetof(fleetlab_AutopilotInput, yaw) == 56, "offset of fleetlab_AutopilotInput.yaw");
_Static_assert(offsetof(fleetlab_AutopilotInput, hover) == 64, "offset of fleetlab_AutopilotInput.hover");
_Static_assert(offsetof(fleetlab_AutopilotInput, _reserved) == 65, "offset of fleetlab_AutopilotInput._reserved");

#define FLEETLAB_MISSION_COMMAND_TYPE_NAME "fleetlab::MissionCommand"
typedef struct fleetlab_MissionCommand {
    fleetlab_Header header;
    uint8_t kind; /* MissionCommandKind: FLEETLAB_MISSION_COMMAND_KIND_* */
    uint8_t _reserved[3];
    uint32_t waypoint_index;
    double target[3];
    double target_yaw_rad;
} fleetlab_MissionCommand;
_Static_assert(sizeof(fleetlab_MissionCommand) == 72, "size of fleetlab_MissionCommand");
_Static_assert(_Alignof(fleetlab_MissionCommand) == 8, "alignment of fleetlab_MissionCommand");
_Static_assert(offsetof(fleetlab_MissionCommand, header) == 0, "offset of fleetlab_MissionCommand.header");
_Static_assert(offsetof(fleetlab_MissionCommand, kind) == 32, "offset of fleetlab_MissionCommand.kind");
_Static_assert(offsetof(fleetlab_MissionCommand, _reserved) == 33, "offset of fleetlab_MissionCommand._reserved");
_Static_assert(offsetof(fleetlab_MissionCommand, waypoint_index) == 36, "offset of fleetlab_MissionCommand.waypoint_index");
_Static_assert(offsetof(fleetlab_MissionCommand, target) == 40, "offset of fleetlab_MissionCommand.target");
_Static_assert(offsetof(fleetlab_MissionCommand, target_yaw_rad) == 64, "offset of fleetlab_MissionCommand.target_yaw_rad");

#define FLEETLAB_FORMATION_REFERENCE_TYPE_NAME "fleetlab::FormationReference"
typedef struct fleetlab_FormationReference {
    fleetlab_Header header;
    fleetlab_FixedName member;
    uint8_t mode; /* FormationMode: FLEETLAB_FORMATION_MODE_* */
    uint8_t _reserved[7];
    double desired_position[3];
    double desired_yaw_rad;
    double desired_velocity[3];
    fleetlab_Pose leader_pose;
} fleetlab_FormationReference;
_Static_assert(sizeof(fleetlab_FormationReference) == 184, "size of fleetlab_FormationReference");
_Static_assert(_Alignof(fleetlab_FormationReference) == 8, "alignment of fleetlab_FormationReference");
_Static_assert(offsetof(fleetlab_FormationReference, header) == 0, "offset of fleetlab_FormationReference.header");
_Static_assert(offsetof(fleetlab_FormationReference, member) == 32, "offset of fleetlab_FormationReference.member");
_Static_assert(offsetof(fleetlab_FormationReference, mode) == 64, "offset of fleetlab_FormationReference.mode");
_Static_assert(offsetof(fleetlab_FormationReference, _reserved) == 65, "offset of fleetlab_FormationReference._reserved");
_Static_assert(offsetof(fleetlab_FormationReference, desired_position) == 72, "offset of fleetlab_FormationReference.desired_position");
_Static_assert(offsetof(fleetlab_FormationReference, desired_yaw_rad) == 96, "offset of fleetlab_FormationReference.desired_yaw_rad");
_Static_assert(offsetof(fleetlab_FormationReference, desired_velocity) == 104, "offset of fleetlab_FormationReference.desired_velocity");
_Static_assert(offsetof(fleetlab_FormationReference, leader_pose) == 128, "offset of fleetlab_FormationReference.leader_pose");

#define FLEETLAB_VEHICLE_STATUS_TYPE_NAME "fleetlab::VehicleStatus"
typedef struct fleetlab_VehicleStatus {
    fleetlab_Header header;
    fleetlab_FixedName vehicle;
    float battery_fraction;
    float battery_voltage_v;
    uint8_t mode; /* VehicleMode: FLEETLAB_VEHICLE_MODE_* */
    uint8_t failsafe; /* FailsafeState: FLEETLAB_FAILSAFE_STATE_* */
    uint8_t _reserved[6];
} fleetlab_VehicleStatus;
_Static_assert(sizeof(fleetlab_VehicleStatus) == 80, "size of fleetlab_VehicleStatus");
_Static_assert(_Alignof(fleetlab_VehicleStatus) == 8, "alignment of fleetlab_VehicleStatus");
_Static_assert(offsetof(fleetlab_VehicleStatus, header) == 0, "offset of fleetlab_VehicleStatus.header");
_Static_assert(offsetof(fleetlab_VehicleStatus, vehicle) == 32, "offset of fleetlab_VehicleStatus.vehicle");
_Static_assert(offsetof(fleetlab_VehicleStatus, battery_fraction) == 64, "offset of fleetlab_VehicleStatus.battery_fraction");
_Static_assert(offsetof(fleetlab_VehicleStatus, battery_voltage_v) == 68, "offset of fleetlab_VehicleStatus.battery_voltage_v");
_Static_assert(offsetof(fleetlab_VehicleStatus, mode) == 72, "offset of fleetlab_VehicleStatus.mode");
_Static_assert(offsetof(fleetlab_VehicleStatus, failsafe) == 73, "offset of fleetlab_VehicleStatus.failsafe");
_Static_assert(offsetof(fleetlab_VehicleStatus, _reserved) == 74, "offset of fleetlab_VehicleStatus._reserved");

/* Service names (inside the run's iceoryx2 namespace: `lab env`); each
 * pub/sub service has an event service of the same name, notified after each send. */
/* ClockTick: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 128, nodes 130; link ControlPlane */
#define FLEETLAB_SERVICE_CLOCK "fleetlab/clock"
/* LockstepAck: fixed-size payload; history 0, subscriber buffer 256, borrowed 2, publishers 128, subscribers 4, nodes 132; link ControlPlane */
#define FLEETLAB_SERVICE_LOCKSTEP_ACK "fleetlab/lockstep/ack"
/* FaultRequest: fixed-size payload; history 0, subscriber buffer 256, borrowed 2, publishers 128, subscribers 4, nodes 132; link ControlPlane */
#define FLEETLAB_SERVICE_FAULT_REQUESTS "fleetlab/control/faults"
/* FaultReply: fixed-size payload; history 0, subscriber buffer 256, borrowed 2, publishers 128, subscribers 4, nodes 132; link ControlPlane */
#define FLEETLAB_SERVICE_FAULT_REPLIES "fleetlab/control/faults/replies"
/* LinkOverride: fixed-size payload; history 16, subscriber buffer 16, borrowed 2, publishers 2, subscribers 128, nodes 130; link ControlPlane */
#define FLEETLAB_SERVICE_LINK_OVERRIDES "fleetlab/control/network"
/* Heartbeat: fixed-size payload; history 0, subscriber buffer 256, borrowed 2, publishers 128, subscribers 4, nodes 132; link ControlPlane */
#define FLEETLAB_SERVICE_HEARTBEAT "fleetlab/heartbeat"
/* ContactEvent: fixed-size payload; history 0, subscriber buffer 64, borrowed 2, publishers 2, subscribers 4, nodes 6; link ControlPlane */
#define FLEETLAB_SERVICE_CONTACTS "fleetlab/world/contacts"
/* TruthState: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 4, nodes 6; link ControlPlane */
#define FLEETLAB_SERVICE_TRUTH "fleetlab/world/truth/{vehicle}"
/* MocapPose: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 128, nodes 130; link Wifi */
#define FLEETLAB_SERVICE_MOCAP "fleetlab/mocap/{body}"
/* PositionEstimate: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 4, nodes 6; link Onboard */
#define FLEETLAB_SERVICE_POSITION_ESTIMATE "fleetlab/vehicle/{vehicle}/position"
/* AttitudeSample: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 4, nodes 6; link Onboard */
#define FLEETLAB_SERVICE_ATTITUDE "fleetlab/vehicle/{vehicle}/attitude"
/* Point, user header CloudHeader: slice payload; history 1, subscriber buffer 2, borrowed 1, publishers 2, subscribers 2, nodes 4; link Onboard */
#define FLEETLAB_SERVICE_DEPTH_CLOUD "fleetlab/vehicle/{vehicle}/depth_cloud"
/* Point, user header CloudHeader: slice payload; history 1, subscriber buffer 4, borrowed 8, publishers 2, subscribers 2, nodes 4; link Wifi */
#define FLEETLAB_SERVICE_CLOUD_DOWNLINK "fleetlab/downlink/{vehicle}/depth_cloud"
/* BarometerSample: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 4, nodes 6; link Onboard */
#define FLEETLAB_SERVICE_BAROMETER "fleetlab/vehicle/{vehicle}/barometer"
/* LaserScan: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 4, nodes 6; link Onboard */
#define FLEETLAB_SERVICE_LASER_SCAN "fleetlab/vehicle/{vehicle}/scan"
/* SerialChunk: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 4, nodes 6; link Serial */
#define FLEETLAB_SERVICE_SERIAL "fleetlab/vehicle/{vehicle}/serial/{port}"
/* UltrasonicRanges: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 4, nodes 6; link Onboard */
#define FLEETLAB_SERVICE_ULTRASONIC "fleetlab/vehicle/{vehicle}/ultrasonic"
/* BatteryState: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 4, nodes 6; link Onboard */
#define FLEETLAB_SERVICE_BATTERY "fleetlab/vehicle/{vehicle}/battery"
/* ThrustTorqueCommand: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 4, nodes 6; link Onboard */
#define FLEETLAB_SERVICE_THRUST_TORQUE_COMMAND "fleetlab/vehicle/{vehicle}/cmd/thrust_torque"
/* VelocityCommand: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 4, nodes 6; link Onboard */
#define FLEETLAB_SERVICE_VELOCITY_COMMAND "fleetlab/vehicle/{vehicle}/cmd/velocity"
/* AutopilotInput: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 4, nodes 6; link Onboard */
#define FLEETLAB_SERVICE_AUTOPILOT_INPUT "fleetlab/vehicle/{vehicle}/cmd/autopilot"
/* VelocityCommand: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 128, nodes 130; link Wifi */
#define FLEETLAB_SERVICE_STATION_REFERENCE "fleetlab/station/{vehicle}/reference"
/* AutopilotInput: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 128, nodes 130; link Wifi */
#define FLEETLAB_SERVICE_STATION_INPUT "fleetlab/station/{vehicle}/input"
/* MissionCommand: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 8, nodes 10; link Wifi */
#define FLEETLAB_SERVICE_MISSION_COMMAND "fleetlab/mission/{vehicle}"
/* FormationReference: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 8, nodes 10; link Wifi */
#define FLEETLAB_SERVICE_FORMATION_REFERENCE "fleetlab/formation/{member}"
/* VehicleStatus: fixed-size payload; history 1, subscriber buffer 8, borrowed 2, publishers 2, subscribers 8, nodes 10; link Wifi */
#define FLEETLAB_SERVICE_VEHICLE_STATUS "fleetlab/status/{vehicle}"

#endif /* FLEETLAB_H */

//! One recorded service: its tap, its raw MCAP channel (the sample's exact
//! bytes, for replay) and its Foxglove view channels, and the count of what it
//! recorded and what it missed.

use std::collections::BTreeMap;
use std::collections::HashMap;
use std::sync::Arc;

use foxglove::messages::{FrameTransform, PointCloud, PoseInFrame};
use foxglove::{Channel, ChannelBuilder, PartialMetadata, RawChannel, Schema};
use iceoryx2::prelude::ZeroCopySend;
use ipc_schema::services::{self, ServiceId};
use ipc_schema::{
    AttitudeSample, AutopilotInput, BarometerSample, BatteryState, ClockTick, ContactEvent,
    FaultReply, FaultRequest, FormationReference, Header, Heartbeat, LaserScan, LinkOverride,
    LockstepAck, MissionCommand, MocapPose, PositionEstimate, SCHEMA_VERSION, SerialChunk,
    ServiceSpec, Stamped, ThrustTorqueCommand, TruthState, UltrasonicRanges, VehicleStatus,
    VelocityCommand,
};
use runtime::ports::Tap;
use runtime::{ProcessContext, RuntimeError};
use serde::Serialize;

use crate::viz;

/// Message encoding of the raw channels: the `#[repr(C)]` bytes of the
/// iceoryx2 payload (for a cloud: the `CloudHeader`, then the points).
pub const RAW_ENCODING: &str = "fleetlab/repr-c";

/// Work for the writer thread: log one sample on its channels.
pub type Job = Box<dyn FnOnce() + Send>;

/// What a stream recorded, for `record.json` and the run's summary.
#[derive(Debug, Default, Clone, Serialize)]
pub struct StreamCounts {
    pub service: String,
    #[serde(rename = "type")]
    pub type_name: String,
    pub messages: u64,
    pub bytes: u64,
    /// Samples sent that the recording does not hold (sequence gaps, including
    /// samples sent before the recorder connected).
    pub missed: u64,
    /// Clouds left out by `cloud_every`.
    pub skipped: u64,
}

/// Per publisher (source, incarnation): the next sequence number expected.
#[derive(Default)]
struct Sequences(HashMap<(u64, u32), u64>);

impl Sequences {
    /// Samples of this publisher the recording missed before `header`.
    fn missed_before(&mut self, header: &Header) -> u64 {
        let next = self
            .0
            .entry((header.source, header.incarnation))
            .or_insert(0);
        let missed = header.seq.saturating_sub(*next);
        *next = header.seq + 1;
        missed
    }
}

/// A recorded service.
pub trait Stream {
    /// Takes every sample waiting, turning each into a job for the writer.
    fn drain(&mut self, jobs: &mut dyn FnMut(Job)) -> Result<(), RuntimeError>;
    /// Publishers the service has now.
    fn publishers(&self) -> usize;
    fn counts(&self) -> &StreamCounts;
}

/// How a fixed-size sample is also shown in Foxglove.
type View<P> = Box<dyn Fn(&P) -> Option<Job>>;

fn raw_channel(
    service: &str,
    type_name: &str,
    size: usize,
) -> Result<Arc<RawChannel>, RuntimeError> {
    let metadata = BTreeMap::from([
        ("fleetlab.type".to_owned(), type_name.to_owned()),
        ("fleetlab.size".to_owned(), size.to_string()),
        (
            "fleetlab.schema_version".to_owned(),
            SCHEMA_VERSION.to_string(),
        ),
    ]);
    ChannelBuilder::new(service)
        .message_encoding(RAW_ENCODING)
        .schema(Schema::new(type_name, RAW_ENCODING, Vec::new()))
        .metadata(metadata)
        .build_raw()
        .map_err(|e| RuntimeError::service(service, "create the recording's channel", e))
}

/// The bytes of a sample as it lies in shared memory.
fn bytes_of<T: ?Sized>(value: &T) -> &[u8] {
    // SAFETY: a wire type is plain `#[repr(C)]` data that was written whole into
    // shared memory; its bytes are read, never reinterpreted.
    unsafe { std::slice::from_raw_parts((value as *const T).cast::<u8>(), size_of_val(value)) }
}

fn type_name_of<P: ZeroCopySend + ?Sized>() -> String {
    // SAFETY: returns the type's constant iceoryx2 name; nothing is read.
    unsafe { <P as ZeroCopySend>::type_name() }.to_owned()
}

/// A service of fixed-size samples.
struct Samples<P: core::fmt::Debug + ZeroCopySend + Copy + Stamped + 'static> {
    tap: Tap<P>,
    raw: Arc<RawChannel>,
    view: Option<View<P>>,
    sequences: Sequences,
    counts: StreamCounts,
}

impl<P: core::fmt::Debug + ZeroCopySend + Copy + Stamped + Send + 'static> Samples<P> {
    fn open(
        ctx: &ProcessContext,
        spec: &ServiceSpec<P>,
        view: Option<View<P>>,
    ) -> Result<Box<dyn Stream>, RuntimeError> {
        let type_name = type_name_of::<P>();
        Ok(Box::new(Self {
            tap: Tap::new(ctx, spec)?,
            raw: raw_channel(&spec.name, &type_name, size_of::<P>())?,
            view,
            sequences: Sequences::default(),
            counts: StreamCounts {
                service: spec.name.clone(),
                type_name,
                ..StreamCounts::default()
            },
        }))
    }
}

impl<P: core::fmt::Debug + ZeroCopySend + Copy + Stamped + Send + 'static> Stream for Samples<P> {
    fn drain(&mut self, jobs: &mut dyn FnMut(Job)) -> Result<(), RuntimeError> {
        while let Some(sample) = self.tap.receive()? {
            let payload = sample.payload();
            let header = *payload.header();
            let bytes = bytes_of(payload).to_vec();
            self.counts.missed += self.sequences.missed_before(&header);
            self.counts.messages += 1;
            self.counts.bytes += bytes.len() as u64;
            let view = self.view.as_ref().and_then(|view| view(payload));
            let raw = Arc::clone(&self.raw);
            jobs(Box::new(move || {
                raw.log_with_meta(&bytes, PartialMetadata::with_log_time(header.stamp_ns));
                if let Some(view) = view {
                    view();
                }
            }));
        }
        Ok(())
    }

    fn publishers(&self) -> usize {
        self.tap.publishers()
    }

    fn counts(&self) -> &StreamCounts {
        &self.counts
    }
}

/// A point-cloud service: one cloud in `every` recorded.
struct Clouds {
    tap: Tap<[ipc_schema::Point], ipc_schema::CloudHeader>,
    raw: Arc<RawChannel>,
    view: Option<Arc<Channel<PointCloud>>>,
    every: u32,
    seen: u64,
    sequences: Sequences,
    counts: StreamCounts,
}

impl Stream for Clouds {
    fn drain(&mut self, jobs: &mut dyn FnMut(Job)) -> Result<(), RuntimeError> {
        while let Some(sample) = self.tap.receive()? {
            let header = *sample.user_header();
            self.counts.missed += self.sequences.missed_before(&header.header);
            self.seen += 1;
            if !(self.seen - 1).is_multiple_of(u64::from(self.every)) {
                self.counts.skipped += 1;
                continue;
            }
            let points = bytes_of(sample.payload());
            let mut bytes = Vec::with_capacity(size_of_val(&header) + points.len());
            bytes.extend_from_slice(bytes_of(&header));
            bytes.extend_from_slice(points);
            self.counts.messages += 1;
            self.counts.bytes += bytes.len() as u64;
            let view = self
                .view
                .clone()
                .map(|channel| (channel, viz::depth_cloud(&header, points)));
            let raw = Arc::clone(&self.raw);
            let t = header.header.stamp_ns;
            jobs(Box::new(move || {
                raw.log_with_meta(&bytes, PartialMetadata::with_log_time(t));
                if let Some((channel, cloud)) = view {
                    channel.log_with_time(&cloud, t);
                }
            }));
        }
        Ok(())
    }

    fn publishers(&self) -> usize {
        self.tap.publishers()
    }

    fn counts(&self) -> &StreamCounts {
        &self.counts
    }
}

/// The Foxglove topic that shows a service: its name without `fleetlab`.
fn view_topic(service: &str) -> String {
    format!("/{}", service.strip_prefix("fleetlab/").unwrap_or(service))
}

/// Opens the recording of service `id`; `views` adds its Foxglove channels
/// (`tf` is the shared `/tf` channel of the vehicles' frames).
pub fn open(
    ctx: &ProcessContext,
    id: &ServiceId,
    views: bool,
    cloud_every: u32,
    tf: &Arc<Channel<FrameTransform>>,
) -> Result<Box<dyn Stream>, RuntimeError> {
    use ServiceId as S;
    let poses = |topic: String| views.then(|| Arc::new(Channel::<PoseInFrame>::new(topic)));
    match id {
        S::DepthCloud(v) | S::CloudDownlink(v) => {
            let spec = match id {
                S::DepthCloud(_) => services::depth_cloud(v),
                _ => services::cloud_downlink(v),
            };
            Ok(Box::new(Clouds {
                tap: Tap::cloud(ctx, &spec)?,
                raw: raw_channel(
                    &spec.name,
                    &type_name_of::<ipc_schema::CloudHeader>(),
                    size_of::<ipc_schema::CloudHeader>(),
                )?,
                view: views.then(|| Arc::new(Channel::new(view_topic(&spec.name)))),
                every: cloud_every,
                seen: 0,
                sequences: Sequences::default(),
                counts: StreamCounts {
                    service: spec.name.clone(),
                    type_name: format!(
                        "{}+[{}]",
                        type_name_of::<ipc_schema::CloudHeader>(),
                        type_name_of::<ipc_schema::Point>()
                    ),
                    ..StreamCounts::default()
                },
            }))
        }
        S::Mocap(body) => {
            let spec = services::mocap(body);
            let view = poses(view_topic(&spec.name)).map(|channel| -> View<MocapPose> {
                Box::new(move |m: &MocapPose| {
                    let channel = Arc::clone(&channel);
                    let t = m.header.stamp_ns;
                    let pose = viz::pose_in_world(t, &m.pose);
                    Some(Box::new(move || channel.log_with_time(&pose, t)))
                })
            });
            Samples::open(ctx, &spec, view)
        }
        S::Truth(v) => {
            let spec = services::truth(v);
            let view = poses(view_topic(&spec.name)).map(|channel| -> View<TruthState> {
                let (tf, vehicle) = (Arc::clone(tf), v.clone());
                Box::new(move |s: &TruthState| {
                    let t = s.header.stamp_ns;
                    let (channel, tf) = (Arc::clone(&channel), Arc::clone(&tf));
                    let pose = viz::pose_in_world(t, &s.pose);
                    let frame = viz::vehicle_frame(t, &vehicle, s);
                    Some(Box::new(move || {
                        channel.log_with_time(&pose, t);
                        tf.log_with_time(&frame, t);
                    }))
                })
            });
            Samples::open(ctx, &spec, view)
        }
        S::LaserScan(v) => {
            let spec = services::laser_scan(v);
            let view = views.then(|| -> View<LaserScan> {
                let channel = Arc::new(Channel::<PointCloud>::new(view_topic(&spec.name)));
                Box::new(move |scan: &LaserScan| {
                    let channel = Arc::clone(&channel);
                    let cloud = viz::scan_cloud(scan);
                    let t = scan.header.stamp_ns;
                    Some(Box::new(move || channel.log_with_time(&cloud, t)))
                })
            });
            Samples::open(ctx, &spec, view)
        }
        S::Clock => Samples::<ClockTick>::open(ctx, &services::clock(), None),
        S::LockstepAck => Samples::<LockstepAck>::open(ctx, &services::lockstep_ack(), None),
        S::FaultRequests => Samples::<FaultRequest>::open(ctx, &services::fault_requests(), None),
        S::FaultReplies => Samples::<FaultReply>::open(ctx, &services::fault_replies(), None),
        S::LinkOverrides => Samples::<LinkOverride>::open(ctx, &services::link_overrides(), None),
        S::Heartbeat => Samples::<Heartbeat>::open(ctx, &services::heartbeat(), None),
        S::Contacts => Samples::<ContactEvent>::open(ctx, &services::contacts(), None),
        S::PositionEstimate(v) => {
            Samples::<PositionEstimate>::open(ctx, &services::position_estimate(v), None)
        }
        S::Attitude(v) => Samples::<AttitudeSample>::open(ctx, &services::attitude(v), None),
        S::Barometer(v) => Samples::<BarometerSample>::open(ctx, &services::barometer(v), None),
        S::Serial { vehicle, port } => {
            Samples::<SerialChunk>::open(ctx, &services::serial(vehicle, port), None)
        }
        S::Ultrasonic(v) => Samples::<UltrasonicRanges>::open(ctx, &services::ultrasonic(v), None),
        S::Battery(v) => Samples::<BatteryState>::open(ctx, &services::battery(v), None),
        S::ThrustTorqueCommand(v) => {
            Samples::<ThrustTorqueCommand>::open(ctx, &services::thrust_torque_command(v), None)
        }
        S::VelocityCommand(v) => {
            Samples::<VelocityCommand>::open(ctx, &services::velocity_command(v), None)
        }
        S::AutopilotInput(v) => {
            Samples::<AutopilotInput>::open(ctx, &services::autopilot_input(v), None)
        }
        S::StationReference(v) => {
            Samples::<VelocityCommand>::open(ctx, &services::station_reference(v), None)
        }
        S::StationInput(v) => {
            Samples::<AutopilotInput>::open(ctx, &services::station_input(v), None)
        }
        S::MissionCommand(v) => {
            Samples::<MissionCommand>::open(ctx, &services::mission_command(v), None)
        }
        S::FormationReference(m) => {
            Samples::<FormationReference>::open(ctx, &services::formation_reference(m), None)
        }
        S::VehicleStatus(v) => {
            Samples::<VehicleStatus>::open(ctx, &services::vehicle_status(v), None)
        }
    }
}

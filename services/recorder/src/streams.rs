//! One recorded service: its tap, its raw MCAP channel (the sample's exact
//! bytes, for replay) and its Foxglove view channels, and the count of what it
//! recorded and what it missed.

use std::collections::BTreeMap;
use std::collections::HashMap;
use std::sync::Arc;

use foxglove::messages::{FrameTransform, PointCloud, PoseInFrame};
use foxglove::{Channel, ChannelBuilder, PartialMetadata, RawChannel, Schema};
use ipc_schema::services::{SampleType, ServiceId, ServiceVisitor};
use ipc_schema::{
    CloudHeader, Header, LaserScan, MocapPose, Point, SCHEMA_VERSION, ServiceSpec, TruthState,
    WireType, sample_bytes, sample_from_bytes,
    wire::{self, TypeInfo},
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

/// How a fixed-size sample is also shown in Foxglove: logs the view of its bytes.
/// It runs on the writer thread, so the encoding is never on the tick.
type View = Arc<dyn Fn(&[u8]) + Send + Sync>;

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

/// A service of fixed-size samples.
struct Samples<P: SampleType> {
    tap: Tap<P>,
    raw: Arc<RawChannel>,
    view: Option<View>,
    sequences: Sequences,
    counts: StreamCounts,
}

impl<P: SampleType> Stream for Samples<P> {
    fn drain(&mut self, jobs: &mut dyn FnMut(Job)) -> Result<(), RuntimeError> {
        while let Some(sample) = self.tap.receive()? {
            let payload = sample.payload();
            let header = *payload.header();
            let bytes = payload.as_bytes().to_vec();
            self.counts.missed += self.sequences.missed_before(&header);
            self.counts.messages += 1;
            self.counts.bytes += bytes.len() as u64;
            let (raw, view) = (Arc::clone(&self.raw), self.view.clone());
            jobs(Box::new(move || {
                raw.log_with_meta(&bytes, PartialMetadata::with_log_time(header.stamp_ns));
                if let Some(view) = view {
                    view(&bytes);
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
    tap: Tap<[Point], CloudHeader>,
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
            // The cloud's one copy on the tick; its view is made from it.
            let points = sample_bytes(sample.payload());
            let mut bytes = Vec::with_capacity(size_of_val(&header) + points.len());
            bytes.extend_from_slice(header.as_bytes());
            bytes.extend_from_slice(points);
            self.counts.messages += 1;
            self.counts.bytes += bytes.len() as u64;
            let (raw, view) = (Arc::clone(&self.raw), self.view.clone());
            let t = header.header.stamp_ns;
            jobs(Box::new(move || {
                raw.log_with_meta(&bytes, PartialMetadata::with_log_time(t));
                if let Some(channel) = view {
                    let points = &bytes[size_of_val(&header)..];
                    channel.log_with_time(&viz::depth_cloud(&header, points), t);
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

/// A sample of type `P` from the bytes it was recorded as.
fn decode<P: SampleType>(bytes: &[u8]) -> P {
    sample_from_bytes(bytes).expect("a sample's bytes are its type's size")
}

/// Opens a service's tap and raw channel, whatever its payload type.
struct Open<'a> {
    ctx: &'a ProcessContext,
    cloud_every: u32,
    views: bool,
    /// The service's Foxglove view, where a Foxglove schema fits.
    view: Option<View>,
}

impl ServiceVisitor for Open<'_> {
    type Output = Result<Box<dyn Stream>, RuntimeError>;

    fn samples<P: SampleType>(self, spec: ServiceSpec<P>) -> Self::Output {
        let type_name = P::INFO.type_name.to_owned();
        let view = match self.view {
            Some(view) => Some(view),
            None if self.views => Some(json_view(&P::INFO, &spec.name)?),
            None => None,
        };
        Ok(Box::new(Samples {
            tap: Tap::new(self.ctx, &spec)?,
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

    fn clouds(self, spec: ServiceSpec<[Point], CloudHeader>) -> Self::Output {
        let header_type = CloudHeader::INFO.type_name;
        Ok(Box::new(Clouds {
            tap: Tap::cloud(self.ctx, &spec)?,
            raw: raw_channel(&spec.name, header_type, size_of::<CloudHeader>())?,
            view: self
                .views
                .then(|| Arc::new(Channel::new(view_topic(&spec.name)))),
            every: self.cloud_every,
            seen: 0,
            sequences: Sequences::default(),
            counts: StreamCounts {
                type_name: format!("{header_type}+[{}]", Point::INFO.type_name),
                service: spec.name,
                ..StreamCounts::default()
            },
        }))
    }
}

/// Any sample as a readable JSON message: its fields by name (`wire::to_json`).
fn json_view(info: &'static TypeInfo, service: &str) -> Result<View, RuntimeError> {
    let topic = view_topic(service);
    let channel = ChannelBuilder::new(topic.as_str())
        .message_encoding("json")
        .schema(Schema::new(
            info.name,
            "jsonschema",
            br#"{"type":"object"}"#.to_vec(),
        ))
        .build_raw()
        .map_err(|e| RuntimeError::service(service, "create the recording's channel", e))?;
    Ok(Arc::new(move |bytes| {
        let t = Header::of_sample_bytes(bytes).map_or(0, |h| h.stamp_ns);
        let json = wire::to_json(info, bytes)
            .map(|value| value.to_string())
            .unwrap_or_else(|e| format!("{{\"error\":{e:?}}}"));
        channel.log_with_meta(json.as_bytes(), PartialMetadata::with_log_time(t));
    }))
}

/// The Foxglove view of a fixed-size service where a Foxglove schema fits (`tf` is the shared
/// `/tf` channel of the vehicles' frames).
fn view(id: &ServiceId, tf: &Arc<Channel<FrameTransform>>) -> Option<View> {
    let topic = view_topic(&id.name());
    match id {
        ServiceId::Mocap(_) => {
            let channel = Channel::<PoseInFrame>::new(topic);
            Some(Arc::new(move |bytes| {
                let m: MocapPose = decode(bytes);
                let t = m.header.stamp_ns;
                channel.log_with_time(&viz::pose_in_world(t, &m.pose), t);
            }))
        }
        ServiceId::Truth(vehicle) => {
            let channel = Channel::<PoseInFrame>::new(topic);
            let (tf, vehicle) = (Arc::clone(tf), vehicle.clone());
            Some(Arc::new(move |bytes| {
                let s: TruthState = decode(bytes);
                let t = s.header.stamp_ns;
                channel.log_with_time(&viz::pose_in_world(t, &s.pose), t);
                tf.log_with_time(&viz::vehicle_frame(t, &vehicle, &s), t);
            }))
        }
        ServiceId::LaserScan(_) => {
            let channel = Channel::<PointCloud>::new(topic);
            Some(Arc::new(move |bytes| {
                let scan: LaserScan = decode(bytes);
                let t = scan.header.stamp_ns;
                channel.log_with_time(&viz::scan_cloud(&scan), t);
            }))
        }
        _ => None,
    }
}

/// Opens the recording of service `id`; `views` adds its Foxglove channels (a
/// schema of Foxglove's where one fits, readable JSON otherwise).
pub fn open(
    ctx: &ProcessContext,
    id: &ServiceId,
    views: bool,
    cloud_every: u32,
    tf: &Arc<Channel<FrameTransform>>,
) -> Result<Box<dyn Stream>, RuntimeError> {
    id.visit(Open {
        ctx,
        cloud_every,
        views,
        view: views.then(|| view(id, tf)).flatten(),
    })
}

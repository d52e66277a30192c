//! The three transports, publisher and subscriber side, as child processes run them.
//!
//! Every path is timed the same way: the sender reads CLOCK_MONOTONIC once the
//! sample's content is complete in its memory (in the loaned shared-memory slice for
//! the iceoryx2 paths, in its own struct for the serialized one) and puts it in the
//! sample; the receiver, woken by the transport (WaitSet on the paired event, or a
//! blocking socket read), reads the clock once the sample is usable (received from
//! shared memory; read and decoded from the socket). Loaning and filling a cloud are
//! the producer's work, not the transport's: they are timed apart (`prepare`).

use std::error::Error;
use std::fmt::Debug;
use std::io::{Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use ipc_schema::{CloudHeader, FixedName, Header, MocapPose, Point, Pose, services};
use runtime::ports::{CloudPublisher, CloudSubscriber, Publisher, Subscriber, Wakeup};
use runtime::{ProcessContext, RunNamespace};
use serde::{Deserialize, Serialize};

use crate::common::{cpu_ns, now_ns, sleep_until};
use crate::spec::{ChildSpec, Path, Payload};

pub type Res<T> = Result<T, Box<dyn Error>>;

/// The mocap body and the vehicle whose streams the bench uses.
pub const BODY: &str = "bench";
/// Raw iceoryx2 service names (same payloads and QoS as fleetlab's).
const RAW_POSE: &str = "bench/raw/mocap";
const RAW_CLOUD: &str = "bench/raw/depth_cloud";
/// The Unix socket of the serialized path, in the run directory.
const SOCKET: &str = "serialized.sock";
/// How long a subscriber waits on its WaitSet before looking at the time.
const WAIT_SLICE: Duration = Duration::from_millis(100);
/// A subscriber that heard nothing for this long after its first sample stops.
const SILENCE_NS: u64 = 2_000_000_000;
/// A subscriber that heard nothing at all for this long stops.
const NOTHING_NS: u64 = 30_000_000_000;

fn dbg<E: Debug>(e: E) -> Box<dyn Error> {
    format!("{e:?}").into()
}

/// The point `i` of every cloud the bench sends.
fn point(i: usize) -> Point {
    Point {
        x: i as f32 * 1e-3,
        y: (i % 640) as f32,
        z: 1.5,
        intensity: (i % 256) as f32,
    }
}

fn cloud_template(n: usize) -> Vec<Point> {
    (0..n).map(point).collect()
}

/// Whether a received cloud is the one sent (first and last point, length).
fn cloud_ok(points: &[Point], n: usize) -> bool {
    points.len() == n && points.first() == Some(&point(0)) && points.last() == Some(&point(n - 1))
}

fn pose_sample() -> MocapPose {
    MocapPose {
        header: Header::default(),
        body: FixedName::new(BODY).expect("short name"),
        pose: Pose {
            position: [1.0, 2.0, 1.0],
            orientation: [1.0, 0.0, 0.0, 0.0],
        },
        valid: true.into(),
        ..MocapPose::default()
    }
}

/// The cloud's header: the send time travels in `sensor_pose.position[0]` (f64 holds
/// CLOCK_MONOTONIC ns exactly up to 104 days of uptime), the index in `[1]`.
fn cloud_header(t_send: u64, index: u64, n: usize) -> CloudHeader {
    CloudHeader {
        header: Header::default(),
        sensor_pose: Pose {
            position: [t_send as f64, index as f64, 0.0],
            orientation: [1.0, 0.0, 0.0, 0.0],
        },
        width: n as u32,
        height: 1,
    }
}

// --- publisher side ---------------------------------------------------------------

/// What a publisher measured.
#[derive(Default, Serialize)]
pub struct PubReport {
    pub sent: u64,
    /// Loan + fill of a cloud (before the send stamp), per sample.
    pub prepare_ns: Vec<u64>,
    /// From the send stamp to the send call's return (incl. notify / socket write).
    pub send_ns: Vec<u64>,
    /// CPU time of the send loop.
    pub cpu_ns: u64,
    pub wall_ns: u64,
}

/// Runs `send(index, report)` `count` times, one per interval (never bursting to
/// catch up when a send was slow).
fn pace(spec: &ChildSpec, mut send: impl FnMut(u64, &mut PubReport) -> Res<()>) -> Res<PubReport> {
    let mut report = PubReport::default();
    let interval = spec.interval_us * 1_000;
    let start = now_ns() + 20_000_000;
    let mut due = start;
    sleep_until(due);
    let cpu0 = cpu_ns();
    for index in 0..spec.count {
        sleep_until(due);
        send(index, &mut report)?;
        report.sent += 1;
        due = (due + interval).max(now_ns());
    }
    report.cpu_ns = cpu_ns() - cpu0;
    report.wall_ns = now_ns() - start;
    Ok(report)
}

pub fn publish(spec: &ChildSpec) -> Res<PubReport> {
    match spec.path {
        Path::Fleetlab => fleetlab_publish(spec),
        Path::Raw => raw_publish(spec),
        Path::Serialized => serialized_publish(spec),
    }
}

fn fleetlab_publish(spec: &ChildSpec) -> Res<PubReport> {
    let ctx = ProcessContext::new(&spec.process_args())?;
    match spec.payload {
        Payload::Pose => {
            let mut publisher = Publisher::new(&ctx, &services::mocap(BODY))?;
            let sample = pose_sample();
            pace(spec, |_, report| {
                let t_send = now_ns();
                publisher.send(sample, t_send)?;
                report.send_ns.push(now_ns() - t_send);
                Ok(())
            })
        }
        Payload::Cloud(n) => {
            let mut publisher = CloudPublisher::new(&ctx, &services::depth_cloud(BODY), n)?;
            let template = cloud_template(n);
            pace(spec, |index, report| {
                let t0 = now_ns();
                let mut t_send = 0;
                publisher.send_with(n, t0, |points| {
                    points.copy_from_slice(&template);
                    t_send = now_ns();
                    cloud_header(t_send, index, n)
                })?;
                report.send_ns.push(now_ns() - t_send);
                report.prepare_ns.push(t_send - t0);
                Ok(())
            })
        }
    }
}

fn raw_node(spec: &ChildSpec) -> Res<Node<ipc::Service>> {
    let config = RunNamespace::new(&spec.run_id)?.iceoryx_config()?;
    NodeBuilder::new()
        .name(&NodeName::new(&spec.name).map_err(dbg)?)
        .config(&config)
        .create::<ipc::Service>()
        .map_err(dbg)
}

/// The raw event service paired with a raw pub/sub service, fleetlab's way.
fn raw_event(
    node: &Node<ipc::Service>,
    name: &str,
    qos: &ipc_schema::Qos,
) -> Res<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>> {
    node.service_builder(&ServiceName::new(name).map_err(dbg)?)
        .event()
        .max_notifiers(qos.max_publishers)
        .max_listeners(qos.max_subscribers)
        .max_nodes(qos.max_nodes())
        .open_or_create()
        .map_err(dbg)
}

fn raw_publish(spec: &ChildSpec) -> Res<PubReport> {
    let node = raw_node(spec)?;
    let source = runtime::source_id(&spec.name);
    match spec.payload {
        Payload::Pose => {
            let qos = services::mocap(BODY).qos;
            let service = node
                .service_builder(&ServiceName::new(RAW_POSE).map_err(dbg)?)
                .publish_subscribe::<MocapPose>()
                .history_size(qos.history_size)
                .subscriber_max_buffer_size(qos.subscriber_max_buffer_size)
                .subscriber_max_borrowed_samples(qos.subscriber_max_borrowed_samples)
                .max_publishers(qos.max_publishers)
                .max_subscribers(qos.max_subscribers)
                .max_nodes(qos.max_nodes())
                .open_or_create()
                .map_err(dbg)?;
            let publisher = service
                .publisher_builder()
                .max_loaned_samples(qos.publisher_max_loaned_samples)
                .create()
                .map_err(dbg)?;
            let notifier = raw_event(&node, RAW_POSE, &qos)?
                .notifier_builder()
                .create()
                .map_err(dbg)?;
            let mut sample = pose_sample();
            pace(spec, |index, report| {
                let t_send = now_ns();
                sample.header = Header::new(source, index, 0, t_send);
                publisher.send_copy(sample).map_err(dbg)?;
                notifier.notify().map_err(dbg)?;
                report.send_ns.push(now_ns() - t_send);
                Ok(())
            })
        }
        Payload::Cloud(n) => {
            let qos = services::depth_cloud(BODY).qos;
            let service = node
                .service_builder(&ServiceName::new(RAW_CLOUD).map_err(dbg)?)
                .publish_subscribe::<[Point]>()
                .user_header::<CloudHeader>()
                .history_size(qos.history_size)
                .subscriber_max_buffer_size(qos.subscriber_max_buffer_size)
                .subscriber_max_borrowed_samples(qos.subscriber_max_borrowed_samples)
                .max_publishers(qos.max_publishers)
                .max_subscribers(qos.max_subscribers)
                .max_nodes(qos.max_nodes())
                .open_or_create()
                .map_err(dbg)?;
            let publisher = service
                .publisher_builder()
                .max_loaned_samples(qos.publisher_max_loaned_samples)
                .initial_max_slice_len(n)
                .allocation_strategy(AllocationStrategy::Static)
                .create()
                .map_err(dbg)?;
            let notifier = raw_event(&node, RAW_CLOUD, &qos)?
                .notifier_builder()
                .create()
                .map_err(dbg)?;
            let template = cloud_template(n);
            pace(spec, |index, report| {
                let t0 = now_ns();
                let sample = publisher.loan_slice_uninit(n).map_err(dbg)?;
                let mut sample = sample.write_from_slice(&template);
                let t_send = now_ns();
                *sample.user_header_mut() = cloud_header(t_send, index, n);
                sample.user_header_mut().header = Header::new(source, index, 0, t_send);
                sample.send().map_err(dbg)?;
                notifier.notify().map_err(dbg)?;
                report.send_ns.push(now_ns() - t_send);
                report.prepare_ns.push(t_send - t0);
                Ok(())
            })
        }
    }
}

/// The serialized path's samples: what a naive design would send (a `String` name,
/// a `Vec` of points), with serde.
#[derive(Serialize, Deserialize, Clone, Copy, Default)]
struct WireHeader {
    source: u64,
    seq: u64,
    incarnation: u32,
    stamp_ns: u64,
}

#[derive(Serialize, Deserialize)]
struct WirePose {
    header: WireHeader,
    body: String,
    position: [f64; 3],
    orientation: [f64; 4],
    valid: bool,
}

#[derive(Serialize, Deserialize, Clone, Copy, PartialEq)]
struct WirePoint {
    x: f32,
    y: f32,
    z: f32,
    intensity: f32,
}

#[derive(Serialize, Deserialize)]
struct WireCloud {
    header: WireHeader,
    sensor_position: [f64; 3],
    sensor_orientation: [f64; 4],
    width: u32,
    height: u32,
    points: Vec<WirePoint>,
}

fn wire_point(i: usize) -> WirePoint {
    let p = point(i);
    WirePoint {
        x: p.x,
        y: p.y,
        z: p.z,
        intensity: p.intensity,
    }
}

const BINCODE: bincode::config::Configuration = bincode::config::standard();

/// Encodes `value` behind a 4-byte length into `frame` (reused) and writes it.
fn write_frame(stream: &mut UnixStream, frame: &mut Vec<u8>, value: &impl Serialize) -> Res<()> {
    frame.clear();
    frame.extend_from_slice(&[0; 4]);
    bincode::serde::encode_into_std_write(value, frame, BINCODE)?;
    let len = (frame.len() - 4) as u32;
    frame[..4].copy_from_slice(&len.to_le_bytes());
    stream.write_all(frame)?;
    Ok(())
}

fn serialized_publish(spec: &ChildSpec) -> Res<PubReport> {
    let mut stream = UnixStream::connect(spec.run_dir.join(SOCKET))?;
    let source = runtime::source_id(&spec.name);
    let mut frame = Vec::new();
    let mut header = WireHeader {
        source,
        ..WireHeader::default()
    };
    match spec.payload {
        Payload::Pose => {
            let mut pose = WirePose {
                header,
                body: BODY.into(),
                position: [1.0, 2.0, 1.0],
                orientation: [1.0, 0.0, 0.0, 0.0],
                valid: true,
            };
            pace(spec, |index, report| {
                let t_send = now_ns();
                pose.header.seq = index;
                pose.header.stamp_ns = t_send;
                write_frame(&mut stream, &mut frame, &pose)?;
                report.send_ns.push(now_ns() - t_send);
                Ok(())
            })
        }
        Payload::Cloud(n) => {
            header.seq = 0;
            let mut cloud = WireCloud {
                header,
                sensor_position: [0.0; 3],
                sensor_orientation: [1.0, 0.0, 0.0, 0.0],
                width: n as u32,
                height: 1,
                points: (0..n).map(wire_point).collect(),
            };
            pace(spec, |index, report| {
                let t_send = now_ns();
                cloud.header.seq = index;
                cloud.header.stamp_ns = t_send;
                write_frame(&mut stream, &mut frame, &cloud)?;
                report.send_ns.push(now_ns() - t_send);
                Ok(())
            })
        }
    }
}

// --- subscriber side --------------------------------------------------------------

/// What a subscriber measured: per received sample, its index and latency.
#[derive(Serialize)]
pub struct SubReport {
    pub index: Vec<u64>,
    pub latency_ns: Vec<u64>,
    /// Samples whose content was not what was sent.
    pub corrupt: u64,
    /// CPU time from the first sample to the end.
    pub cpu_ns: u64,
}

struct Recorder {
    count: u64,
    started_ns: u64,
    last_ns: Option<u64>,
    cpu_at_first: u64,
    done: bool,
    report: SubReport,
}

impl Recorder {
    fn new(count: u64) -> Self {
        Self {
            count,
            started_ns: now_ns(),
            last_ns: None,
            cpu_at_first: 0,
            done: false,
            report: SubReport {
                index: Vec::with_capacity(count as usize),
                latency_ns: Vec::with_capacity(count as usize),
                corrupt: 0,
                cpu_ns: 0,
            },
        }
    }

    /// Records a sample the transport has just made usable.
    fn record(&mut self, index: u64, sent_ns: u64, intact: bool) {
        let now = now_ns();
        if self.last_ns.is_none() {
            self.cpu_at_first = cpu_ns();
        }
        self.last_ns = Some(now);
        self.report.index.push(index);
        self.report.latency_ns.push(now.saturating_sub(sent_ns));
        self.report.corrupt += u64::from(!intact);
        self.done |= index + 1 >= self.count;
    }

    fn finished(&self) -> bool {
        let now = now_ns();
        self.done
            || match self.last_ns {
                Some(last) => now - last > SILENCE_NS,
                None => now - self.started_ns > NOTHING_NS,
            }
    }

    fn finish(mut self) -> SubReport {
        if self.last_ns.is_some() {
            self.report.cpu_ns = cpu_ns() - self.cpu_at_first;
        }
        self.report
    }
}

/// Sleeps on a WaitSet woken by `listener` and calls `drain` after every wake-up,
/// until the recorder is finished.
fn event_loop(
    listener: &Listener<ipc::Service>,
    recorder: &mut Recorder,
    ready: impl FnOnce(),
    mut drain: impl FnMut(&mut Recorder) -> Res<()>,
) -> Res<()> {
    let waitset = WaitSetBuilder::new()
        .create::<ipc::Service>()
        .map_err(dbg)?;
    let _guard = waitset.attach_notification(listener).map_err(dbg)?;
    ready();
    while !recorder.finished() {
        let woke = waitset
            .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, WAIT_SLICE)
            .map_err(dbg)?;
        if woke == WaitSetRunResult::TerminationRequest {
            break;
        }
        drain(recorder)?;
    }
    Ok(())
}

pub fn subscribe(spec: &ChildSpec, ready: impl FnOnce()) -> Res<SubReport> {
    match spec.path {
        Path::Fleetlab => fleetlab_subscribe(spec, ready),
        Path::Raw => raw_subscribe(spec, ready),
        Path::Serialized => serialized_subscribe(spec, ready),
    }
}

fn fleetlab_subscribe(spec: &ChildSpec, ready: impl FnOnce()) -> Res<SubReport> {
    let ctx = ProcessContext::new(&spec.process_args())?;
    let mut recorder = Recorder::new(spec.count);
    match spec.payload {
        Payload::Pose => {
            let service = services::mocap(BODY);
            let mut subscriber = Subscriber::new(&ctx, &service)?;
            let wakeup = Wakeup::new(&ctx, &service)?;
            event_loop(wakeup.listener(), &mut recorder, ready, |recorder| {
                wakeup.clear()?;
                while let Some(pose) = subscriber.receive(&ctx, now_ns())? {
                    recorder.record(pose.header.seq, pose.header.stamp_ns, pose.valid.value());
                }
                Ok(())
            })?;
        }
        Payload::Cloud(n) => {
            let service = services::depth_cloud(BODY);
            let mut subscriber = CloudSubscriber::new(&ctx, &service)?;
            let wakeup = Wakeup::new(&ctx, &service)?;
            event_loop(wakeup.listener(), &mut recorder, ready, |recorder| {
                wakeup.clear()?;
                while let Some(cloud) = subscriber.receive(&ctx, now_ns())? {
                    let position = cloud.header().sensor_pose.position;
                    let intact = cloud_ok(cloud.points(), n);
                    recorder.record(position[1] as u64, position[0] as u64, intact);
                }
                Ok(())
            })?;
        }
    }
    Ok(recorder.finish())
}

fn raw_subscribe(spec: &ChildSpec, ready: impl FnOnce()) -> Res<SubReport> {
    let node = raw_node(spec)?;
    let mut recorder = Recorder::new(spec.count);
    match spec.payload {
        Payload::Pose => {
            let qos = services::mocap(BODY).qos;
            let service = node
                .service_builder(&ServiceName::new(RAW_POSE).map_err(dbg)?)
                .publish_subscribe::<MocapPose>()
                .history_size(qos.history_size)
                .subscriber_max_buffer_size(qos.subscriber_max_buffer_size)
                .subscriber_max_borrowed_samples(qos.subscriber_max_borrowed_samples)
                .max_publishers(qos.max_publishers)
                .max_subscribers(qos.max_subscribers)
                .max_nodes(qos.max_nodes())
                .open_or_create()
                .map_err(dbg)?;
            let subscriber = service
                .subscriber_builder()
                .buffer_size(qos.subscriber_max_buffer_size)
                .history_request(qos.history_size)
                .create()
                .map_err(dbg)?;
            let listener = raw_event(&node, RAW_POSE, &qos)?
                .listener_builder()
                .create()
                .map_err(dbg)?;
            event_loop(&listener, &mut recorder, ready, |recorder| {
                listener.try_wait(|_| {}).map_err(dbg)?;
                while let Some(sample) = subscriber.receive().map_err(dbg)? {
                    let header = sample.header;
                    recorder.record(header.seq, header.stamp_ns, sample.valid.value());
                }
                Ok(())
            })?;
        }
        Payload::Cloud(n) => {
            let qos = services::depth_cloud(BODY).qos;
            let service = node
                .service_builder(&ServiceName::new(RAW_CLOUD).map_err(dbg)?)
                .publish_subscribe::<[Point]>()
                .user_header::<CloudHeader>()
                .history_size(qos.history_size)
                .subscriber_max_buffer_size(qos.subscriber_max_buffer_size)
                .subscriber_max_borrowed_samples(qos.subscriber_max_borrowed_samples)
                .max_publishers(qos.max_publishers)
                .max_subscribers(qos.max_subscribers)
                .max_nodes(qos.max_nodes())
                .open_or_create()
                .map_err(dbg)?;
            let subscriber = service
                .subscriber_builder()
                .buffer_size(qos.subscriber_max_buffer_size)
                .history_request(qos.history_size)
                .create()
                .map_err(dbg)?;
            let listener = raw_event(&node, RAW_CLOUD, &qos)?
                .listener_builder()
                .create()
                .map_err(dbg)?;
            event_loop(&listener, &mut recorder, ready, |recorder| {
                listener.try_wait(|_| {}).map_err(dbg)?;
                while let Some(sample) = subscriber.receive().map_err(dbg)? {
                    let header = sample.user_header().header;
                    let intact = cloud_ok(sample.payload(), n);
                    recorder.record(header.seq, header.stamp_ns, intact);
                }
                Ok(())
            })?;
        }
    }
    Ok(recorder.finish())
}

fn serialized_subscribe(spec: &ChildSpec, ready: impl FnOnce()) -> Res<SubReport> {
    let path = spec.run_dir.join(SOCKET);
    let _ = std::fs::remove_file(&path);
    let listener = UnixListener::bind(&path)?;
    ready();
    let (mut stream, _) = listener.accept()?;
    let mut recorder = Recorder::new(spec.count);
    let mut length = [0u8; 4];
    let mut frame = Vec::new();
    while !recorder.done {
        match stream.read_exact(&mut length) {
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => break,
            other => other?,
        }
        frame.resize(u32::from_le_bytes(length) as usize, 0);
        stream.read_exact(&mut frame)?;
        match spec.payload {
            Payload::Pose => {
                let (pose, _): (WirePose, usize) =
                    bincode::serde::decode_from_slice(&frame, BINCODE)?;
                recorder.record(pose.header.seq, pose.header.stamp_ns, pose.body == BODY);
            }
            Payload::Cloud(n) => {
                let (cloud, _): (WireCloud, usize) =
                    bincode::serde::decode_from_slice(&frame, BINCODE)?;
                let intact = cloud.points.len() == n
                    && cloud.points.first() == Some(&wire_point(0))
                    && cloud.points.last() == Some(&wire_point(n - 1));
                recorder.record(cloud.header.seq, cloud.header.stamp_ns, intact);
            }
        }
    }
    drop(stream);
    let _ = std::fs::remove_file(&path);
    Ok(recorder.finish())
}

//! Typed ports opened from `ipc-schema` specifications.
//!
//! Every pub/sub service is opened with its specification's QoS and the schema version
//! as a required attribute, and is paired with an event service of the same name:
//! publishers notify after each send so receivers can sleep on a WaitSet. Publishers
//! stamp the common header; subscribers reject a sample with a byte that names no
//! value (`ipc_schema::wire::first_invalid`) and pass every other through the
//! fault layer.

use core::fmt::Debug;
use std::cell::Cell;
use std::rc::Rc;

use iceoryx2::port::ReceiveError;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::{Publisher as IoxPublisher, PublisherCreateError};
use iceoryx2::port::subscriber::Subscriber as IoxSubscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::builder::publish_subscribe::{
    Builder as PubSubBuilder, PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::port_factory::PortFactory as _;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use iceoryx2::service::static_config::StaticConfig;
use ipc_schema::services::Qos;
use ipc_schema::{CloudHeader, Header, NoHeader, Point, SCHEMA_VERSION, ServiceSpec, Stamped};

use crate::fault::{LinkCounts, LinkEnd};
use crate::{ProcessContext, RuntimeError};

pub use ipc_schema::services::SCHEMA_ATTRIBUTE;

/// How often a publisher retries after cleaning up a dead predecessor's slot.
const PUBLISHER_CREATE_ATTEMPTS: usize = 5;

fn service_name(name: &str) -> Result<ServiceName, RuntimeError> {
    ServiceName::new(name).map_err(|e| RuntimeError::service(name, "name", e))
}

fn schema_verifier(service: &str) -> Result<AttributeVerifier, RuntimeError> {
    let key = SCHEMA_ATTRIBUTE
        .try_into()
        .map_err(|e| RuntimeError::service(service, "define attribute", e))?;
    let value = SCHEMA_VERSION
        .to_string()
        .as_str()
        .try_into()
        .map_err(|e| RuntimeError::service(service, "define attribute", e))?;
    AttributeVerifier::new()
        .require(&key, &value)
        .map_err(|e| RuntimeError::service(service, "define attribute", e))
}

/// The schema version an existing service was created with, as recorded in its
/// attributes (`"none"` when it has none: not a fleetlab service).
fn existing_schema_version(static_config: &StaticConfig) -> String {
    static_config
        .attributes()
        .iter()
        .find(|attribute| attribute.key() == SCHEMA_ATTRIBUTE)
        .map(|attribute| attribute.value().to_string())
        .unwrap_or_else(|| "none".to_owned())
}

/// Turns an open failure into a schema mismatch when the existing service was created
/// with another schema version; otherwise reports the failure as it is.
fn open_failure(
    ctx: &ProcessContext,
    name: &ServiceName,
    pattern: MessagingPattern,
    action: &'static str,
    error: impl Debug,
) -> RuntimeError {
    let service = name.to_string();
    if let Ok(Some(details)) = ipc::Service::details(name, ctx.node.config(), pattern) {
        let theirs = existing_schema_version(&details.static_details);
        if theirs != SCHEMA_VERSION.to_string() {
            return RuntimeError::SchemaMismatch {
                service,
                ours: SCHEMA_VERSION,
                theirs,
            };
        }
    }
    RuntimeError::service(&service, action, error)
}

/// The builder of a pub/sub service with the specification's QoS.
fn pubsub_builder<P, H>(
    ctx: &ProcessContext,
    spec: &ServiceSpec<P, H>,
) -> Result<PubSubBuilder<P, H, ipc::Service>, RuntimeError>
where
    P: Debug + IceoryxSend + ?Sized + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    let qos = spec.qos;
    Ok(ctx
        .node
        .service_builder(&service_name(&spec.name)?)
        .publish_subscribe::<P>()
        .user_header::<H>()
        .history_size(qos.history_size)
        .subscriber_max_buffer_size(qos.subscriber_max_buffer_size)
        .subscriber_max_borrowed_samples(qos.subscriber_max_borrowed_samples)
        .max_publishers(qos.max_publishers)
        .max_subscribers(qos.max_subscribers)
        .max_nodes(qos.max_nodes()))
}

fn pubsub_open_error(
    ctx: &ProcessContext,
    spec_name: &str,
    error: PublishSubscribeOpenOrCreateError,
) -> RuntimeError {
    match (error, service_name(spec_name)) {
        (
            PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(
                PublishSubscribeOpenError::IncompatibleAttributes
                | PublishSubscribeOpenError::IncompatibleTypes,
            ),
            Ok(name),
        ) => open_failure(
            ctx,
            &name,
            MessagingPattern::PublishSubscribe,
            "open",
            error,
        ),
        _ => RuntimeError::service(spec_name, "open", error),
    }
}

fn open_pubsub<P>(
    ctx: &ProcessContext,
    spec: &ServiceSpec<P>,
) -> Result<PortFactory<ipc::Service, P, NoHeader>, RuntimeError>
where
    P: Debug + ZeroCopySend + 'static,
{
    pubsub_builder(ctx, spec)?
        .open_or_create_with_attributes(&schema_verifier(&spec.name)?)
        .map_err(|e| pubsub_open_error(ctx, &spec.name, e))
}

fn open_cloud_service(
    ctx: &ProcessContext,
    spec: &ServiceSpec<[Point], CloudHeader>,
) -> Result<PortFactory<ipc::Service, [Point], CloudHeader>, RuntimeError> {
    pubsub_builder(ctx, spec)?
        .open_or_create_with_attributes(&schema_verifier(&spec.name)?)
        .map_err(|e| pubsub_open_error(ctx, &spec.name, e))
}

fn open_event<P: ?Sized, H>(
    ctx: &ProcessContext,
    spec: &ServiceSpec<P, H>,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, RuntimeError> {
    let name = service_name(&spec.name)?;
    let qos = spec.qos;
    ctx.node
        .service_builder(&name)
        .event()
        .max_notifiers(qos.max_publishers)
        .max_listeners(qos.max_subscribers)
        .max_nodes(qos.max_nodes())
        .open_or_create_with_attributes(&schema_verifier(&spec.name)?)
        .map_err(|e| open_failure(ctx, &name, MessagingPattern::Event, "open event", e))
}

/// Creates a publisher; if the service's publisher slots are held by a dead process
/// (a crashed predecessor of this one), cleans dead nodes up and retries.
fn create_publisher<P, H>(
    ctx: &ProcessContext,
    spec_name: &str,
    create: impl Fn() -> Result<IoxPublisher<ipc::Service, P, H>, PublisherCreateError>,
) -> Result<IoxPublisher<ipc::Service, P, H>, RuntimeError>
where
    P: Debug + IceoryxSend + ?Sized + 'static,
    H: Debug + ZeroCopySend + 'static,
{
    let mut attempt = 1;
    loop {
        match create() {
            Ok(publisher) => return Ok(publisher),
            Err(PublisherCreateError::ExceedsMaxSupportedPublishers)
                if attempt < PUBLISHER_CREATE_ATTEMPTS =>
            {
                let cleaned = ctx.node.try_cleanup_dead_nodes();
                tracing::warn!(
                    service = spec_name,
                    attempt,
                    cleanups = cleaned.cleanups,
                    "publisher slots full: cleaned up dead nodes, retrying"
                );
                attempt += 1;
            }
            Err(e) => return Err(RuntimeError::service(spec_name, "create publisher", e)),
        }
    }
}

/// Stamps headers: source, per-publisher sequence number, incarnation, sim time.
struct Stamper {
    source: u64,
    incarnation: u32,
    next_seq: u64,
}

impl Stamper {
    fn new(ctx: &ProcessContext) -> Self {
        Self {
            source: ctx.source_id,
            incarnation: ctx.incarnation,
            next_seq: 0,
        }
    }

    fn stamp(&mut self, stamp_ns: u64) -> Header {
        let header = Header::new(self.source, self.next_seq, self.incarnation, stamp_ns);
        self.next_seq += 1;
        header
    }
}

/// The sending side of a service's paired event: wakes the receivers after a send.
struct WakeSender {
    name: String,
    notifier: Notifier<ipc::Service>,
}

impl WakeSender {
    fn new<P: ?Sized, H>(
        ctx: &ProcessContext,
        spec: &ServiceSpec<P, H>,
    ) -> Result<Self, RuntimeError> {
        let notifier = open_event(ctx, spec)?
            .notifier_builder()
            .create()
            .map_err(|e| RuntimeError::service(&spec.name, "create notifier", e))?;
        Ok(Self {
            name: spec.name.clone(),
            notifier,
        })
    }

    fn notify(&self) -> Result<(), RuntimeError> {
        self.notifier
            .notify()
            .map(|_| ())
            .map_err(|e| RuntimeError::service(&self.name, "notify", e))
    }
}

/// Publisher of fixed-size samples.
pub struct Publisher<P: Debug + ZeroCopySend + Copy + Stamped + 'static> {
    name: String,
    port: IoxPublisher<ipc::Service, P, NoHeader>,
    wake: WakeSender,
    stamper: Stamper,
    sent: Rc<Cell<u64>>,
}

impl<P: Debug + ZeroCopySend + Copy + Stamped + 'static> Publisher<P> {
    pub fn new(ctx: &ProcessContext, spec: &ServiceSpec<P>) -> Result<Self, RuntimeError> {
        let service = open_pubsub(ctx, spec)?;
        let port = create_publisher(ctx, &spec.name, || {
            service
                .publisher_builder()
                .max_loaned_samples(spec.qos.publisher_max_loaned_samples)
                .create()
        })?;
        let wake = WakeSender::new(ctx, spec)?;
        Ok(Self {
            name: spec.name.clone(),
            port,
            wake,
            stamper: Stamper::new(ctx),
            sent: ctx.sent_counter(&spec.name),
        })
    }

    /// Stamps `sample` with the header for sim time `stamp_ns`, sends it and wakes the
    /// subscribers. Returns the sequence number used.
    pub fn send(&mut self, mut sample: P, stamp_ns: u64) -> Result<u64, RuntimeError> {
        let header = self.stamper.stamp(stamp_ns);
        *sample.header_mut() = header;
        self.port
            .send_copy(sample)
            .map_err(|e| RuntimeError::service(&self.name, "send", e))?;
        self.sent.set(self.sent.get() + 1);
        self.wake.notify()?;
        Ok(header.seq)
    }

    /// Sends a recorded sample as it was sent, its header untouched (a replay
    /// standing in for the sample's publisher), and wakes the subscribers.
    pub fn send_as_recorded(&mut self, sample: P) -> Result<(), RuntimeError> {
        self.port
            .send_copy(sample)
            .map_err(|e| RuntimeError::service(&self.name, "send", e))?;
        self.sent.set(self.sent.get() + 1);
        self.wake.notify()
    }

    /// Connects subscribers that appeared since the last send, delivering the
    /// service's history to them, and wakes them. A publisher that is waiting for
    /// others (the world waiting for acknowledgements) calls this so that a process
    /// that joined late still gets the last sample.
    pub fn serve_late_subscribers(&self) -> Result<(), RuntimeError> {
        self.port
            .update_connections()
            .map_err(|e| RuntimeError::service(&self.name, "update connections", e))?;
        self.wake.notify()
    }
}

/// Publisher of point clouds: `[Point]` slices loaned from shared memory and filled in
/// place (zero-copy), sized for the sensor's worst case up front.
pub struct CloudPublisher {
    name: String,
    port: IoxPublisher<ipc::Service, [Point], CloudHeader>,
    wake: WakeSender,
    stamper: Stamper,
    max_points: usize,
    sent: Rc<Cell<u64>>,
}

impl CloudPublisher {
    pub fn new(
        ctx: &ProcessContext,
        spec: &ServiceSpec<[Point], CloudHeader>,
        max_points: usize,
    ) -> Result<Self, RuntimeError> {
        let bound = spec.qos.max_slice_len.unwrap_or(usize::MAX);
        if max_points > bound {
            return Err(RuntimeError::service(
                &spec.name,
                "create publisher",
                format!("{max_points} points exceed the service bound of {bound}"),
            ));
        }
        let service = open_cloud_service(ctx, spec)?;
        let port = create_publisher(ctx, &spec.name, || {
            service
                .publisher_builder()
                .max_loaned_samples(spec.qos.publisher_max_loaned_samples)
                .initial_max_slice_len(max_points)
                .allocation_strategy(AllocationStrategy::Static)
                .create()
        })?;
        let wake = WakeSender::new(ctx, spec)?;
        Ok(Self {
            name: spec.name.clone(),
            port,
            wake,
            stamper: Stamper::new(ctx),
            max_points,
            sent: ctx.sent_counter(&spec.name),
        })
    }

    /// Loans `len` points and lets `fill` write them in shared memory and return the
    /// cloud's header (sensor pose, layout), which is then stamped and sent.
    pub fn send_with(
        &mut self,
        len: usize,
        stamp_ns: u64,
        fill: impl FnOnce(&mut [Point]) -> CloudHeader,
    ) -> Result<u64, RuntimeError> {
        let sent = self.loan_and_send(len, |points, stamper| {
            let mut header = fill(points);
            header.header = stamper.stamp(stamp_ns);
            header
        })?;
        Ok(sent.header.seq)
    }

    /// Sends a recorded cloud as it was sent, its header untouched (a replay
    /// standing in for the camera): `points` are its points' bytes as recorded.
    pub fn send_as_recorded(
        &mut self,
        header: CloudHeader,
        points: &[u8],
    ) -> Result<(), RuntimeError> {
        let len = points.len() / size_of::<Point>();
        self.loan_and_send(len, |slots, _| {
            let float =
                |b: &[u8], at: usize| f32::from_ne_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]);
            for (point, b) in slots
                .iter_mut()
                .zip(points.chunks_exact(size_of::<Point>()))
            {
                *point = Point {
                    x: float(b, 0),
                    y: float(b, 4),
                    z: float(b, 8),
                    intensity: float(b, 12),
                };
            }
            header
        })?;
        Ok(())
    }

    /// Loans `len` points, lets `write` fill them and give the header, sends,
    /// counts and wakes the subscribers; the header sent.
    fn loan_and_send(
        &mut self,
        len: usize,
        write: impl FnOnce(&mut [Point], &mut Stamper) -> CloudHeader,
    ) -> Result<CloudHeader, RuntimeError> {
        if len > self.max_points {
            return Err(RuntimeError::service(
                &self.name,
                "loan",
                format!("{len} points exceed this publisher's {}", self.max_points),
            ));
        }
        let mut sample = self
            .port
            .loan_slice(len)
            .map_err(|e| RuntimeError::service(&self.name, "loan", e))?;
        let header = write(sample.payload_mut(), &mut self.stamper);
        *sample.user_header_mut() = header;
        sample
            .send()
            .map_err(|e| RuntimeError::service(&self.name, "send", e))?;
        self.sent.set(self.sent.get() + 1);
        self.wake.notify()?;
        Ok(header)
    }
}

/// Subscriber of fixed-size samples. Every sample passes through the fault layer.
pub struct Subscriber<P: Debug + ZeroCopySend + Copy + Stamped + 'static> {
    name: String,
    port: IoxSubscriber<ipc::Service, P, NoHeader>,
    link: LinkEnd<P>,
}

impl<P: Debug + ZeroCopySend + Copy + Stamped + 'static> Subscriber<P> {
    pub fn new(ctx: &ProcessContext, spec: &ServiceSpec<P>) -> Result<Self, RuntimeError> {
        let service = open_pubsub(ctx, spec)?;
        let port = service
            .subscriber_builder()
            .buffer_size(spec.qos.subscriber_max_buffer_size)
            .history_request(spec.qos.history_size)
            .create()
            .map_err(|e| RuntimeError::service(&spec.name, "create subscriber", e))?;
        Ok(Self {
            name: spec.name.clone(),
            port,
            link: LinkEnd::new(&spec.name, spec.link, &ctx.name, &ctx.network),
        })
    }

    /// The next sample the link delivers at sim time `now_ns`, if any.
    pub fn receive(
        &mut self,
        ctx: &ProcessContext,
        now_ns: u64,
    ) -> Result<Option<P>, RuntimeError> {
        loop {
            if let Some(sample) = self.link.release_due(now_ns) {
                return Ok(Some(sample));
            }
            if let Some(sample) = self.link.admit_early(now_ns, &ctx.network) {
                return Ok(Some(sample));
            }
            let Some(sample) = self
                .port
                .receive()
                .map_err(|e| RuntimeError::service(&self.name, "receive", e))?
            else {
                return Ok(None);
            };
            let payload = *sample.payload();
            if let Some(invalid) = ipc_schema::wire::first_invalid(&payload) {
                self.link
                    .reject_invalid(payload.header(), &invalid, now_ns, &ctx.network);
                continue;
            }
            let bytes = payload.wire_bytes();
            if let Some(delivered) =
                self.link
                    .admit(payload.header(), bytes, payload, now_ns, &ctx.network)
            {
                return Ok(Some(delivered));
            }
        }
    }

    /// Drains everything deliverable and returns the newest sample.
    pub fn latest(&mut self, ctx: &ProcessContext, now_ns: u64) -> Result<Option<P>, RuntimeError> {
        let mut latest = None;
        while let Some(sample) = self.receive(ctx, now_ns)? {
            latest = Some(sample);
        }
        Ok(latest)
    }

    /// This subscriber's counts, over every sender.
    pub fn counts(&self) -> LinkCounts {
        self.link.totals()
    }
}

/// A state stream read as "the newest known": the newest sample delivered so far,
/// kept across ticks that bring none (a pose a ground station steers by).
pub struct Latest<P: Debug + ZeroCopySend + Copy + Stamped + 'static> {
    subscriber: Subscriber<P>,
    last: Option<P>,
}

impl<P: Debug + ZeroCopySend + Copy + Stamped + 'static> Latest<P> {
    pub fn new(ctx: &ProcessContext, spec: &ServiceSpec<P>) -> Result<Self, RuntimeError> {
        Ok(Self {
            subscriber: Subscriber::new(ctx, spec)?,
            last: None,
        })
    }

    /// Takes what was delivered by `now_ns`; the newest sample so far, if any.
    pub fn poll(&mut self, ctx: &ProcessContext, now_ns: u64) -> Result<Option<&P>, RuntimeError> {
        if let Some(sample) = self.subscriber.latest(ctx, now_ns)? {
            self.last = Some(sample);
        }
        Ok(self.last.as_ref())
    }

    /// The subscriber's counts, over every sender.
    pub fn counts(&self) -> LinkCounts {
        self.subscriber.counts()
    }
}

/// The wake-up side of a service: a listener on its paired event service, to attach to
/// a WaitSet so a process sleeps until a publisher of the service has sent.
pub struct Wakeup {
    name: String,
    listener: Listener<ipc::Service>,
}

impl Wakeup {
    pub fn new<P: ?Sized, H>(
        ctx: &ProcessContext,
        spec: &ServiceSpec<P, H>,
    ) -> Result<Self, RuntimeError> {
        let listener = open_event(ctx, spec)?
            .listener_builder()
            .create()
            .map_err(|e| RuntimeError::service(&spec.name, "create listener", e))?;
        Ok(Self {
            name: spec.name.clone(),
            listener,
        })
    }

    pub fn listener(&self) -> &Listener<ipc::Service> {
        &self.listener
    }

    /// Consumes pending notifications (after a WaitSet woke on them; otherwise the
    /// WaitSet would wake again at once).
    pub fn clear(&self) -> Result<(), RuntimeError> {
        self.listener
            .try_wait(|_| {})
            .map(|_| ())
            .map_err(|e| RuntimeError::service(&self.name, "drain notifications", e))
    }
}

/// A received point cloud, still in shared memory.
#[derive(Clone)]
pub struct Cloud(Rc<Sample<ipc::Service, [Point], CloudHeader>>);

impl Cloud {
    pub fn header(&self) -> &CloudHeader {
        self.0.user_header()
    }

    pub fn points(&self) -> &[Point] {
        self.0.payload()
    }
}

/// Subscriber of point clouds (zero-copy: samples are read where the publisher wrote
/// them). A cloud the link delays stays borrowed from shared memory until its
/// release; once the service's borrow limit is reached, further clouds wait in the
/// subscriber's buffer, which drops the oldest when full (counted as overflow), like
/// a receiver out of buffers.
pub struct CloudSubscriber {
    name: String,
    port: IoxSubscriber<ipc::Service, [Point], CloudHeader>,
    link: LinkEnd<Cloud>,
}

impl CloudSubscriber {
    pub fn new(
        ctx: &ProcessContext,
        spec: &ServiceSpec<[Point], CloudHeader>,
    ) -> Result<Self, RuntimeError> {
        let service = open_cloud_service(ctx, spec)?;
        let port = service
            .subscriber_builder()
            .buffer_size(spec.qos.subscriber_max_buffer_size)
            .history_request(spec.qos.history_size)
            .create()
            .map_err(|e| RuntimeError::service(&spec.name, "create subscriber", e))?;
        let link = LinkEnd::new(&spec.name, spec.link, &ctx.name, &ctx.network);
        Ok(Self {
            name: spec.name.clone(),
            port,
            link,
        })
    }

    /// The next cloud the link delivers at sim time `now_ns`, if any.
    pub fn receive(
        &mut self,
        ctx: &ProcessContext,
        now_ns: u64,
    ) -> Result<Option<Cloud>, RuntimeError> {
        loop {
            if let Some(cloud) = self.link.release_due(now_ns) {
                return Ok(Some(cloud));
            }
            if let Some(cloud) = self.link.admit_early(now_ns, &ctx.network) {
                return Ok(Some(cloud));
            }
            let sample = match self.port.receive() {
                Ok(Some(sample)) => sample,
                Ok(None) => return Ok(None),
                Err(ReceiveError::ExceedsMaxBorrows) => return Ok(None),
                Err(e) => return Err(RuntimeError::service(&self.name, "receive", e)),
            };
            let cloud_header = *sample.user_header();
            if let Some(invalid) = ipc_schema::wire::first_invalid(&cloud_header) {
                self.link
                    .reject_invalid(&cloud_header.header, &invalid, now_ns, &ctx.network);
                continue;
            }
            let bytes = (size_of::<CloudHeader>() + size_of_val(sample.payload())) as u64;
            let cloud = Cloud(Rc::new(sample));
            if let Some(cloud) =
                self.link
                    .admit(&cloud_header.header, bytes, cloud, now_ns, &ctx.network)
            {
                return Ok(Some(cloud));
            }
        }
    }

    /// This subscriber's counts, over every sender.
    pub fn counts(&self) -> LinkCounts {
        self.link.totals()
    }
}

/// A service as an observer sees it (the recorder): every sample as it was sent,
/// before any fault layer, counted in no link report, and held only while the
/// observer reads it.
pub struct Tap<
    P: Debug + IceoryxSend + ?Sized + 'static,
    H: Debug + ZeroCopySend + 'static = NoHeader,
> {
    name: String,
    service: PortFactory<ipc::Service, P, H>,
    port: IoxSubscriber<ipc::Service, P, H>,
}

/// A sample a [`Tap`] received.
pub type TapSample<P, H = NoHeader> = Sample<ipc::Service, P, H>;

impl<P: Debug + ZeroCopySend + 'static> Tap<P> {
    pub fn new(ctx: &ProcessContext, spec: &ServiceSpec<P>) -> Result<Self, RuntimeError> {
        Self::subscribe(&spec.name, &spec.qos, open_pubsub(ctx, spec)?)
    }

    /// The next sample sent, still in shared memory.
    pub fn receive(&self) -> Result<Option<TapSample<P>>, RuntimeError> {
        self.port
            .receive()
            .map_err(|e| RuntimeError::service(&self.name, "receive", e))
    }
}

impl Tap<[Point], CloudHeader> {
    pub fn cloud(
        ctx: &ProcessContext,
        spec: &ServiceSpec<[Point], CloudHeader>,
    ) -> Result<Self, RuntimeError> {
        Self::subscribe(&spec.name, &spec.qos, open_cloud_service(ctx, spec)?)
    }

    /// The next cloud sent, still in shared memory.
    pub fn receive(&self) -> Result<Option<TapSample<[Point], CloudHeader>>, RuntimeError> {
        self.port
            .receive()
            .map_err(|e| RuntimeError::service(&self.name, "receive", e))
    }
}

impl<P: Debug + IceoryxSend + ?Sized + 'static, H: Debug + ZeroCopySend + 'static> Tap<P, H> {
    fn subscribe(
        name: &str,
        qos: &Qos,
        service: PortFactory<ipc::Service, P, H>,
    ) -> Result<Self, RuntimeError> {
        let port = service
            .subscriber_builder()
            .buffer_size(qos.subscriber_max_buffer_size)
            .history_request(qos.history_size)
            .create()
            .map_err(|e| RuntimeError::service(name, "create subscriber", e))?;
        Ok(Self {
            name: name.to_owned(),
            service,
            port,
        })
    }

    /// Publishers the service has now (a sample sent before its publisher went
    /// away can still be received).
    pub fn publishers(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }
}

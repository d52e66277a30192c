//! The simulated lab: vehicles, obstacles, fans, the clock and contacts.
//!
//! [`World::advance`] integrates every vehicle with RK4 at the internal step of its
//! [`StepPolicy`] until the end of the tick, holding each vehicle's last command
//! (zero-order hold). After every internal step it resolves and records contacts:
//!
//! * a flying vehicle stands on a *floor*: the ground, the top of an obstacle, or the
//!   top of another vehicle (a drone landing on a UGV's platform) under its centre.
//!   Touching down begins a contact with the touchdown speed (a *hard landing* above
//!   [`WorldConfig::hard_impact_speed`]); lifting off ends it. A vehicle resting on
//!   another one is carried along with it.
//! * every vehicle is a vertical cylinder ([`BodyShape`]); where it penetrates an
//!   obstacle or another vehicle it is pushed out along the contact normal and its
//!   velocity into the surface is removed, and the contact is recorded.
//!
//! Contacts are events (begin/end) drained by the world process: measured, never
//! hidden. The clock is integer nanoseconds. The hot path does not allocate once the
//! contact buffers have grown to the scene's size.

use nalgebra::{Point2, Point3, Vector2, Vector3};
use rand_chacha::ChaCha8Rng;

use crate::geometry::{Body, Cuboid, Cylinder, Scene, Shape, Sphere};
use crate::integrator::{StepPolicy, StepPolicyError, ns_to_s};
use crate::noise;
use crate::vehicles::{
    BodyShape, Command, CommandRejected, Pose, Vehicle, VehicleModel, VehicleState,
};
use crate::wind::{Breeze, Fan, FanParams, wind_at};

/// A vehicle's handle: its index in insertion order (also its [`Body::id`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct VehicleId(pub u32);

/// What a vehicle touches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ContactBody {
    /// The floor plane z = 0.
    Ground,
    /// The obstacle at this index of [`World::obstacles`].
    Obstacle(usize),
    /// Another vehicle.
    Vehicle(VehicleId),
}

/// Whether a contact starts or ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactPhase {
    /// The bodies started touching.
    Begin,
    /// The bodies separated.
    End,
}

/// A contact event, for the world process to publish.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEvent {
    /// Sim time at the end of the internal step where it was detected [ns].
    pub time_ns: u64,
    /// Begin or end.
    pub phase: ContactPhase,
    /// The vehicle (for vehicle–vehicle contacts, the one with the lower id).
    pub vehicle: VehicleId,
    /// What it touches.
    pub other: ContactBody,
    /// Contact point, world frame [m] (at `End`: the last contact point).
    pub position: Vector3<f64>,
    /// Closing speed along the contact normal when the contact began [m/s], ≥ 0.
    pub relative_speed: f64,
    /// True when `relative_speed` exceeds [`WorldConfig::hard_impact_speed`]
    /// (a hard landing or a crash rather than a touch or a rest).
    pub hard: bool,
}

/// Contacts begun, by what was touched: the run's and each vehicle's counts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ContactTally {
    pub total: u64,
    /// Closing speed above the hard-impact speed: crashes, hard landings.
    pub hard: u64,
    pub ground: u64,
    pub obstacle: u64,
    pub vehicle: u64,
}

impl ContactTally {
    /// Counts `event` if it is a contact beginning.
    pub fn record(&mut self, event: &ContactEvent) {
        if event.phase != ContactPhase::Begin {
            return;
        }
        self.total += 1;
        self.hard += u64::from(event.hard);
        match event.other {
            ContactBody::Ground => self.ground += 1,
            ContactBody::Obstacle(_) => self.obstacle += 1,
            ContactBody::Vehicle(_) => self.vehicle += 1,
        }
    }
}

/// World-wide settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldConfig {
    /// Internal integration step.
    pub step: StepPolicy,
    /// Closing speed above which a contact is hard [m/s]. Default 1.0 m/s: a drone's
    /// autopilot lands at 0.3–0.5 m/s; free-falling from 5 cm already gives 1 m/s.
    pub hard_impact_speed: f64,
    /// Gap under which two bodies still count as touching [m]. Default 1 mm.
    pub contact_tolerance: f64,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            step: StepPolicy::default(),
            hard_impact_speed: 1.0,
            contact_tolerance: 1e-3,
        }
    }
}

/// Why a scenario could not be turned into a world.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FromScenarioError {
    /// `physics_hz` gives an internal step the integrator refuses.
    #[error("world.physics_hz: {0}")]
    PhysicsRate(#[from] StepPolicyError),
    /// A parameter override this vehicle's model has no use for.
    #[error("vehicle `{vehicle}`: params.{param} does not apply to this model")]
    ParamNotApplicable {
        /// The vehicle's name.
        vehicle: String,
        /// The override.
        param: &'static str,
    },
}

#[derive(Debug, Clone)]
struct Entry {
    name: String,
    vehicle: Vehicle,
    /// What the vehicle stood on after the last step (flying vehicles only).
    support: Option<ContactBody>,
}

#[derive(Debug, Clone, Copy)]
struct Touch {
    vehicle: VehicleId,
    other: ContactBody,
    position: Vector3<f64>,
    speed: f64,
}

impl Touch {
    /// A contact of `vehicle` with `other`; a vehicle pair is always keyed by its
    /// lower id, whichever of the two rests on or runs into the other.
    fn new(vehicle: VehicleId, other: ContactBody, position: Vector3<f64>, speed: f64) -> Self {
        let (vehicle, other) = canonical(vehicle, other);
        Self {
            vehicle,
            other,
            position,
            speed,
        }
    }

    fn key(&self) -> (VehicleId, ContactBody) {
        (self.vehicle, self.other)
    }
}

fn canonical(vehicle: VehicleId, other: ContactBody) -> (VehicleId, ContactBody) {
    match other {
        ContactBody::Vehicle(j) if j < vehicle => (j, ContactBody::Vehicle(vehicle)),
        _ => (vehicle, other),
    }
}

/// Penetration of a vehicle's cylinder into another solid.
struct Overlap {
    /// > 0 when penetrating, ≤ 0 is (a bound on) the gap.
    depth: f64,
    /// Unit normal pointing out of the other solid, towards the vehicle.
    normal: Vector3<f64>,
    point: Vector3<f64>,
}

/// The simulated lab.
#[derive(Debug, Clone)]
pub struct World {
    config: WorldConfig,
    now_ns: u64,
    vehicles: Vec<Entry>,
    obstacles: Vec<Shape>,
    bodies: Vec<Body>,
    fans: Vec<Fan>,
    breeze: Option<Breeze>,
    active: Vec<Touch>,
    scratch: Vec<Touch>,
    before: Vec<(Vector3<f64>, f64)>,
    events: Vec<ContactEvent>,
}

impl World {
    /// An empty world at t = 0.
    pub fn new(config: WorldConfig) -> Self {
        Self {
            config,
            now_ns: 0,
            vehicles: Vec::new(),
            obstacles: Vec::new(),
            bodies: Vec::new(),
            fans: Vec::new(),
            breeze: None,
            active: Vec::new(),
            scratch: Vec::new(),
            before: Vec::new(),
            events: Vec::new(),
        }
    }

    /// The world a scenario describes: its physics rate, obstacles, fans (turbulence
    /// streams `wind/fan-<index>` of `seed`) and vehicles in file order.
    pub fn from_scenario(scn: &scenario::Scenario, seed: u64) -> Result<Self, FromScenarioError> {
        let w = &scn.world;
        let step_ns = 1_000_000_000 / u64::from(w.physics_hz.max(1));
        let mut world = Self::new(WorldConfig {
            step: StepPolicy::new(step_ns)?,
            ..WorldConfig::default()
        });
        for o in &w.obstacles {
            world.add_obstacle(obstacle_shape(o));
        }
        for (k, f) in w.fans.iter().enumerate() {
            let [x, y, z] = f.position;
            let params = FanParams {
                diameter: f.diameter,
                outlet_speed: f.outlet_speed,
                turbulence_intensity: f.turbulence_intensity,
                ..FanParams::polaris_psf40(Vector3::new(x, y, z), f.direction_deg.to_radians())
            };
            world.add_fan(params, noise::stream(seed, &format!("wind/fan-{k}")));
        }
        if let Some(wind) = &w.wind {
            let [x, y] = wind.mean_mps;
            world.set_breeze(Breeze::new(
                Vector3::new(x, y, 0.0),
                wind.gust_sigma_mps,
                wind.gust_tau_s,
                noise::stream(seed, "wind/outdoor"),
            ));
        }
        for v in &scn.vehicles {
            let [x, y, z] = v.initial.position;
            let pose = Pose {
                position: Vector3::new(x, y, z),
                yaw: v.initial.yaw_deg.to_radians(),
            };
            world.add_vehicle(&v.name, vehicle_model(v, w.gravity)?, pose);
        }
        Ok(world)
    }

    /// The settings.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// Sim time [ns].
    pub fn now_ns(&self) -> u64 {
        self.now_ns
    }

    /// Adds a vehicle at rest at `pose`.
    pub fn add_vehicle(&mut self, name: &str, model: VehicleModel, pose: Pose) -> VehicleId {
        let id = VehicleId(u32::try_from(self.vehicles.len()).expect("fewer than 2³² vehicles"));
        self.vehicles.push(Entry {
            name: name.to_owned(),
            vehicle: Vehicle::new(model, pose),
            support: None,
        });
        self.bodies.push(Body {
            id: id.0,
            shape: Shape::Sphere(Sphere::new(Point3::origin(), 1.0)),
        });
        self.before.push((Vector3::zeros(), 0.0));
        self.refresh_body(id.0 as usize);
        id
    }

    /// Adds a static obstacle (a [`Shape::Ground`] is ignored: the floor is built in).
    pub fn add_obstacle(&mut self, shape: Shape) -> usize {
        self.obstacles.push(shape);
        self.obstacles.len() - 1
    }

    /// Adds a fan with its turbulence stream.
    pub fn add_fan(&mut self, params: FanParams, rng: ChaCha8Rng) {
        self.fans.push(Fan::new(params, rng));
    }

    /// The id of the vehicle called `name`.
    pub fn vehicle_id(&self, name: &str) -> Option<VehicleId> {
        self.vehicles
            .iter()
            .position(|e| e.name == name)
            .map(|i| VehicleId(i as u32))
    }

    /// Every vehicle's id and name, in insertion order.
    pub fn vehicle_names(&self) -> impl Iterator<Item = (VehicleId, &str)> {
        self.vehicles
            .iter()
            .enumerate()
            .map(|(i, e)| (VehicleId(i as u32), e.name.as_str()))
    }

    /// The vehicle `id`.
    pub fn vehicle(&self, id: VehicleId) -> Option<&Vehicle> {
        self.vehicles.get(id.0 as usize).map(|e| &e.vehicle)
    }

    /// The kinematic truth of vehicle `id`.
    pub fn vehicle_state(&self, id: VehicleId) -> Option<VehicleState> {
        self.vehicle(id).map(Vehicle::state)
    }

    /// How many commands vehicle `id` refused.
    pub fn rejected_commands(&self, id: VehicleId) -> Option<u64> {
        self.vehicle(id).map(Vehicle::rejected_commands)
    }

    /// Holds `cmd` for vehicle `id` from now on (zero-order hold across ticks).
    pub fn apply_command(&mut self, id: VehicleId, cmd: Command) -> Result<(), CommandRejected> {
        self.vehicles
            .get_mut(id.0 as usize)
            .ok_or(CommandRejected::UnknownVehicle(id.0 as usize))?
            .vehicle
            .apply_command(cmd)
    }

    /// The static obstacles.
    pub fn obstacles(&self) -> &[Shape] {
        &self.obstacles
    }

    /// The vehicles' collision cylinders (ids are [`VehicleId`]s), as of `now_ns`.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// Obstacles and vehicles, for ray-casting sensors.
    pub fn scene(&self) -> Scene<'_> {
        Scene::new(&self.obstacles, &self.bodies)
    }

    /// The fans.
    pub fn fans(&self) -> &[Fan] {
        &self.fans
    }

    /// Sets the outdoor wind (none by default).
    pub fn set_breeze(&mut self, breeze: Breeze) {
        self.breeze = Some(breeze);
    }

    /// The wind velocity at `p` now [m/s]: the fans' jets and the outdoor wind.
    pub fn wind_at(&self, p: &Vector3<f64>) -> Vector3<f64> {
        wind_at(&self.fans, p)
            + self
                .breeze
                .as_ref()
                .map_or_else(Vector3::zeros, Breeze::velocity)
    }

    /// The contact events recorded since the last drain, in time order.
    pub fn drain_contacts(&mut self) -> impl Iterator<Item = ContactEvent> + '_ {
        self.events.drain(..)
    }

    /// Advances the clock by `tick_ns`, integrating at the internal step with every
    /// vehicle's held command.
    pub fn advance(&mut self, tick_ns: u64) {
        let start = self.now_ns;
        let policy = self.config.step;
        for (t0, t1) in policy.substeps(start, tick_ns) {
            self.substep(ns_to_s(t1 - t0), t1);
        }
        self.now_ns = start + tick_ns;
        for i in 0..self.vehicles.len() {
            self.refresh_body(i);
        }
    }

    fn substep(&mut self, h: f64, t_end: u64) {
        for (b, e) in self.before.iter_mut().zip(&self.vehicles) {
            let s = e.vehicle.state();
            *b = (s.position, s.roll_pitch_yaw().2);
        }
        for i in 0..self.vehicles.len() {
            let (floor, support) = self.floor_under(i);
            let Self {
                vehicles,
                fans,
                breeze,
                ..
            } = self;
            let outdoor = breeze
                .as_ref()
                .map_or_else(Vector3::zeros, Breeze::velocity);
            let entry = &mut vehicles[i];
            let impact = entry
                .vehicle
                .step(h, floor, &|p| wind_at(fans, p) + outdoor);
            let aerial = entry.vehicle.model().is_aerial();
            let landed = aerial && entry.vehicle.on_floor();
            let was = entry.support;
            entry.support = landed.then_some(support);
            if let (true, Some(speed)) = (landed, impact.or((was != entry.support).then_some(0.0)))
            {
                self.record_floor_speed(i, support, speed);
            }
        }
        self.carry_riders();
        for fan in &mut self.fans {
            fan.advance(h);
        }
        if let Some(breeze) = &mut self.breeze {
            breeze.advance(h);
        }
        self.detect_contacts();
        self.emit_transitions(t_end);
    }

    /// Remembers the touchdown speed until the contact list is rebuilt.
    fn record_floor_speed(&mut self, i: usize, support: ContactBody, speed: f64) {
        let p = self.vehicles[i].vehicle.state().position;
        self.scratch
            .push(Touch::new(VehicleId(i as u32), support, p, speed));
    }

    /// The highest floor under vehicle `i`'s centre, not above its bottom.
    fn floor_under(&self, i: usize) -> (f64, ContactBody) {
        let p = self.vehicles[i].vehicle.state().position;
        let reach = p.z + self.config.contact_tolerance;
        let mut best = (0.0, ContactBody::Ground);
        for (k, o) in self.obstacles.iter().enumerate() {
            if let Some(top) = top_over(o, &p.xy())
                && top <= reach
                && top > best.0
            {
                best = (top, ContactBody::Obstacle(k));
            }
        }
        for (j, e) in self.vehicles.iter().enumerate() {
            let q = e.vehicle.state().position;
            let shape = e.vehicle.shape();
            let top = q.z + shape.height;
            if j != i && (p.xy() - q.xy()).norm() <= shape.radius && top <= reach && top > best.0 {
                best = (top, ContactBody::Vehicle(VehicleId(j as u32)));
            }
        }
        best
    }

    /// Moves vehicles resting on another vehicle with it.
    fn carry_riders(&mut self) {
        for i in 0..self.vehicles.len() {
            let Some(ContactBody::Vehicle(VehicleId(j))) = self.vehicles[i].support else {
                continue;
            };
            let j = j as usize;
            let now = self.vehicles[j].vehicle.state();
            let (p0, yaw0) = self.before[j];
            let translation = now.position - p0;
            let turn = now.roll_pitch_yaw().2 - yaw0;
            let yaw = turn.sin().atan2(turn.cos());
            self.vehicles[i].vehicle.carry(&translation, yaw, &p0);
        }
    }

    /// Rebuilds the list of current contacts, pushing penetrating bodies apart.
    /// `scratch` already holds this step's touchdowns (with their speeds).
    fn detect_contacts(&mut self) {
        let tol = self.config.contact_tolerance;
        // Floor contacts still standing from earlier steps keep their begin speed.
        for (i, e) in self.vehicles.iter().enumerate() {
            let id = VehicleId(i as u32);
            if let Some(support) = e.support {
                let key = canonical(id, support);
                if !self.scratch.iter().any(|t| t.key() == key) {
                    let speed = self
                        .active
                        .iter()
                        .find(|t| t.key() == key)
                        .map_or(0.0, |t| t.speed);
                    let position = e.vehicle.state().position;
                    self.scratch.push(Touch::new(id, support, position, speed));
                }
            }
        }
        for i in 0..self.vehicles.len() {
            for k in 0..self.obstacles.len() {
                if self.vehicles[i].support == Some(ContactBody::Obstacle(k)) {
                    continue;
                }
                let e = &self.vehicles[i];
                let s = e.vehicle.state();
                let Some(o) = obstacle_overlap(&s.position, &e.vehicle.shape(), &self.obstacles[k])
                else {
                    continue;
                };
                if o.depth > -tol {
                    let speed = (-s.linear_velocity.dot(&o.normal)).max(0.0);
                    if o.depth > 0.0 {
                        self.vehicles[i].vehicle.push_out(&o.normal, o.depth);
                    }
                    self.touch(i, ContactBody::Obstacle(k), o.point, speed);
                }
            }
            for j in i + 1..self.vehicles.len() {
                let (a, b) = (&self.vehicles[i], &self.vehicles[j]);
                let (ja, ib) = (VehicleId(j as u32), VehicleId(i as u32));
                if a.support == Some(ContactBody::Vehicle(ja))
                    || b.support == Some(ContactBody::Vehicle(ib))
                {
                    continue;
                }
                let (sa, sb) = (a.vehicle.state(), b.vehicle.state());
                let o = cylinder_overlap(
                    &sa.position,
                    &a.vehicle.shape(),
                    &sb.position,
                    &b.vehicle.shape(),
                );
                if o.depth > -tol {
                    let speed =
                        (-(sa.linear_velocity - sb.linear_velocity).dot(&o.normal)).max(0.0);
                    if o.depth > 0.0 {
                        self.vehicles[i].vehicle.push_out(&o.normal, 0.5 * o.depth);
                        self.vehicles[j].vehicle.push_out(&-o.normal, 0.5 * o.depth);
                    }
                    self.touch(i, ContactBody::Vehicle(ja), o.point, speed);
                }
            }
        }
    }

    fn touch(&mut self, i: usize, other: ContactBody, position: Vector3<f64>, speed: f64) {
        let touch = Touch::new(VehicleId(i as u32), other, position, speed);
        // A continuing contact keeps the closing speed it began with.
        let speed = self
            .active
            .iter()
            .find(|t| t.key() == touch.key())
            .map_or(speed, |t| t.speed);
        self.scratch.push(Touch { speed, ..touch });
    }

    /// Compares the new contact list with the previous one and records the changes.
    fn emit_transitions(&mut self, time_ns: u64) {
        self.scratch.sort_unstable_by_key(Touch::key);
        let hard = self.config.hard_impact_speed;
        let event = |t: &Touch, phase| ContactEvent {
            time_ns,
            phase,
            vehicle: t.vehicle,
            other: t.other,
            position: t.position,
            relative_speed: t.speed,
            hard: t.speed > hard,
        };
        let (mut a, mut n) = (0, 0);
        while a < self.active.len() || n < self.scratch.len() {
            let old = self.active.get(a);
            let new = self.scratch.get(n);
            match (old, new) {
                (Some(o), Some(c)) if o.key() == c.key() => {
                    a += 1;
                    n += 1;
                }
                (Some(o), Some(c)) if o.key() < c.key() => {
                    self.events.push(event(o, ContactPhase::End));
                    a += 1;
                }
                (Some(o), None) => {
                    self.events.push(event(o, ContactPhase::End));
                    a += 1;
                }
                (_, Some(c)) => {
                    self.events.push(event(c, ContactPhase::Begin));
                    n += 1;
                }
                (None, None) => unreachable!("loop condition"),
            }
        }
        std::mem::swap(&mut self.active, &mut self.scratch);
        self.scratch.clear();
    }

    fn refresh_body(&mut self, i: usize) {
        let v = &self.vehicles[i].vehicle;
        let p = v.state().position;
        let shape = v.shape();
        self.bodies[i].shape = Shape::Cylinder(Cylinder::new(
            Point2::new(p.x, p.y),
            shape.radius,
            p.z,
            p.z + shape.height,
        ));
    }
}

/// The geometry of a scenario obstacle.
fn obstacle_shape(o: &scenario::Obstacle) -> Shape {
    use scenario::Obstacle as O;
    match *o {
        O::Box {
            center: [x, y, z],
            size: [sx, sy, sz],
            yaw_deg,
        } => Shape::Cuboid(Cuboid::new(
            Point3::new(x, y, z),
            Vector3::new(sx, sy, sz) / 2.0,
            yaw_deg.to_radians(),
        )),
        O::Cylinder {
            base: [x, y],
            radius,
            height,
        } => Shape::Cylinder(Cylinder::new(Point2::new(x, y), radius, 0.0, height)),
        O::Wall {
            from: [x0, y0],
            to: [x1, y1],
            height,
            thickness,
        } => Shape::Cuboid(Cuboid::wall(
            Point2::new(x0, y0),
            Point2::new(x1, y1),
            thickness,
            height,
        )),
        O::Sphere {
            center: [x, y, z],
            radius,
        } => Shape::Sphere(Sphere::new(Point3::new(x, y, z), radius)),
    }
}

/// The physics model of a scenario vehicle, with its overrides.
fn vehicle_model(v: &scenario::Vehicle, gravity: f64) -> Result<VehicleModel, FromScenarioError> {
    use scenario::VehicleModel as M;
    let reject = |param| FromScenarioError::ParamNotApplicable {
        vehicle: v.name.clone(),
        param,
    };
    let p = &v.params;
    let mut model = match v.model {
        M::Qdrone => VehicleModel::qdrone(),
        M::X550 => VehicleModel::QDrone(crate::vehicles::QDroneParams::x550()),
        M::Bebop => VehicleModel::bebop2(),
        M::Qbot2e => VehicleModel::qbot2e(),
        M::Pioneer3dx => VehicleModel::pioneer3dx(),
    };
    match &mut model {
        VehicleModel::QDrone(q) => {
            q.gravity = gravity;
            q.mass = p.mass.unwrap_or(q.mass);
            q.inertia = p.inertia.map_or(q.inertia, Vector3::from);
            if p.max_speed.is_some() {
                return Err(reject("max_speed"));
            }
        }
        VehicleModel::Bebop(b) => {
            b.max_horizontal_speed = p.max_speed.unwrap_or(b.max_horizontal_speed);
            if let Some(tau) = p.horizontal_time_constant_s {
                b.set_horizontal_time_constant(tau);
            }
        }
        VehicleModel::DiffDrive(d) => {
            d.max_wheel_speed = p.max_speed.unwrap_or(d.max_wheel_speed);
        }
    }
    if p.horizontal_time_constant_s.is_some() && !matches!(model, VehicleModel::Bebop(_)) {
        return Err(reject("horizontal_time_constant_s"));
    }
    if !matches!(model, VehicleModel::QDrone(_)) {
        if p.mass.is_some() {
            return Err(reject("mass"));
        }
        if p.inertia.is_some() {
            return Err(reject("inertia"));
        }
    }
    Ok(model)
}

/// Height of the top surface of `o` above the horizontal point `xy`, if any.
fn top_over(o: &Shape, xy: &Vector2<f64>) -> Option<f64> {
    match o {
        Shape::Cuboid(b) => {
            let (local, he) = cuboid_local(b, xy);
            (local.x.abs() <= he.x && local.y.abs() <= he.y).then(|| b.center().z + he.z)
        }
        Shape::Cylinder(c) => ((xy - c.axis.coords).norm() <= c.radius).then_some(c.z_max),
        Shape::Sphere(s) => {
            let d2 = (xy - s.center.xy().coords).norm_squared();
            (d2 <= s.radius * s.radius).then(|| s.center.z + (s.radius * s.radius - d2).sqrt())
        }
        Shape::Ground => None,
    }
}

/// `xy` in the box's horizontal frame, and the box's half extents.
fn cuboid_local(b: &Cuboid, xy: &Vector2<f64>) -> (Vector2<f64>, Vector3<f64>) {
    let (sin, cos) = b.yaw_sin_cos();
    let d = xy - b.center().xy().coords;
    (
        Vector2::new(cos * d.x + sin * d.y, -sin * d.x + cos * d.y),
        b.half_extents(),
    )
}

/// A horizontal footprint of an extruded solid.
enum Footprint<'a> {
    Circle(Vector2<f64>, f64),
    Rect(&'a Cuboid),
}

/// Overlap of a vehicle cylinder (bottom centre `p`) with a vertical extrusion of
/// `footprint` between `z0` and `z1`: the smaller of the horizontal and vertical
/// penetrations decides the normal.
fn extrusion_overlap(
    p: &Vector3<f64>,
    body: &BodyShape,
    footprint: Footprint,
    z0: f64,
    z1: f64,
) -> Overlap {
    let c = p.xy();
    // Horizontal: circle of radius r against the footprint.
    let (dh, nh, q) = match footprint {
        Footprint::Circle(centre, radius) => {
            let d = c - centre;
            let len = d.norm();
            let n = if len > 0.0 { d / len } else { Vector2::x() };
            (body.radius + radius - len, n, centre + n * radius)
        }
        Footprint::Rect(b) => {
            let (local, he) = cuboid_local(b, &c);
            let clamped = Vector2::new(local.x.clamp(-he.x, he.x), local.y.clamp(-he.y, he.y));
            let d = local - clamped;
            let len = d.norm();
            let (depth, n_local, q_local) = if len > 0.0 {
                (body.radius - len, d / len, clamped)
            } else {
                // Centre inside the footprint: leave through the nearest side.
                let (gx, gy) = (he.x - local.x.abs(), he.y - local.y.abs());
                if gx < gy {
                    let s = local.x.signum();
                    (
                        body.radius + gx,
                        Vector2::new(s, 0.0),
                        Vector2::new(s * he.x, local.y),
                    )
                } else {
                    let s = local.y.signum();
                    (
                        body.radius + gy,
                        Vector2::new(0.0, s),
                        Vector2::new(local.x, s * he.y),
                    )
                }
            };
            let (sin, cos) = b.yaw_sin_cos();
            let rot = |v: Vector2<f64>| Vector2::new(cos * v.x - sin * v.y, sin * v.x + cos * v.y);
            (depth, rot(n_local), b.center().xy().coords + rot(q_local))
        }
    };
    // Vertical: push up onto the top, or down under the bottom.
    let (bottom, top) = (p.z, p.z + body.height);
    let (up, down) = (z1 - bottom, top - z0);
    let dv = up.min(down);
    if dh <= dv {
        let z = 0.5 * (bottom.max(z0) + top.min(z1));
        Overlap {
            depth: dh.min(dv),
            normal: Vector3::new(nh.x, nh.y, 0.0),
            point: Vector3::new(q.x, q.y, z),
        }
    } else {
        let (normal, z) = if up <= down {
            (Vector3::z(), z1)
        } else {
            (-Vector3::z(), z0)
        };
        Overlap {
            depth: dv,
            normal,
            point: Vector3::new(c.x, c.y, z),
        }
    }
}

/// Overlap of a vehicle cylinder with an obstacle (`None` for the ground plane).
fn obstacle_overlap(p: &Vector3<f64>, body: &BodyShape, o: &Shape) -> Option<Overlap> {
    match o {
        Shape::Cuboid(b) => {
            let (cz, hz) = (b.center().z, b.half_extents().z);
            Some(extrusion_overlap(
                p,
                body,
                Footprint::Rect(b),
                cz - hz,
                cz + hz,
            ))
        }
        Shape::Cylinder(c) => Some(extrusion_overlap(
            p,
            body,
            Footprint::Circle(c.axis.coords, c.radius),
            c.z_min,
            c.z_max,
        )),
        Shape::Sphere(s) => {
            // Nearest point of the solid cylinder to the sphere's centre.
            let c = s.center.coords;
            let d = c.xy() - p.xy();
            let len = d.norm();
            let radial = if len > body.radius {
                d * (body.radius / len)
            } else {
                d
            };
            let q = Vector3::new(
                p.x + radial.x,
                p.y + radial.y,
                c.z.clamp(p.z, p.z + body.height),
            );
            let gap = q - c;
            let dist = gap.norm();
            let normal = if dist > 0.0 { gap / dist } else { Vector3::z() };
            Some(Overlap {
                depth: s.radius - dist,
                normal,
                point: c + normal * s.radius,
            })
        }
        Shape::Ground => None,
    }
}

/// Overlap of vehicle cylinder `a` with vehicle cylinder `b` (normal towards `a`).
fn cylinder_overlap(pa: &Vector3<f64>, a: &BodyShape, pb: &Vector3<f64>, b: &BodyShape) -> Overlap {
    extrusion_overlap(
        pa,
        a,
        Footprint::Circle(pb.xy(), b.radius),
        pb.z,
        pb.z + b.height,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicles::{DiffDriveParams, GRAVITY};

    fn pose(x: f64, y: f64, z: f64) -> Pose {
        Pose {
            position: Vector3::new(x, y, z),
            yaw: 0.0,
        }
    }

    fn run(world: &mut World, seconds: f64) {
        for _ in 0..(seconds * 100.0).round() as u32 {
            world.advance(10_000_000);
        }
    }

    fn begins(events: &[ContactEvent]) -> Vec<&ContactEvent> {
        events
            .iter()
            .filter(|e| e.phase == ContactPhase::Begin)
            .collect()
    }

    #[test]
    fn the_clock_counts_exact_integer_nanoseconds() {
        let mut w = World::new(WorldConfig::default());
        for _ in 0..3 {
            w.advance(3_333_333);
        }
        assert_eq!(w.now_ns(), 9_999_999);
        for _ in 0..100_000 {
            w.advance(10_000_000);
        }
        assert_eq!(w.now_ns(), 9_999_999 + 1_000_000_000_000);
    }

    #[test]
    fn a_ugv_driving_into_a_wall_reports_the_contact_and_is_stopped_by_it() {
        let mut w = World::new(WorldConfig::default());
        let wall = w.add_obstacle(Shape::Cuboid(Cuboid::wall(
            Point2::new(1.0, -1.0),
            Point2::new(1.0, 1.0),
            0.1,
            0.5,
        )));
        let ugv = w.add_vehicle("qbot", VehicleModel::qbot2e(), pose(0.0, 0.0, 0.0));
        w.apply_command(ugv, Command::Unicycle { v: 0.5, omega: 0.0 })
            .unwrap();
        run(&mut w, 5.0);
        let events: Vec<_> = w.drain_contacts().collect();
        let b = begins(&events);
        assert_eq!(b.len(), 1, "{events:?}");
        assert_eq!(b[0].other, ContactBody::Obstacle(wall));
        assert!((b[0].relative_speed - 0.5).abs() < 0.01, "{:?}", b[0]);
        assert!(!b[0].hard);
        assert!((b[0].position.x - 0.95).abs() < 1e-6);
        // Pressed against the wall, never through it.
        let x = w.vehicle_state(ugv).unwrap().position.x;
        let r = DiffDriveParams::qbot2e().shape.radius;
        assert!((x - (0.95 - r)).abs() < 1e-6, "x = {x}");
    }

    #[test]
    fn a_drone_dropped_from_a_metre_reports_a_hard_landing_on_the_ground() {
        let mut w = World::new(WorldConfig::default());
        let d = w.add_vehicle("qdrone", VehicleModel::qdrone(), pose(0.5, 0.0, 1.0));
        run(&mut w, 1.0);
        let events: Vec<_> = w.drain_contacts().collect();
        assert_eq!(events.len(), 1, "{events:?}");
        let e = events[0];
        assert_eq!(
            (e.vehicle, e.other, e.phase),
            (d, ContactBody::Ground, ContactPhase::Begin)
        );
        // √(2 g · 1 m) ≈ 4.43 m/s, slightly less with rotor drag.
        assert!((4.2..4.43).contains(&e.relative_speed), "{e:?}");
        assert!(e.hard);
        assert!(e.time_ns > 400_000_000 && e.time_ns < 460_000_000);
        assert_eq!(
            w.vehicle_state(d).unwrap().position,
            Vector3::new(0.5, 0.0, 0.0)
        );
    }

    #[test]
    fn a_drone_resting_on_the_ground_reports_a_soft_contact_then_its_lift_off() {
        let mut w = World::new(WorldConfig::default());
        let d = w.add_vehicle("qdrone", VehicleModel::qdrone(), pose(0.0, 0.0, 0.0));
        w.advance(10_000_000);
        let first: Vec<_> = w.drain_contacts().collect();
        assert_eq!(first.len(), 1);
        assert_eq!(first[0].other, ContactBody::Ground);
        assert!(first[0].relative_speed == 0.0 && !first[0].hard);
        let thrust = 1.3 * 1.121 * GRAVITY;
        w.apply_command(
            d,
            Command::ThrustTorque {
                thrust,
                torque: Vector3::zeros(),
            },
        )
        .unwrap();
        run(&mut w, 1.0);
        let events: Vec<_> = w.drain_contacts().collect();
        assert_eq!(events.len(), 1, "{events:?}");
        assert_eq!(events[0].phase, ContactPhase::End);
        assert!(w.vehicle_state(d).unwrap().position.z > 0.5);
    }

    #[test]
    fn two_ugvs_meeting_head_on_touch_and_do_not_interpenetrate() {
        let mut w = World::new(WorldConfig::default());
        let a = w.add_vehicle("a", VehicleModel::qbot2e(), pose(0.0, 0.0, 0.0));
        let b = w.add_vehicle(
            "b",
            VehicleModel::qbot2e(),
            Pose {
                position: Vector3::new(2.0, 0.0, 0.0),
                yaw: std::f64::consts::PI,
            },
        );
        for id in [a, b] {
            w.apply_command(id, Command::Unicycle { v: 0.4, omega: 0.0 })
                .unwrap();
        }
        run(&mut w, 5.0);
        let events: Vec<_> = w.drain_contacts().collect();
        let bg = begins(&events);
        assert_eq!(bg.len(), 1, "{events:?}");
        assert_eq!((bg[0].vehicle, bg[0].other), (a, ContactBody::Vehicle(b)));
        assert!((bg[0].relative_speed - 0.8).abs() < 0.02, "{:?}", bg[0]);
        let gap = w.vehicle_state(b).unwrap().position.x - w.vehicle_state(a).unwrap().position.x;
        assert!((gap - 0.35).abs() < 1e-6, "gap {gap}");
    }

    #[test]
    fn a_bebop_landing_on_a_pioneer_rests_on_its_top_and_rides_along() {
        let mut w = World::new(WorldConfig::default());
        let ugv = w.add_vehicle("p3dx", VehicleModel::pioneer3dx(), pose(0.0, 0.0, 0.0));
        let uav = w.add_vehicle("bebop", VehicleModel::bebop2(), pose(0.0, 0.0, 0.75));
        let descend = Command::Velocity {
            linear: Vector3::new(0.0, 0.0, -0.3),
            yaw_rate: 0.0,
        };
        w.apply_command(uav, descend).unwrap();
        run(&mut w, 4.0);
        let events: Vec<_> = w.drain_contacts().collect();
        let b = begins(&events);
        assert_eq!(b.len(), 1, "{events:?}");
        assert_eq!((b[0].vehicle, b[0].other), (ugv, ContactBody::Vehicle(uav)));
        assert!((b[0].relative_speed - 0.3).abs() < 0.01 && !b[0].hard);
        let top = 0.237;
        assert!((w.vehicle_state(uav).unwrap().position.z - top).abs() < 1e-12);
        // Motors idle on the platform, the Pioneer drives off with it.
        w.apply_command(
            uav,
            Command::Velocity {
                linear: Vector3::zeros(),
                yaw_rate: 0.0,
            },
        )
        .unwrap();
        w.apply_command(ugv, Command::Unicycle { v: 0.3, omega: 0.2 })
            .unwrap();
        run(&mut w, 3.0);
        let (p, q) = (w.vehicle_state(ugv).unwrap(), w.vehicle_state(uav).unwrap());
        assert!(p.position.x > 0.5);
        assert!((q.position - Vector3::new(p.position.x, p.position.y, top)).norm() < 1e-9);
        assert!((q.roll_pitch_yaw().2 - p.roll_pitch_yaw().2).abs() < 1e-9);
        assert!(w.drain_contacts().next().is_none());
    }

    #[test]
    fn a_drone_flying_into_a_tree_trunk_is_pushed_out_and_reported() {
        let mut w = World::new(WorldConfig::default());
        let tree = w.add_obstacle(Shape::Cylinder(Cylinder::new(
            Point2::new(2.0, 0.0),
            0.1,
            0.0,
            3.0,
        )));
        let d = w.add_vehicle("bebop", VehicleModel::bebop2(), pose(0.0, 0.0, 1.0));
        w.apply_command(
            d,
            Command::Velocity {
                linear: Vector3::new(2.0, 0.0, 0.0),
                yaw_rate: 0.0,
            },
        )
        .unwrap();
        run(&mut w, 10.0);
        let events: Vec<_> = w.drain_contacts().collect();
        let b = begins(&events);
        assert_eq!(b.len(), 1, "{events:?}");
        assert_eq!(b[0].other, ContactBody::Obstacle(tree));
        let x = w.vehicle_state(d).unwrap().position.x;
        assert!((x - (2.0 - 0.1 - 0.2)).abs() < 1e-6, "x = {x}");
    }

    #[test]
    fn commands_go_through_the_world_and_bad_ones_are_counted() {
        let mut w = World::new(WorldConfig::default());
        let ugv = w.add_vehicle("qbot", VehicleModel::qbot2e(), pose(0.0, 0.0, 0.0));
        assert!(matches!(
            w.apply_command(
                ugv,
                Command::Unicycle {
                    v: f64::NAN,
                    omega: 0.0
                }
            ),
            Err(CommandRejected::NonFinite(_))
        ));
        assert_eq!(
            w.apply_command(VehicleId(7), Command::Unicycle { v: 0.0, omega: 0.0 }),
            Err(CommandRejected::UnknownVehicle(7))
        );
        assert_eq!(w.rejected_commands(ugv), Some(1));
        assert_eq!(w.vehicle_id("qbot"), Some(ugv));
        assert_eq!(w.vehicle_id("nobody"), None);
    }

    #[test]
    fn bodies_follow_the_vehicles_for_the_sensors() {
        let mut w = World::new(WorldConfig::default());
        let d = w.add_vehicle("bebop", VehicleModel::bebop2(), pose(1.0, 2.0, 1.0));
        w.advance(10_000_000);
        let Shape::Cylinder(c) = w.bodies()[d.0 as usize].shape else {
            panic!("vehicle bodies are cylinders");
        };
        assert_eq!(c.axis, Point2::new(1.0, 2.0));
        assert!((c.z_min - 1.0).abs() < 1e-12 && (c.z_max - 1.09).abs() < 1e-12);
    }

    const SCENARIO: &str = r#"
        name = "fan"
        seed = 3
        duration_s = 5.0
        [world]
        physics_hz = 2000
        bounds = { min = [-3.0, -2.0, 0.0], max = [3.0, 2.0, 3.0] }
        [[world.obstacles]]
        kind = "box"
        center = [1.5, 0.0, 0.25]
        size = [0.5, 0.5, 0.5]
        [[world.fans]]
        position = [-1.0, 0.0, 1.0]
        direction_deg = 0.0
        [[vehicles]]
        name = "qdrone"
        model = "qdrone"
        initial = { position = [0.0, 0.0, 1.0] }
        [[vehicles]]
        name = "qbot"
        model = "qbot2e"
        initial = { position = [-1.0, 1.0, 0.0], yaw_deg = 90.0 }
        params = { max_speed = 0.5 }
    "#;

    #[test]
    fn from_scenario_builds_obstacles_fans_and_vehicles() {
        let scn = scenario::Scenario::from_str(SCENARIO, "test.toml").expect("valid scenario");
        let w = World::from_scenario(&scn, scn.seed).unwrap();
        assert_eq!(w.config().step.internal_step_ns(), 500_000);
        assert_eq!(w.obstacles().len(), 1);
        assert_eq!(w.fans().len(), 1);
        let v = w.wind_at(&Vector3::new(0.0, 0.0, 1.0));
        assert!(v.x > 2.0, "wind {v}");
        let q = w.vehicle_id("qbot").unwrap();
        assert!(
            (w.vehicle_state(q).unwrap().roll_pitch_yaw().2 - std::f64::consts::FRAC_PI_2).abs()
                < 1e-12
        );
        let VehicleModel::DiffDrive(p) = w.vehicle(q).unwrap().model() else {
            panic!("qbot is a differential drive");
        };
        assert_eq!(p.max_wheel_speed, 0.5);
    }

    #[test]
    fn a_scenario_giving_a_mass_to_a_ground_robot_is_refused() {
        let text = SCENARIO.replace("max_speed = 0.5", "mass = 3.0");
        let at = "test.toml:23:27: vehicles[1].params.mass: does not apply to the Qbot2e model";
        let refused = scenario::Scenario::from_str(&text, "test.toml").unwrap_err();
        assert_eq!(refused.to_string(), at);
        // The world refuses it too, should validation be bypassed.
        let mut scn = scenario::Scenario::from_str(SCENARIO, "test.toml").expect("valid scenario");
        scn.vehicles[1].params.mass = Some(3.0);
        assert_eq!(
            World::from_scenario(&scn, 0).unwrap_err(),
            FromScenarioError::ParamNotApplicable {
                vehicle: "qbot".into(),
                param: "mass"
            }
        );
    }

    #[test]
    fn the_same_seed_replays_the_same_gusty_flight() {
        let scn = scenario::Scenario::from_str(SCENARIO, "test.toml").unwrap();
        let fly = |seed| {
            let mut w = World::from_scenario(&scn, seed).unwrap();
            let d = w.vehicle_id("qdrone").unwrap();
            w.apply_command(
                d,
                Command::ThrustTorque {
                    thrust: 1.121 * 9.81 * 1.01,
                    torque: Vector3::zeros(),
                },
            )
            .unwrap();
            run(&mut w, 2.0);
            w.vehicle_state(d).unwrap()
        };
        let a = fly(3);
        assert_eq!(a, fly(3));
        assert_ne!(a, fly(4));
    }
}

#[cfg(test)]
mod tally {
    use super::*;

    #[test]
    fn a_tally_counts_begun_contacts_by_what_was_touched() {
        let event = |phase, other, hard| ContactEvent {
            time_ns: 0,
            phase,
            vehicle: VehicleId(0),
            other,
            position: Vector3::zeros(),
            relative_speed: 0.0,
            hard,
        };
        let mut tally = ContactTally::default();
        for e in [
            event(ContactPhase::Begin, ContactBody::Ground, false),
            event(ContactPhase::End, ContactBody::Ground, false),
            event(ContactPhase::Begin, ContactBody::Obstacle(3), true),
            event(
                ContactPhase::Begin,
                ContactBody::Vehicle(VehicleId(1)),
                false,
            ),
            event(ContactPhase::Begin, ContactBody::Obstacle(1), false),
        ] {
            tally.record(&e);
        }
        assert_eq!(
            tally,
            ContactTally {
                total: 4,
                hard: 1,
                ground: 1,
                obstacle: 2,
                vehicle: 1
            }
        );
    }
}

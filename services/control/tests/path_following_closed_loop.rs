//! The ground station of ugv-uav-path-following-landing (§IV–V) closing the
//! loop around `sim-world`'s Pioneer 3-DX (unicycle with wheel lag and speed
//! limits) and Bebop 2 (eq. 1 with Table I behind its autopilot, floor and
//! platform contacts), without IPC: one station step per 0.1 s control period,
//! the world integrating at 1 kHz in between with the commands held, and the
//! station fed mocap poses with 2 mm / 0.1° seeded Gaussian noise.
//!
//! The gains are eq. (19) throughout. The numbers the paper's figures show
//! are printed (`cargo test -p control --test path_following_closed_loop --
//! --nocapture`).

use control::path_following::law::SpeedRule;
use control::path_following::path::FigureEight;
use control::path_following::pioneer::{
    CONTROL_POINT_M, PioneerLimits, control_point, unicycle_command,
};
use control::path_following::station::{
    Event, Observation, Phase, Station, StationConfig, Status, Step, UgvTask,
};
use nalgebra::{Vector2, Vector3, Vector4};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, Normal};
use sim_world::vehicles::{Command as VehicleCommand, Pose, VehicleModel};
use sim_world::world::{ContactBody, ContactEvent, ContactPhase, VehicleId, World, WorldConfig};

const CONTROL_PERIOD_NS: u64 = 100_000_000;
/// The Pioneer 3-DX's platform height in `sim-world` (Adept: 0.237 m).
const PIONEER_TOP_M: f64 = 0.237;
const PIONEER_RADIUS_M: f64 = 0.267;

/// The Bebop's command: the autopilot's normalised input u itself.
fn bebop_command(u: &Vector4<f64>, hover: bool) -> VehicleCommand {
    VehicleCommand::Normalised { input: *u, hover }
}

enum UavStart {
    /// 1.2 m straight above the control point (the navigation formation).
    InFormation,
    /// Resting on the Pioneer's platform.
    OnThePioneer,
}

struct Lab {
    world: World,
    ugv: VehicleId,
    uav: VehicleId,
    station: Station,
    rng: ChaCha8Rng,
    position_noise: Normal<f64>,
    yaw_noise: Normal<f64>,
    statuses: Vec<Status>,
    events: Vec<Event>,
    contacts: Vec<ContactEvent>,
    /// The Pioneer's true speed after each period, with the time.
    ugv_speeds: Vec<(f64, f64)>,
    /// The length of the Pioneer's track so far [m].
    ugv_track_m: f64,
}

impl Lab {
    /// The Pioneer with its control point at the path's origin, facing along
    /// the tangent there; the Bebop facing the same way.
    fn new(config: StationConfig, start: UavStart, seed: u64) -> Self {
        let yaw = config.path.heading(0.0);
        let body = -CONTROL_POINT_M * Vector2::new(yaw.cos(), yaw.sin());
        let mut world = World::new(WorldConfig::default());
        let ugv = world.add_vehicle(
            "p3dx",
            VehicleModel::pioneer3dx(),
            Pose {
                position: Vector3::new(body.x, body.y, 0.0),
                yaw,
            },
        );
        let uav_position = match start {
            UavStart::InFormation => Vector3::new(0.0, 0.0, 1.2),
            UavStart::OnThePioneer => Vector3::new(body.x, body.y, PIONEER_TOP_M),
        };
        let uav = world.add_vehicle(
            "bebop",
            VehicleModel::bebop2(),
            Pose {
                position: uav_position,
                yaw,
            },
        );
        Self {
            world,
            ugv,
            uav,
            station: Station::new(config).unwrap(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            position_noise: Normal::new(0.0, 0.002).unwrap(),
            yaw_noise: Normal::new(0.0, 0.1f64.to_radians()).unwrap(),
            statuses: Vec::new(),
            events: Vec::new(),
            contacts: Vec::new(),
            ugv_speeds: Vec::new(),
            ugv_track_m: 0.0,
        }
    }

    fn t_s(&self) -> f64 {
        self.world.now_ns() as f64 * 1e-9
    }

    fn observe(&mut self) -> Observation {
        let ugv = self.world.vehicle_state(self.ugv).unwrap();
        let uav = self.world.vehicle_state(self.uav).unwrap();
        let t_s = self.t_s();
        let mut noise = |d: &Normal<f64>| d.sample(&mut self.rng);
        let (pn, yn) = (self.position_noise, self.yaw_noise);
        Observation {
            t_s,
            ugv_position: ugv.position.xy() + Vector2::new(noise(&pn), noise(&pn)),
            ugv_yaw: ugv.roll_pitch_yaw().2 + noise(&yn),
            uav_position: uav.position + Vector3::new(noise(&pn), noise(&pn), noise(&pn)),
            uav_yaw: uav.roll_pitch_yaw().2 + noise(&yn),
        }
    }

    /// One control period: observe, step the station, hold its commands for
    /// 0.1 s of physics.
    fn period(&mut self) -> Status {
        let obs = self.observe();
        let cmd = self.station.step(&obs).unwrap();
        let (v, omega) = unicycle_command(
            &cmd.ugv_reference,
            CONTROL_POINT_M,
            &PioneerLimits::default(),
        );
        self.world
            .apply_command(self.ugv, VehicleCommand::Unicycle { v, omega })
            .unwrap();
        self.world
            .apply_command(self.uav, bebop_command(&cmd.uav_input, cmd.uav_hover))
            .unwrap();
        let before = self.world.vehicle_state(self.ugv).unwrap().position;
        self.world.advance(CONTROL_PERIOD_NS);
        let after = self.world.vehicle_state(self.ugv).unwrap();
        self.ugv_track_m += (after.position - before).norm();
        self.ugv_speeds
            .push((self.t_s(), after.linear_velocity.norm()));
        self.events.extend(self.station.drain_events());
        self.contacts.extend(self.world.drain_contacts());
        self.statuses.push(cmd.status);
        cmd.status
    }

    /// Runs until `until` holds after a period, or `limit_s`; the sim time.
    fn run_until(&mut self, limit_s: f64, mut until: impl FnMut(&Self) -> bool) -> f64 {
        while self.t_s() < limit_s - 1e-9 {
            self.period();
            if until(self) {
                break;
            }
        }
        self.t_s()
    }

    fn event_time(&self, wanted: impl Fn(&Event) -> bool) -> Option<f64> {
        self.events.iter().find(|e| wanted(e)).map(Event::t_s)
    }

    /// The contacts of the Bebop with the Pioneer (ids in pair order).
    fn platform_contacts(&self) -> Vec<&ContactEvent> {
        self.contacts
            .iter()
            .filter(|c| (c.vehicle, c.other) == (self.ugv, ContactBody::Vehicle(self.uav)))
            .collect()
    }

    /// The Bebop's offset from the Pioneer's axle centre, in the Pioneer's
    /// frame (forward, left, up).
    fn uav_on_pioneer(&self) -> Vector3<f64> {
        let p = self.world.vehicle_state(self.ugv).unwrap();
        let q = self.world.vehicle_state(self.uav).unwrap();
        let yaw = p.roll_pitch_yaw().2;
        let d = q.position - p.position;
        let (s, c) = yaw.sin_cos();
        Vector3::new(c * d.x + s * d.y, -s * d.x + c * d.y, d.z)
    }

    fn uav_is_resting_on_the_pioneer(&self) -> bool {
        let z = self.world.vehicle_state(self.uav).unwrap().position.z;
        let contacts = self.platform_contacts();
        (z - PIONEER_TOP_M).abs() < 1e-9
            && self.uav_on_pioneer().xy().norm() <= PIONEER_RADIUS_M
            && contacts
                .last()
                .is_some_and(|c| c.phase == ContactPhase::Begin)
            && self.world.vehicle(self.uav).unwrap().on_floor()
    }
}

fn config(speed: SpeedRule, steps: Vec<Step>) -> StationConfig {
    StationConfig {
        speed,
        steps,
        ..StationConfig::static_landing()
    }
}

/// Largest ñ and largest horizontal distance of the UAV from the UGV's control
/// point, lowest UAV height, over the statuses from `from_s` on.
fn formation_stats(lab: &Lab, from_s: f64) -> (f64, f64, f64) {
    let mut worst = (0.0f64, 0.0f64, f64::INFINITY);
    for s in lab.statuses.iter().filter(|s| s.t_s >= from_s - 1e-9) {
        let h1 = s.q.fixed_rows::<3>(0);
        let (rho, beta) = (s.q[3], s.q[5]);
        let offset = rho * beta.cos();
        let h2z = h1.z + rho * beta.sin();
        worst = (
            worst.0.max(s.path.distance_m),
            worst.1.max(offset),
            worst.2.min(h2z),
        );
    }
    worst
}

/// 40 s of path following under `speed` from the UAV in formation.
fn follow(speed: SpeedRule, seed: u64) -> Lab {
    let steps = vec![Step::navigate(UgvTask::Follow, 60.0)];
    let mut lab = Lab::new(config(speed, steps), UavStart::InFormation, seed);
    lab.run_until(40.0, |_| false);
    lab
}

/// Prints and returns (ñ max, the UAV's horizontal offset max, its lowest
/// height) over 10–40 s: 10 s to converge, then 30 s of following.
fn report(name: &str, lab: &Lab) -> (f64, f64, f64) {
    let (n_all, _, _) = formation_stats(lab, 0.0);
    let (n_max, offset_max, z_min) = formation_stats(lab, 10.0);
    let after = lab.statuses.iter().filter(|s| s.t_s >= 10.0 - 1e-9);
    let (rms, count) = after.fold((0.0, 0.0), |(sum, n), s| {
        (sum + s.path.distance_m.powi(2), n + 1.0)
    });
    let v_d_min = lab
        .statuses
        .iter()
        .map(|s| s.desired_speed_mps)
        .fold(f64::INFINITY, f64::min);
    let yaw_rate_max = lab
        .statuses
        .iter()
        .map(|s| s.ugv_yaw_rate_radps.abs())
        .fold(0.0, f64::max);
    eprintln!(
        "{name}: ñ max {n_max:.3} m (rms {:.3} m) over 10–40 s ({n_all:.3} m from the start); \
         UAV horizontal offset from the control point max {offset_max:.3} m, height min \
         {z_min:.3} m; {:.1} m of track in 40 s, V_d min {v_d_min:.3} m/s, |ψ̇₁| max \
         {yaw_rate_max:.2} rad/s",
        (rms / count).sqrt(),
        lab.ugv_track_m,
    );
    (n_max, offset_max, z_min)
}

#[test]
fn path_following_at_a_constant_0_45_m_s_keeps_the_formation_on_the_path() {
    let lab = follow(SpeedRule::Constant { speed_mps: 0.45 }, 1);
    let (n_max, offset_max, z_min) = report("V_d = 0.45 constant", &lab);
    assert!(lab.contacts.is_empty(), "{:?}", lab.contacts);
    assert_eq!(lab.station.phase(), Phase::Navigate);
    // Following the path: more than two laps of the figure in 40 s.
    let laps = lab.statuses.last().unwrap().path.s / FigureEight::default().cycle();
    assert!(laps > 2.0, "{laps}");
    assert!(n_max < 0.1, "ñ max {n_max}");
    // The UAV above the UGV: within the Pioneer's footprint, 1.2 m up.
    assert!(offset_max < PIONEER_RADIUS_M, "{offset_max}");
    assert!(z_min > 1.1, "{z_min}");
}

#[test]
fn eq_20_s_cautious_navigation_follows_more_closely_and_allows_0_65_m_s() {
    // §V-A, Fig. 10–12: the same path and gains, V_dmax = 0.45 m/s under eq.
    // (20): smaller errors than at the constant 0.45 m/s, V_d dropping in the
    // bends; Fig. 13: V_dmax = 0.65 m/s still accomplishes the task.
    let constant = follow(SpeedRule::Constant { speed_mps: 0.45 }, 1);
    let cautious = follow(
        SpeedRule::Cautious {
            max_speed_mps: 0.45,
        },
        1,
    );
    let fast = follow(
        SpeedRule::Cautious {
            max_speed_mps: 0.65,
        },
        1,
    );
    let (n_constant, offset_constant, _) = report("V_d = 0.45 constant", &constant);
    let (n_cautious, offset_cautious, _) = report("V_dmax = 0.45 cautious", &cautious);
    let (n_fast, offset_fast, z_fast) = report("V_dmax = 0.65 cautious", &fast);
    assert!(n_cautious < n_constant && offset_cautious < offset_constant);
    let v_d_min = cautious
        .statuses
        .iter()
        .map(|s| s.desired_speed_mps)
        .fold(f64::INFINITY, f64::min);
    assert!(v_d_min < 0.45 / 1.5, "{v_d_min}");
    assert!(n_fast < 0.1 && offset_fast < PIONEER_RADIUS_M && z_fast > 1.1);
    assert!(fast.contacts.is_empty());
}

#[test]
fn the_paper_s_first_mission_navigates_30_s_then_lands_on_the_static_ugv() {
    // §V-A: V_d = 0.45 m/s for 30 s, then V_d = 0 and the landing formation.
    let mut lab = Lab::new(StationConfig::static_landing(), UavStart::InFormation, 2);
    let end = lab.run_until(90.0, |lab| lab.station.phase() == Phase::Landed);
    assert_eq!(lab.station.phase(), Phase::Landed, "not landed by {end} s");
    // Stay landed a while: resting on the platform, motors idle.
    lab.run_until(end + 5.0, |_| false);
    let (n_max, _, _) = formation_stats(&lab, 10.0);
    let land_step = lab.event_time(|e| matches!(e, Event::StepStarted { step: 1, .. }));
    let touchdown = lab.event_time(|e| matches!(e, Event::TouchdownStarted { .. }));
    let landed = lab.event_time(|e| matches!(e, Event::Landed { .. }));
    let contacts = lab.platform_contacts();
    let first = contacts.first().expect("the Bebop touched the Pioneer");
    let rest = lab.uav_on_pioneer();
    let ugv = lab.world.vehicle_state(lab.ugv).unwrap();
    eprintln!(
        "§V-A: ñ max {n_max:.3} m while navigating; land step at {land_step:?} s, touchdown \
         at {touchdown:?} s, contact at {:.2} s at {:.2} m/s (hard: {}), landed at {landed:?} \
         s; resting at {:.3} m forward, {:.3} m left of the Pioneer's axle centre, z = {:.4} m; \
         the Pioneer at ({:.3}, {:.3}) moving at {:.4} m/s",
        first.time_ns as f64 * 1e-9,
        first.relative_speed,
        first.hard,
        rest.x,
        rest.y,
        lab.world.vehicle_state(lab.uav).unwrap().position.z,
        ugv.position.x,
        ugv.position.y,
        ugv.linear_velocity.norm(),
    );
    assert!(land_step.is_some_and(|t| (t - 30.0).abs() < 0.05));
    assert!(touchdown.unwrap() < landed.unwrap());
    assert!(lab.uav_is_resting_on_the_pioneer());
    assert!(!first.hard);
    assert!(
        lab.contacts
            .iter()
            .all(|c| (c.vehicle, c.other) == (lab.ugv, ContactBody::Vehicle(lab.uav))),
        "{:?}",
        lab.contacts
    );
    // "Which centers the UAV on the platform": a ≈ 0.15 m ahead of the axle,
    // 0.13 m behind the control point.
    assert!(rest.xy().norm() < 0.1, "{rest}");
}

#[test]
fn a_landing_on_the_ugv_moving_under_the_cautious_rule_rides_along() {
    // §V-B's landing on the moving UGV: eq. (20) with V_dmax = 0.5 m/s.
    let steps = vec![
        Step::navigate(UgvTask::Follow, 30.0),
        Step::land(UgvTask::Follow, None),
    ];
    let speed = SpeedRule::Cautious { max_speed_mps: 0.5 };
    let mut lab = Lab::new(config(speed, steps), UavStart::InFormation, 3);
    let end = lab.run_until(120.0, |lab| lab.station.phase() == Phase::Landed);
    let touchdown = lab.event_time(|e| matches!(e, Event::TouchdownStarted { .. }));
    let phase_at_end = lab.station.phase();
    let approach_worst = lab
        .statuses
        .iter()
        .filter(|s| s.phase == Phase::Approach)
        .map(|s| (s.t_s, s.path.distance_m))
        .fold((0.0, 0.0f64), |w, x| if x.1 > w.1 { x } else { w });
    eprintln!(
        "moving landing: phase {} at {end:.1} s, touchdown at {touchdown:?} s; ñ max while \
         approaching {:.3} m (at {:.1} s)",
        phase_at_end.as_str(),
        approach_worst.1,
        approach_worst.0,
    );
    assert_eq!(phase_at_end, Phase::Landed, "not landed by {end} s");
    let track_at_landing = lab.ugv_track_m;
    let rest = lab.uav_on_pioneer();
    lab.run_until(end + 10.0, |_| false);
    let travelled = lab.ugv_track_m - track_at_landing;
    let carried = lab.uav_on_pioneer();
    let contacts = lab.platform_contacts();
    let first = contacts
        .iter()
        .find(|c| c.phase == ContactPhase::Begin)
        .unwrap();
    let contact_s = first.time_ns as f64 * 1e-9;
    let ugv_speed_at_contact = lab
        .ugv_speeds
        .iter()
        .find(|(t, _)| *t >= contact_s - 1e-9)
        .unwrap()
        .1;
    eprintln!(
        "moving landing: contact at {contact_s:.2} s at {:.2} m/s (hard: {}), the Pioneer \
         driving at {ugv_speed_at_contact:.3} m/s; UAV on the Pioneer at ({:.3}, {:.3}) m \
         (forward, left of the axle centre) when landed, ({:.3}, {:.3}) m 10 s later; the \
         Pioneer drove {travelled:.2} m meanwhile, V_d now {:.3} m/s",
        first.relative_speed,
        first.hard,
        rest.x,
        rest.y,
        carried.x,
        carried.y,
        lab.statuses.last().unwrap().desired_speed_mps,
    );
    assert!(lab.uav_is_resting_on_the_pioneer());
    assert!(!first.hard);
    // Landed on a moving UGV, then carried: the Pioneer drove on, the Bebop
    // sits where it landed on it.
    assert!(ugv_speed_at_contact > 0.1, "{ugv_speed_at_contact}");
    assert!(travelled > 2.0, "{travelled}");
    assert!((carried - rest).norm() < 1e-6);
}

#[test]
fn the_paper_s_second_mission_takes_off_lands_on_the_moving_ugv_takes_off_and_lands_again() {
    // §V-B: off the static UGV, navigate, land on the moving UGV, ride, take
    // off from it, final landing on the UGV stopped.
    let mut lab = Lab::new(StationConfig::moving_landing(), UavStart::OnThePioneer, 4);
    let end = lab.run_until(240.0, |lab| {
        lab.station.step_index() == 4 && lab.station.phase() == Phase::Landed
    });
    lab.run_until(end + 3.0, |_| false);
    let names: Vec<String> = lab
        .events
        .iter()
        .map(|e| match e {
            Event::StepStarted { step, .. } => format!("step {step}"),
            e => e.name().to_owned(),
        })
        .collect();
    let timeline: Vec<String> = lab
        .events
        .iter()
        .zip(&names)
        .map(|(e, n)| format!("{n} @ {:.1}", e.t_s()))
        .collect();
    let begins = lab
        .platform_contacts()
        .iter()
        .filter(|c| c.phase == ContactPhase::Begin)
        .map(|c| {
            format!(
                "{:.1} s at {:.2} m/s",
                c.time_ns as f64 * 1e-9,
                c.relative_speed
            )
        })
        .collect::<Vec<_>>();
    eprintln!("§V-B mission: {}", timeline.join(", "));
    eprintln!("§V-B platform contacts: {}", begins.join("; "));
    assert_eq!(
        names,
        [
            "step 0",
            "took_off",
            "step 1",
            "step 2",
            "touchdown_started",
            "landed",
            "step 3",
            "took_off",
            "step 4",
            "touchdown_started",
            "landed",
        ]
    );
    assert!(lab.uav_is_resting_on_the_pioneer());
    assert!(lab.platform_contacts().iter().all(|c| !c.hard));
    // The UAV took off from and landed on the Pioneer only (never the floor).
    assert!(
        lab.contacts
            .iter()
            .all(|c| (c.vehicle, c.other) == (lab.ugv, ContactBody::Vehicle(lab.uav)))
    );
}

#[test]
fn the_control_point_the_station_uses_is_the_pioneer_s() {
    // The Pioneer's control point, as the station computes h₁, tracks the
    // commanded velocity (a sanity check of the inverse kinematics through
    // the world's wheel lag).
    let mut world = World::new(WorldConfig::default());
    let ugv = world.add_vehicle("p3dx", VehicleModel::pioneer3dx(), Pose::default());
    let reference = Vector2::new(0.3, 0.1);
    let mut last = None;
    for _ in 0..50 {
        let s = world.vehicle_state(ugv).unwrap();
        let yaw = s.roll_pitch_yaw().2;
        let (v, omega) = unicycle_command(&reference, CONTROL_POINT_M, &PioneerLimits::default());
        world
            .apply_command(ugv, VehicleCommand::Unicycle { v, omega })
            .unwrap();
        let before = control_point(&s.position.xy(), yaw, CONTROL_POINT_M);
        world.advance(CONTROL_PERIOD_NS);
        let s = world.vehicle_state(ugv).unwrap();
        let after = control_point(&s.position.xy(), s.roll_pitch_yaw().2, CONTROL_POINT_M);
        let world_velocity = (after - before) / 0.1;
        let (sn, c) = (yaw + 0.5 * omega * 0.1).sin_cos();
        last = Some(Vector2::new(
            c * world_velocity.x + sn * world_velocity.y,
            -sn * world_velocity.x + c * world_velocity.y,
        ));
    }
    let body = last.unwrap();
    assert!((body - reference).norm() < 0.01, "{body}");
}

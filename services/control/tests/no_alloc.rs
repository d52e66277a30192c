//! The control loops' updates do not allocate (`FuzzySystem::evaluate`, the
//! formation controllers, the leader's perception, the path-following ground
//! station, the LiDAR tree avoidance's filter, detection and planner): counted
//! by this binary's global allocator, on the updating thread only.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use control::formation::geometry::HeadingFrame;
use control::formation::maintenance::{FormationMaintenance, MaintenanceConfig};
use control::formation::self_preservation::{SelfPreservation, SelfPreservationConfig};
use control::formation::worker::{Place, WorkerController};
use control::fuzzy::formation::{
    formation_deviation, leader_obstacle_avoidance, leader_position, self_preservation_angular,
    self_preservation_linear, worker_climb_rate, worker_forward_speed, worker_turn_rate,
};
use control::fuzzy::pd::{PdRanges, fuzzy_pd};
use control::path_following::path::{FigureEight, PathTracker};
use control::path_following::station::{Observation, Phase, Station, StationConfig, Step, UgvTask};
use control::perception::{DetectorConfig, ObstacleDetector};
use nalgebra::{Isometry3, Vector2, Vector3};

thread_local! {
    static ALLOCATIONS: Cell<Option<usize>> = const { Cell::new(None) };
}

struct Counting;

// SAFETY: forwards to `System`; only bumps a const-initialised thread-local counter.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|count| count.set(count.get().map(|n| n + 1)));
        // SAFETY: the caller upholds `GlobalAlloc::alloc`'s contract.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller upholds `GlobalAlloc::dealloc`'s contract.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    ALLOCATIONS.with(|count| count.set(Some(0)));
    f();
    ALLOCATIONS.with(|count| count.replace(None)).unwrap()
}

#[test]
fn evaluate_does_not_allocate() {
    let mut pd = fuzzy_pd(PdRanges::XY).unwrap();
    let mut leader = leader_position();
    let mut avoidance = leader_obstacle_avoidance();
    let (mut command, mut velocities, mut dodge) = ([0.0], [0.0; 3], [0.0; 2]);
    let count = allocations(|| {
        for step in 0..1000 {
            let s = f64::from(step) / 1000.0;
            pd.evaluate(&[s - 0.5, 0.8 - 1.6 * s], &mut command)
                .unwrap();
            leader
                .evaluate(
                    &[20.0 * s, 360.0 * s - 180.0, 10.0 - 20.0 * s],
                    &mut velocities,
                )
                .unwrap();
            avoidance
                .evaluate(&[5.0 * s, 2.0 - 4.0 * s, 4.0 * s - 2.0], &mut dodge)
                .unwrap();
            assert!(pd.evaluate(&[f64::NAN, 0.0], &mut command).is_err());
        }
    });
    assert_eq!(count, 0);
    // The counter works.
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8]))) > 0);
}

#[test]
fn formation_updates_do_not_allocate() {
    let mut systems = [
        worker_forward_speed(),
        worker_climb_rate(),
        worker_turn_rate(),
        self_preservation_linear(),
        self_preservation_angular(),
        formation_deviation(),
    ];
    let mut preservation = SelfPreservation::new(SelfPreservationConfig::default()).unwrap();
    let mut worker = WorkerController::new(SelfPreservationConfig::default()).unwrap();
    let mut outputs = [0.0; 2];
    let mut detours = 0;
    // A 20 × 10 cloud of a wall 2 m ahead, a worker's points among them.
    let cloud: Vec<[f32; 3]> = (0..200)
        .map(|k| {
            [
                2.0,
                (k % 20) as f32 * 0.1 - 1.0,
                (k / 20) as f32 * 0.1 - 0.5,
            ]
        })
        .collect();
    let mut detector = ObstacleDetector::new(DetectorConfig::default(), cloud.len()).unwrap();
    let mut maintenance = FormationMaintenance::new(MaintenanceConfig::default(), 3).unwrap();
    let mut places = [[0.0; 3]; 3];
    let sensor = Isometry3::translation(0.0, 0.0, 2.0);
    let members = [[2.0, 0.5, 2.0], [0.0, 0.0, 2.0]];
    // Warm up: the detector's buffers grow to the cloud once.
    detector.detect(
        cloud.iter().copied(),
        &sensor,
        &HeadingFrame::default(),
        &members,
    );
    let count = allocations(|| {
        for step in 0..200 {
            let s = f64::from(step) / 200.0;
            for system in &mut systems {
                let inputs = [5.0 * s, 360.0 * s - 180.0, 2.0 - 4.0 * s];
                let (n, m) = (system.inputs().len(), system.outputs().len());
                system.evaluate(&inputs[..n], &mut outputs[..m]).unwrap();
            }
            let neighbours = [[0.8 * s, 0.3, 1.0], [-0.5, -0.6 + s, 1.2]];
            let position = [0.0, 0.0, 1.0];
            let velocity = (2.0 * s - 1.0, 1.0 - 2.0 * s);
            let place = Place {
                position_m: [2.0, 1.0, 2.0],
                velocity_mps: [0.5 * s, -0.2, 0.1],
            };
            detours += usize::from(
                preservation
                    .assess(position, 6.0 * s, velocity, &neighbours)
                    .unwrap()
                    .is_some(),
            );
            let command = worker
                .update(position, 6.0 * s, velocity, &place, &neighbours)
                .unwrap();
            detours += usize::from(command.detour.is_some());
            let leader = HeadingFrame {
                origin: [s, 0.0, 2.0],
                yaw_rad: 0.0,
            };
            let report = detector.detect(cloud.iter().copied(), &sensor, &leader, &members);
            assert!(report.closest().is_some());
            maintenance
                .update(0.05, &leader, report, &mut places)
                .unwrap();
            assert!(
                worker
                    .update(position, f64::NAN, velocity, &place, &[])
                    .is_err()
            );
        }
    });
    assert_eq!(count, 0);
    assert!(detours > 100, "{detours}: the detour path is exercised");
    // The counter works.
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8]))) > 0);
}

#[test]
fn the_path_following_station_does_not_allocate() {
    let path = FigureEight::default();
    let mut tracker = PathTracker::new(path);
    let config = StationConfig {
        steps: vec![
            Step::navigate(UgvTask::Follow, 1.0),
            Step::land(UgvTask::Stop, Some(1.0)),
            Step::navigate(UgvTask::Follow, 1.0),
        ],
        ..StationConfig::static_landing()
    };
    let mut station = Station::new(config).unwrap();
    let mut phases = [false; 5];
    let count = allocations(|| {
        for k in 0..400 {
            let t = f64::from(k) * 0.1;
            let s = 10.0 + 0.5 * f64::from(k);
            let h1 = path.point(s);
            let n = tracker.nearest(&(h1 + Vector3::new(0.0, 0.05, 0.0)));
            assert!(
                n.distance_m <= 0.05 + 1e-9,
                "{k}: {} at s = {}",
                n.distance_m,
                n.s
            );
            // A UGV along the path, the UAV at the landing spot, then
            // descending onto a platform at 0.24 m: every phase is stepped.
            let yaw = path.heading(s);
            let spot = h1 + Vector3::new(-0.13 * yaw.cos(), -0.13 * yaw.sin(), 0.74);
            let z = if station.phase() == Phase::Touchdown || station.phase() == Phase::Landed {
                0.24
            } else {
                spot.z
            };
            let obs = Observation {
                t_s: t,
                ugv_position: Vector2::new(h1.x, h1.y) - 0.15 * Vector2::new(yaw.cos(), yaw.sin()),
                ugv_yaw: yaw,
                uav_position: Vector3::new(spot.x, spot.y, z),
                uav_yaw: yaw,
            };
            let command = station.step(&obs).unwrap();
            phases[command.status.phase as usize] = true;
            assert!(station.step(&obs).is_err());
            for event in station.drain_events() {
                std::hint::black_box(event);
            }
        }
    });
    assert_eq!(count, 0);
    assert_eq!(phases, [true; 5], "every phase is exercised");
}

#[test]
fn lidar_avoidance_does_not_allocate() {
    use control::lidar_avoidance::filter::{
        FilterConfig, MAX_RETURNS_PER_LAP, Return, decode, encode,
    };
    use control::lidar_avoidance::obstacles::DetectionConfig;
    use control::lidar_avoidance::planner::{Mode, Planner, PlannerConfig};

    let filter = FilterConfig::default();
    let detection = DetectionConfig::default();
    let config = PlannerConfig::paper_flight();
    let mut planner = Planner::new(config.clone()).unwrap();
    let mut lap = Vec::with_capacity(MAX_RETURNS_PER_LAP);
    let mut points = Vec::with_capacity(MAX_RETURNS_PER_LAP);
    let mut obstacles = Vec::with_capacity(MAX_RETURNS_PER_LAP);
    let (trunk, radius) = (Vector2::new(6.0, 0.4), 0.15);
    let mut position = config.start;
    let mut modes = [false; 5];
    let count = allocations(|| {
        for k in 0..12_000 {
            let t = f64::from(k) * 0.01;
            let stamp = (k % 20 == 0).then(|| {
                // A lap of the trunk, through eq. (12), the link and §4.2.
                lap.clear();
                for i in 0..360 {
                    let angle = f64::from(i).to_radians();
                    let dir = Vector2::new(angle.cos(), angle.sin());
                    let rel = position.xy() - trunk;
                    let b = dir.dot(&rel);
                    let disc = b * b - (rel.norm_squared() - radius * radius);
                    if disc >= 0.0 {
                        lap.push(Return {
                            range_m: -b - disc.sqrt(),
                            angle_rad: angle,
                            health: 200,
                        });
                    }
                }
                filter.filter_lap(&lap, &mut points);
                for p in &mut points {
                    *p = decode(&encode(p).unwrap()).unwrap();
                }
                detection.detect(&points, &mut obstacles);
                t
            });
            let r = planner.step(t, position, 0.0, &obstacles, stamp).unwrap();
            modes[r.mode as usize] = true;
            for event in planner.drain_events() {
                std::hint::black_box(event);
            }
            position = r.position;
        }
    });
    assert_eq!(count, 0);
    // Line, Repulsion, Evasion and Arrived were all run.
    assert!(modes[Mode::Line as usize] && modes[Mode::Repulsion as usize]);
    assert!(modes[Mode::Evasion as usize] && modes[Mode::Arrived as usize]);
}

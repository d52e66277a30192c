//! The leader's obstacle perception on its depth/ToF cloud
//! (quadral-fuzzy-formation §III-A.2, §III-D, Fig. 10 "perception source
//! processing").
//!
//! "Any object that is not identified by the leader as a worker drone is
//! considered as obstacles" (§III-A.2). Per frame, [`ObstacleDetector::detect`]:
//!
//! 1. skips points without a return (NaN, the camera's no-return pixels) and
//!    counts them;
//! 2. moves each point from the sensor frame to the world (the sensor's pose)
//!    and drops those within the member radius + margin of a fleet member
//!    (the leader knows every worker's position), and the ground (the sim's
//!    plane z = 0);
//! 3. keeps the forward region of interest of the leader's [`HeadingFrame`]
//!    (a box ahead of it);
//! 4. clusters what is left: a voxel grid, voxels 26-connected (points closer
//!    than a voxel are always in one cluster; clusters with a gap wider than
//!    `2√3` voxels between them are always apart); clusters of fewer than a
//!    minimum of points are noise;
//! 5. describes each cluster (nearest point, centroid, extent, bearing) in
//!    the heading frame, nearest first, and tests the safe-mode condition.
//!
//! The report is in the leader's heading frame (its body frame without roll
//! and pitch: x forward, y left, z up): Table 3's `δe`, `δy`, `δz` of the
//! closest obstacle are its nearest point's distance and lateral and vertical
//! offsets, "the green dot" of Fig. 5.A. A level frame keeps a multirotor's
//! tilt for acceleration out of `δz`.
//!
//! **Safe-mode condition** (§III-D): "two or more obstacles detected in the
//! face or both sides of the leader drone, and the euclidean distances among
//! them are less than 1 meter each", restated in §III-D.2 as "obstacles on
//! both sides of the leader drone, at a distance of fewer than one meter on
//! each leader side". We read the distance "on each leader side" as the
//! lateral offset `|δy|` of each obstacle's nearest point (not the distance
//! between the obstacles), and "both sides" as one obstacle with its nearest
//! point on the left (`δy > 0`) and another on the right (`δy < 0`), both
//! within the threshold and in the region of interest ahead: a gap the
//! formation cannot pass abreast. Not the Euclidean distance: a forward
//! camera (69° wide) sees a wall 0.85 m beside the leader only from 1.24 m
//! ahead on, 1.5 m away, so the walls of a passage would never be nearer than
//! 1 m. Two nearly dead ahead on either side of the axis count (the "in the
//! face" case); one wall across the path is one obstacle and does not.
//!
//! No allocation per frame once the buffers have grown to the largest cloud
//! seen: they are reserved for `expected_points` at construction.

use nalgebra::{Isometry3, Point3};

use crate::formation::geometry::HeadingFrame;
use crate::wavefront::{ParamError, non_negative, positive};

/// Configuration of an [`ObstacleDetector`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DetectorConfig {
    /// Radius of a fleet member [m], > 0; 0.20 (the sim's drone bounding
    /// sphere: motor diagonal/2 + propeller).
    pub member_radius_m: f64,
    /// Extra distance around a member whose points are dropped [m], ≥ 0; 0.15
    /// (pose and range noise, the frame's motion between pose and cloud).
    pub member_margin_m: f64,
    /// Points at or below this world height are the ground and dropped [m];
    /// 0.15 (the sim's ground is z = 0, range noise σ 1 cm); −∞ keeps all.
    pub ground_height_m: f64,
    /// Length of the region of interest ahead of the leader [m], > 0; 5
    /// (Table 3's universe of `δe`).
    pub forward_range_m: f64,
    /// Half width of the region of interest [m], > 0; 2.5 (Table 3's `δy` is
    /// on `[−2, 2]`, plus a margin for the formation's width).
    pub lateral_half_width_m: f64,
    /// Half height of the region of interest [m], > 0; 2 (Table 3's `δz`).
    pub vertical_half_height_m: f64,
    /// Voxel edge of the clustering grid [m], > 0; 0.1 (the wavefront's cell,
    /// coarser than the camera's pixel spacing out to 10 m).
    pub voxel_size_m: f64,
    /// Fewest points of an obstacle, ≥ 1; smaller clusters are noise; 3.
    pub min_cluster_points: usize,
    /// Lateral offset below which obstacles on both sides trigger safe mode
    /// [m], ≥ 0; 1 (§III-D, module doc).
    pub both_sides_distance_m: f64,
    /// Largest height offset of an obstacle's nearest point for it to be
    /// beside the leader [m], ≥ 0; 0.6: a barrier below the flight level (or a
    /// beam above it) with the leader in between does not narrow the way.
    pub both_sides_height_m: f64,
}

impl Default for DetectorConfig {
    fn default() -> Self {
        Self {
            member_radius_m: 0.20,
            member_margin_m: 0.15,
            ground_height_m: 0.15,
            forward_range_m: 5.0,
            lateral_half_width_m: 2.5,
            vertical_half_height_m: 2.0,
            voxel_size_m: 0.1,
            min_cluster_points: 3,
            both_sides_distance_m: 1.0,
            both_sides_height_m: 0.6,
        }
    }
}

/// Largest region-of-interest extent in voxels: keeps every voxel coordinate
/// inside its 21-bit field of the key.
const MAX_VOXELS_PER_AXIS: f64 = (1u64 << 19) as f64;
const KEY_OFFSET: i64 = 1 << 20;

impl DetectorConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("member_radius_m", self.member_radius_m)?;
        non_negative("member_margin_m", self.member_margin_m)?;
        if self.ground_height_m.is_nan() || self.ground_height_m == f64::INFINITY {
            return Err(ParamError::new(
                "ground_height_m",
                self.ground_height_m,
                "a number < +∞",
            ));
        }
        positive("forward_range_m", self.forward_range_m)?;
        positive("lateral_half_width_m", self.lateral_half_width_m)?;
        positive("vertical_half_height_m", self.vertical_half_height_m)?;
        positive("voxel_size_m", self.voxel_size_m)?;
        let extent = self
            .forward_range_m
            .max(self.lateral_half_width_m)
            .max(self.vertical_half_height_m);
        if extent / self.voxel_size_m > MAX_VOXELS_PER_AXIS {
            return Err(ParamError::new(
                "voxel_size_m",
                self.voxel_size_m,
                "at least the region of interest / 2^19",
            ));
        }
        if self.min_cluster_points == 0 {
            return Err(ParamError::new("min_cluster_points", 0.0, "≥ 1"));
        }
        non_negative("both_sides_distance_m", self.both_sides_distance_m)?;
        non_negative("both_sides_height_m", self.both_sides_height_m)
    }
}

/// One detected obstacle (a cluster), in the leader's heading frame [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle {
    /// The cluster's point nearest to the leader.
    pub nearest: [f64; 3],
    /// Its distance from the leader, Table 3's `δe`.
    pub distance_m: f64,
    /// Its bearing, counter-clockwise from the leader's heading [rad].
    pub bearing_rad: f64,
    /// Mean of the cluster's points.
    pub centroid: [f64; 3],
    /// Smallest coordinates of the cluster's points.
    pub min: [f64; 3],
    /// Largest coordinates of the cluster's points.
    pub max: [f64; 3],
    /// Number of points.
    pub points: usize,
}

impl Obstacle {
    /// A one-point obstacle at `nearest` (synthetic inputs, replays).
    pub fn point(nearest: [f64; 3]) -> Self {
        Self {
            nearest,
            distance_m: norm(nearest),
            bearing_rad: nearest[1].atan2(nearest[0]),
            centroid: nearest,
            min: nearest,
            max: nearest,
            points: 1,
        }
    }

    /// Table 3's `δy`: lateral offset of the nearest point, left positive [m].
    pub fn lateral_m(&self) -> f64 {
        self.nearest[1]
    }

    /// Table 3's `δz`: vertical offset of the nearest point, up positive [m].
    pub fn vertical_m(&self) -> f64 {
        self.nearest[2]
    }

    /// `[δe, δy, δz]`, the inputs of the obstacle fuzzy systems (Table 3).
    pub fn fuzzy_inputs(&self) -> [f64; 3] {
        [self.distance_m, self.lateral_m(), self.vertical_m()]
    }
}

/// What happened to the points of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PointCounts {
    /// Points given.
    pub total: usize,
    /// Without a return (a non-finite coordinate).
    pub non_finite: usize,
    /// On a fleet member.
    pub on_member: usize,
    /// On the ground.
    pub ground: usize,
    /// Outside the region of interest.
    pub outside: usize,
    /// In clusters too small to be obstacles.
    pub noise: usize,
    /// In obstacles.
    pub in_obstacles: usize,
}

/// The obstacles of one frame, nearest first.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ObstacleReport {
    obstacles: Vec<Obstacle>,
    /// The safe-mode condition of §III-D (module doc).
    pub both_sides_within: bool,
    /// Where the frame's points went.
    pub counts: PointCounts,
}

impl ObstacleReport {
    /// A report of given obstacles (synthetic inputs, replays), with the
    /// safe-mode test of `config`; the counts are zero.
    pub fn new(obstacles: &[Obstacle], config: &DetectorConfig) -> Self {
        let mut report = Self {
            obstacles: obstacles.to_vec(),
            ..Self::default()
        };
        report.finish(config.both_sides_distance_m, config.both_sides_height_m);
        report
    }

    /// The obstacles, nearest first.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The nearest obstacle.
    pub fn closest(&self) -> Option<&Obstacle> {
        self.obstacles.first()
    }

    fn finish(&mut self, both_sides_distance_m: f64, both_sides_height_m: f64) {
        self.obstacles
            .sort_unstable_by(|a, b| a.distance_m.total_cmp(&b.distance_m));
        let near = || {
            self.obstacles.iter().filter(|o| {
                o.lateral_m().abs() < both_sides_distance_m
                    && o.vertical_m().abs() < both_sides_height_m
            })
        };
        self.both_sides_within =
            near().any(|o| o.lateral_m() > 0.0) && near().any(|o| o.lateral_m() < 0.0);
    }
}

/// A cluster being summed.
#[derive(Debug, Clone, Copy)]
struct Cluster {
    points: usize,
    sum: [f64; 3],
    min: [f64; 3],
    max: [f64; 3],
    nearest: [f64; 3],
    nearest_squared: f64,
}

impl Cluster {
    const EMPTY: Self = Self {
        points: 0,
        sum: [0.0; 3],
        min: [f64::INFINITY; 3],
        max: [f64::NEG_INFINITY; 3],
        nearest: [f64::NAN; 3],
        nearest_squared: f64::INFINITY,
    };

    fn add(&mut self, p: [f64; 3]) {
        self.points += 1;
        for (axis, &c) in p.iter().enumerate() {
            self.sum[axis] += c;
            self.min[axis] = self.min[axis].min(c);
            self.max[axis] = self.max[axis].max(c);
        }
        let squared = p.iter().map(|c| c * c).sum::<f64>();
        if squared < self.nearest_squared {
            self.nearest_squared = squared;
            self.nearest = p;
        }
    }

    fn obstacle(&self) -> Obstacle {
        let n = self.points as f64;
        Obstacle {
            centroid: self.sum.map(|s| s / n),
            min: self.min,
            max: self.max,
            points: self.points,
            ..Obstacle::point(self.nearest)
        }
    }
}

/// Key offsets of the 13 neighbours of a voxel that sort after it (the other
/// 13 of the 26 find it).
const NEIGHBOURS: [u64; 13] = neighbour_deltas();

const fn neighbour_deltas() -> [u64; 13] {
    let mut deltas = [0; 13];
    let mut n = 0;
    let mut code = 0;
    while code < 27 {
        let (dx, dy, dz) = (code / 9 - 1, code / 3 % 3 - 1, code % 3 - 1);
        let delta: i64 = (dx << 42) + (dy << 21) + dz;
        if delta > 0 {
            deltas[n] = delta as u64;
            n += 1;
        }
        code += 1;
    }
    deltas
}

/// The obstacle detector: configuration and the buffers reused every frame.
#[derive(Debug, Clone)]
pub struct ObstacleDetector {
    config: DetectorConfig,
    /// Kept points, heading frame.
    points: Vec<[f64; 3]>,
    /// `(voxel key, index in points)`, sorted per frame.
    keyed: Vec<(u64, usize)>,
    /// Occupied voxels' keys, ascending.
    voxels: Vec<u64>,
    /// Start of each voxel's run in `keyed`, and the end.
    voxel_starts: Vec<usize>,
    /// Union-find forest over the voxels.
    parent: Vec<usize>,
    /// Cluster index of each root voxel.
    cluster_of: Vec<usize>,
    clusters: Vec<Cluster>,
    report: ObstacleReport,
}

impl ObstacleDetector {
    /// A detector with buffers for clouds of `expected_points` (e.g. the
    /// camera's width × height); larger clouds grow them once.
    pub fn new(config: DetectorConfig, expected_points: usize) -> Result<Self, ParamError> {
        config.validate()?;
        let n = expected_points;
        Ok(Self {
            config,
            points: Vec::with_capacity(n),
            keyed: Vec::with_capacity(n),
            voxels: Vec::with_capacity(n),
            voxel_starts: Vec::with_capacity(n + 1),
            parent: Vec::with_capacity(n),
            cluster_of: Vec::with_capacity(n),
            clusters: Vec::with_capacity(n),
            report: ObstacleReport {
                obstacles: Vec::with_capacity(n),
                ..ObstacleReport::default()
            },
        })
    }

    /// The configuration.
    pub fn config(&self) -> &DetectorConfig {
        &self.config
    }

    /// The last frame's report.
    pub fn report(&self) -> &ObstacleReport {
        &self.report
    }

    /// Detects the obstacles of one frame.
    ///
    /// `points` are in the sensor frame (x forward, y left, z up), e.g.
    /// `cloud.iter().map(|p| [p.x, p.y, p.z])` straight over the shared-memory
    /// sample; `sensor_in_world` is the sensor's pose when the frame was
    /// taken, `leader` the leader's heading frame the report is given in,
    /// `members` the fleet members' world positions (the leader's own may be
    /// among them).
    pub fn detect(
        &mut self,
        points: impl IntoIterator<Item = [f32; 3]>,
        sensor_in_world: &Isometry3<f64>,
        leader: &HeadingFrame,
        members: &[[f64; 3]],
    ) -> &ObstacleReport {
        self.points.clear();
        self.keyed.clear();
        self.voxels.clear();
        self.voxel_starts.clear();
        self.parent.clear();
        self.cluster_of.clear();
        self.clusters.clear();
        self.report.obstacles.clear();
        let mut counts = PointCounts::default();

        let c = &self.config;
        let exclusion_squared = (c.member_radius_m + c.member_margin_m).powi(2);
        for [x, y, z] in points {
            counts.total += 1;
            if !(x.is_finite() && y.is_finite() && z.is_finite()) {
                counts.non_finite += 1;
                continue;
            }
            let world = sensor_in_world * Point3::new(f64::from(x), f64::from(y), f64::from(z));
            let world = [world.x, world.y, world.z];
            if members
                .iter()
                .any(|m| squared_distance(world, *m) <= exclusion_squared)
            {
                counts.on_member += 1;
                continue;
            }
            if world[2] <= c.ground_height_m {
                counts.ground += 1;
                continue;
            }
            let local = leader.to_local(world);
            if !(local[0] > 0.0
                && local[0] <= c.forward_range_m
                && local[1].abs() <= c.lateral_half_width_m
                && local[2].abs() <= c.vertical_half_height_m)
            {
                counts.outside += 1;
                continue;
            }
            self.keyed
                .push((voxel_key(local, c.voxel_size_m), self.points.len()));
            self.points.push(local);
        }

        self.cluster_voxels();
        for (voxel, run) in self.voxel_starts.windows(2).enumerate() {
            let root = find(&mut self.parent, voxel);
            if self.cluster_of[root] == usize::MAX {
                self.cluster_of[root] = self.clusters.len();
                self.clusters.push(Cluster::EMPTY);
            }
            let cluster = &mut self.clusters[self.cluster_of[root]];
            for &(_, point) in &self.keyed[run[0]..run[1]] {
                cluster.add(self.points[point]);
            }
        }
        for cluster in &self.clusters {
            if cluster.points >= self.config.min_cluster_points {
                counts.in_obstacles += cluster.points;
                self.report.obstacles.push(cluster.obstacle());
            } else {
                counts.noise += cluster.points;
            }
        }
        self.report.counts = counts;
        self.report.finish(
            self.config.both_sides_distance_m,
            self.config.both_sides_height_m,
        );
        &self.report
    }

    /// Groups the keyed points by voxel and joins neighbouring voxels.
    fn cluster_voxels(&mut self) {
        self.keyed.sort_unstable();
        for (i, &(key, _)) in self.keyed.iter().enumerate() {
            if self.voxels.last() != Some(&key) {
                self.voxels.push(key);
                self.voxel_starts.push(i);
            }
        }
        self.voxel_starts.push(self.keyed.len());
        self.parent.extend(0..self.voxels.len());
        self.cluster_of.resize(self.voxels.len(), usize::MAX);
        for voxel in 0..self.voxels.len() {
            let key = self.voxels[voxel];
            for delta in NEIGHBOURS {
                let later = &self.voxels[voxel + 1..];
                if let Ok(offset) = later.binary_search(&(key + delta)) {
                    union(&mut self.parent, voxel, voxel + 1 + offset);
                }
            }
        }
    }
}

/// The voxel of a point of the region of interest: three 21-bit fields,
/// ordered x, y, z (validation keeps each coordinate inside its field).
fn voxel_key(p: [f64; 3], voxel_size_m: f64) -> u64 {
    let field = |c: f64| ((c / voxel_size_m).floor() as i64 + KEY_OFFSET) as u64;
    (field(p[0]) << 42) | (field(p[1]) << 21) | field(p[2])
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

fn union(parent: &mut [usize], a: usize, b: usize) {
    let (a, b) = (find(parent, a), find(parent, b));
    parent[a.max(b)] = a.min(b);
}

fn squared_distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|axis| (a[axis] - b[axis]).powi(2)).sum()
}

fn norm(p: [f64; 3]) -> f64 {
    squared_distance(p, [0.0; 3]).sqrt()
}

#[cfg(test)]
mod tests {
    use nalgebra::{Translation3, UnitQuaternion};

    use super::*;

    /// Points filling the box `center ± half` on a `step` grid (world, m).
    fn solid_box(center: [f64; 3], half: [f64; 3], step: f64) -> Vec<[f64; 3]> {
        let counts = half.map(|h| (2.0 * h / step).round() as usize + 1);
        let mut points = Vec::new();
        for i in 0..counts[0] {
            for j in 0..counts[1] {
                for k in 0..counts[2] {
                    let at = |axis: usize, n: usize| center[axis] - half[axis] + step * n as f64;
                    points.push([at(0, i), at(1, j), at(2, k)]);
                }
            }
        }
        points
    }

    /// World points as the sensor at `sensor` sees them.
    fn cloud(sensor: &Isometry3<f64>, world: &[[f64; 3]]) -> Vec<[f32; 3]> {
        world
            .iter()
            .map(|&[x, y, z]| {
                let p = sensor.inverse_transform_point(&Point3::new(x, y, z));
                [p.x as f32, p.y as f32, p.z as f32]
            })
            .collect()
    }

    /// A leader at 2 m height facing +x, its sensor at its centre.
    fn leader_at(origin: [f64; 3], yaw_rad: f64) -> (HeadingFrame, Isometry3<f64>) {
        let sensor = Isometry3::from_parts(
            Translation3::from(origin),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_rad),
        );
        (HeadingFrame { origin, yaw_rad }, sensor)
    }

    fn detector() -> ObstacleDetector {
        ObstacleDetector::new(DetectorConfig::default(), 1000).unwrap()
    }

    fn assert_near(a: f64, b: f64, tolerance: f64) {
        assert!((a - b).abs() <= tolerance, "{a} vs {b}");
    }

    #[test]
    fn empty_cloud_has_no_obstacles() {
        let (leader, sensor) = leader_at([0.0, 0.0, 2.0], 0.0);
        let report = detector().detect([], &sensor, &leader, &[]).clone();
        assert_eq!(report.closest(), None);
        assert!(report.obstacles().is_empty() && !report.both_sides_within);
        assert_eq!(report.counts, PointCounts::default());
    }

    #[test]
    fn two_boxes_are_two_obstacles_and_the_closest_is_on_the_right() {
        let (leader, sensor) = leader_at([0.0, 0.0, 2.0], 0.0);
        let mut world = solid_box([2.0, -0.8, 2.0], [0.2, 0.2, 0.3], 0.05);
        let right = world.len();
        world.extend(solid_box([3.5, 1.0, 2.5], [0.3, 0.3, 0.3], 0.05));
        let points = cloud(&sensor, &world);
        let mut detector = detector();
        let report = detector.detect(points.iter().copied(), &sensor, &leader, &[]);
        assert_eq!(report.obstacles().len(), 2);
        let closest = report.closest().unwrap();
        assert_eq!(closest.points, right);
        // Nearest corner (1.8, −0.6, 2.0) − leader (0, 0, 2).
        for (got, want) in closest.nearest.iter().zip([1.8, -0.6, 0.0]) {
            assert_near(*got, want, 1e-5);
        }
        assert_near(closest.distance_m, (1.8f64.powi(2) + 0.36).sqrt(), 1e-5);
        assert!(closest.lateral_m() < 0.0 && closest.bearing_rad < 0.0);
        assert_near(closest.centroid[0], 2.0, 1e-5);
        assert_near(closest.min[1], -1.0, 1e-5);
        assert_near(closest.max[2], 0.3, 1e-5);
        let far = report.obstacles()[1];
        assert!(far.lateral_m() > 0.0 && far.vertical_m() > 0.0);
        assert_near(far.nearest[0], 3.2, 1e-5);
        assert_eq!(closest.fuzzy_inputs()[1], closest.lateral_m());
        // Nearest points 0.6 m right and 0.85 m left: a gap too narrow to
        // pass abreast.
        assert!(report.both_sides_within);
        assert_eq!(report.counts.in_obstacles, world.len());
    }

    #[test]
    fn a_workers_points_are_removed() {
        let (leader, sensor) = leader_at([0.0, 0.0, 2.0], 0.0);
        let worker = [1.5, 0.3, 2.0];
        let mut world = solid_box(worker, [0.18, 0.18, 0.05], 0.03);
        let on_worker = world.len();
        world.extend(solid_box([3.0, 0.0, 2.0], [0.1, 0.5, 0.5], 0.05));
        let points = cloud(&sensor, &world);
        let mut detector = detector();
        let blind = detector.detect(points.iter().copied(), &sensor, &leader, &[]);
        assert_eq!(blind.obstacles().len(), 2);
        assert_near(blind.closest().unwrap().distance_m, 1.5 - 0.18, 0.05);
        let members = [leader.origin, worker];
        let report = detector.detect(points.iter().copied(), &sensor, &leader, &members);
        assert_eq!(report.obstacles().len(), 1);
        assert_eq!(report.counts.on_member, on_worker);
        assert_near(report.closest().unwrap().nearest[0], 2.9, 1e-5);
    }

    #[test]
    fn obstacles_on_both_sides_within_a_metre_to_the_side_are_the_safe_mode_condition() {
        let (leader, sensor) = leader_at([0.0, 0.0, 2.0], 0.0);
        let report_for = |left_y: f64, right_y: f64, ahead: f64| {
            let mut world = solid_box([ahead, left_y, 2.0], [0.1, 0.1, 0.4], 0.04);
            world.extend(solid_box([ahead, right_y, 2.0], [0.1, 0.1, 0.4], 0.04));
            let points = cloud(&sensor, &world);
            detector()
                .detect(points.iter().copied(), &sensor, &leader, &[])
                .clone()
        };
        let gap = report_for(0.5, -0.5, 0.7);
        assert_eq!(gap.obstacles().len(), 2);
        assert!(gap.both_sides_within);
        // Far ahead, but a gap all the same.
        assert!(report_for(0.5, -0.5, 3.0).both_sides_within);
        assert!(!report_for(1.3, -0.5, 1.5).both_sides_within, "too wide");
        assert!(!report_for(0.8, 0.3, 0.6).both_sides_within, "one side");
        // The same test on given obstacles.
        let (left, right) = (
            Obstacle::point([2.6, 0.6, 0.0]),
            Obstacle::point([2.6, -0.6, 0.1]),
        );
        let within = |distance: f64| DetectorConfig {
            both_sides_distance_m: distance,
            ..DetectorConfig::default()
        };
        assert!(ObstacleReport::new(&[left, right], &within(1.0)).both_sides_within);
        assert!(!ObstacleReport::new(&[left, right], &within(0.5)).both_sides_within);
        assert!(!ObstacleReport::new(&[left, left], &within(1.0)).both_sides_within);
        // Not beside the leader: one of them well below its level.
        let below = Obstacle::point([2.6, -0.6, -0.8]);
        assert!(!ObstacleReport::new(&[left, below], &within(1.0)).both_sides_within);
    }

    #[test]
    fn points_without_a_return_are_skipped_and_counted() {
        let (leader, sensor) = leader_at([0.0, 0.0, 2.0], 0.0);
        let world = solid_box([2.0, 0.0, 2.0], [0.1, 0.1, 0.1], 0.05);
        let mut points = cloud(&sensor, &world);
        points.push([f32::NAN; 3]);
        points.insert(0, [1.0, f32::NAN, 0.0]);
        points.push([f32::INFINITY, 0.0, 0.0]);
        let mut detector = detector();
        let report = detector.detect(points.iter().copied(), &sensor, &leader, &[]);
        assert_eq!(report.counts.non_finite, 3);
        assert_eq!(report.counts.total, world.len() + 3);
        assert_eq!(report.obstacles().len(), 1);
        assert_eq!(report.closest().unwrap().points, world.len());
    }

    #[test]
    fn the_report_is_in_the_leaders_heading_frame() {
        // Leader at (5, 5, 1.5) facing +y, its sensor 10 cm ahead and
        // pitched down 20°: a box 2 m ahead and 0.5 m to its right.
        let (leader, _) = leader_at([5.0, 5.0, 1.5], std::f64::consts::FRAC_PI_2);
        let sensor = Isometry3::from_parts(
            Translation3::new(5.0, 5.1, 1.5),
            UnitQuaternion::from_euler_angles(0.0, 20f64.to_radians(), std::f64::consts::FRAC_PI_2),
        );
        let world = solid_box([5.5, 7.0, 1.5], [0.1, 0.1, 0.1], 0.05);
        let points = cloud(&sensor, &world);
        let mut detector = detector();
        let report = detector.detect(points.iter().copied(), &sensor, &leader, &[]);
        let closest = report.closest().unwrap();
        for (got, want) in closest.centroid.iter().zip([2.0, -0.5, 0.0]) {
            assert_near(*got, want, 1e-5);
        }
        assert_near(closest.nearest[0], 1.9, 1e-5);
    }

    #[test]
    fn the_ground_and_points_outside_the_region_are_dropped() {
        let (leader, sensor) = leader_at([0.0, 0.0, 1.0], 0.0);
        let ground = solid_box([2.0, 0.0, 0.0], [1.0, 1.0, 0.0], 0.1);
        let behind = solid_box([-1.0, 0.0, 1.0], [0.1, 0.1, 0.1], 0.05);
        let beyond = solid_box([6.0, 0.0, 1.0], [0.1, 0.1, 0.1], 0.05);
        let aside = solid_box([2.0, 3.0, 1.0], [0.1, 0.1, 0.1], 0.05);
        let mut world = ground.clone();
        for part in [&behind, &beyond, &aside] {
            world.extend_from_slice(part);
        }
        let points = cloud(&sensor, &world);
        let mut detector = detector();
        let report = detector.detect(points.iter().copied(), &sensor, &leader, &[]);
        assert!(report.obstacles().is_empty());
        assert_eq!(report.counts.ground, ground.len());
        assert_eq!(report.counts.outside, 3 * behind.len());
    }

    #[test]
    fn clusters_split_at_wide_gaps_and_small_ones_are_noise() {
        let (leader, sensor) = leader_at([0.0, 0.0, 2.0], 0.0);
        // Two slabs 0.4 m apart (> 2√3 voxels), two 8 cm apart (< 1 voxel).
        let mut world = solid_box([2.0, 1.0, 2.0], [0.05, 0.2, 0.2], 0.05);
        world.extend(solid_box([2.5, 1.0, 2.0], [0.05, 0.2, 0.2], 0.05));
        world.extend(solid_box([2.0, -1.0, 2.0], [0.05, 0.2, 0.2], 0.05));
        world.extend(solid_box([2.18, -1.0, 2.0], [0.05, 0.2, 0.2], 0.05));
        world.push([4.0, 0.0, 2.0]);
        world.push([4.02, 0.0, 2.0]);
        let points = cloud(&sensor, &world);
        let mut detector = detector();
        let report = detector.detect(points.iter().copied(), &sensor, &leader, &[]);
        assert_eq!(report.obstacles().len(), 3);
        assert_eq!(report.counts.noise, 2);
        let merged = report.obstacles().iter().filter(|o| o.lateral_m() < 0.0);
        assert_eq!(merged.map(|o| o.points).collect::<Vec<_>>(), [2 * 243]);
    }

    #[test]
    fn buffers_are_reused_frame_after_frame() {
        let (leader, sensor) = leader_at([0.0, 0.0, 2.0], 0.0);
        let world = solid_box([2.0, 0.0, 2.0], [0.3, 1.0, 0.5], 0.05);
        let points = cloud(&sensor, &world);
        let mut detector = ObstacleDetector::new(DetectorConfig::default(), points.len()).unwrap();
        let capacities = |d: &ObstacleDetector| {
            [
                d.points.capacity(),
                d.keyed.capacity(),
                d.voxels.capacity(),
                d.voxel_starts.capacity(),
                d.parent.capacity(),
                d.cluster_of.capacity(),
                d.clusters.capacity(),
                d.report.obstacles.capacity(),
            ]
        };
        let reserved = capacities(&detector);
        let first = detector
            .detect(points.iter().copied(), &sensor, &leader, &[])
            .clone();
        for _ in 0..3 {
            let again = detector.detect(points.iter().copied(), &sensor, &leader, &[]);
            assert_eq!(*again, first);
        }
        assert_eq!(capacities(&detector), reserved);
        assert_eq!(first.obstacles().len(), 1);
    }

    #[test]
    fn invalid_configurations_are_rejected() {
        let reject = |config: DetectorConfig| ObstacleDetector::new(config, 10).unwrap_err().field;
        let base = DetectorConfig::default();
        assert_eq!(
            reject(DetectorConfig {
                member_radius_m: 0.0,
                ..base
            }),
            "member_radius_m"
        );
        assert_eq!(
            reject(DetectorConfig {
                ground_height_m: f64::NAN,
                ..base
            }),
            "ground_height_m"
        );
        assert_eq!(
            reject(DetectorConfig {
                voxel_size_m: 1e-9,
                ..base
            }),
            "voxel_size_m"
        );
        assert_eq!(
            reject(DetectorConfig {
                min_cluster_points: 0,
                ..base
            }),
            "min_cluster_points"
        );
        let no_ground = DetectorConfig {
            ground_height_m: f64::NEG_INFINITY,
            ..base
        };
        assert!(ObstacleDetector::new(no_ground, 0).is_ok());
    }
}

//! The formation function of quadral-fuzzy-formation §III-D (Fig. 10), run by
//! the leader every tick: the leader's pose and its obstacle report in, the
//! mode, the deviation angles and every worker's desired position out.
//!
//! ```text
//! from     when                                                    then
//! Cruiser  obstacles on both sides within 1 m (perception)         Safe
//! Safe     none for clear_time_s and formation depth + margin flown Cruiser
//! ```
//!
//! * **Cruiser** (Fig. 12.A): the arc of [`CruiserShape`], rotated by the
//!   deviation angles of [`formation_deviation`] when "the perception sensor
//!   identifies only one obstacle in front of the leader" (§III-D; the
//!   reading is [`DeviationInput`]), zero otherwise.
//! * **Safe** (Fig. 12.B): the single file of [`LineShape`], not deviated:
//!   its point is that every drone passes where the leader passed, which a
//!   rotation would undo. `δroll`, which eq. 5 applies "only in safe formation
//!   mode", is 0: the paper gives no input for it, and the line lies on the
//!   leader's x axis, which a roll leaves unchanged anyway.
//!
//! **Hysteresis.** Safe mode is entered as soon as the condition holds (it
//! is the safe action) and left only when it has not held for
//! `clear_time_s` *and* the leader has flown, since it last held, the
//! distance its obstacles then were ahead of it, plus the formation's depth
//! (its farthest worker's distance behind it), plus `clear_margin_m`: by then
//! the last worker has passed the gap the leader saw, which the camera,
//! looking ahead (69° wide), stops seeing while the leader is still short of
//! it. Either criterion alone is had by
//! setting the other to 0. The same rule holds a deviation after its obstacle
//! leaves the view: the workers would otherwise swing back into an obstacle
//! they have not passed yet.
//!
//! **Smoothing.** The fuzzy angles jump when the closest obstacle changes,
//! a cluster splits, or the input crosses a narrow set (Table 3's "far" is
//! 0.4 m wide); a worker `r` from the leader moves `r·ω` for an angle rate
//! `ω`. The applied angles therefore follow their target at most
//! `max_deviation_rate_radps`, which sets the workers' swing speed. On a mode
//! switch the shape itself jumps (the workers fly to their new places) and
//! the angles restart from 0.

use crate::InputError;
use crate::fuzzy::FuzzySystem;
use crate::fuzzy::formation::formation_deviation;
use crate::perception::ObstacleReport;
use crate::wavefront::{ParamError, non_negative};

use super::geometry::{CruiserShape, Deviation, HeadingFrame, LineShape, Shape, desired_positions};

/// The formation's mode (§III-D).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FormationMode {
    /// Fig. 12.A, deviated around single obstacles.
    #[default]
    Cruiser,
    /// Fig. 12.B, the line through a gap.
    Safe,
}

/// Which obstacles deviate the cruiser formation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DeviationInput {
    /// §III-D as written: only when the report holds exactly one obstacle
    /// ("only one obstacle in front of the leader"); two or more that do not
    /// make safe mode leave the formation undeviated.
    #[default]
    SingleObstacle,
    /// The closest obstacle whenever there is one: the paper's "only one"
    /// read as the contrast with safe mode's "two or more" on both sides.
    Closest,
}

/// Configuration of [`FormationMaintenance`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaintenanceConfig {
    /// The cruiser shape.
    pub cruiser: CruiserShape,
    /// The safe-mode line.
    pub line: LineShape,
    /// Which obstacles deviate the cruiser formation.
    pub deviation_input: DeviationInput,
    /// Largest rate of each deviation angle [rad/s], > 0, may be infinite;
    /// 0.35 (20°/s: 0.5 m/s at 1.5 m, below the workers' top v_x of 0.68 m/s).
    pub max_deviation_rate_radps: f64,
    /// Time the obstacles must have been gone to leave safe mode or release a
    /// deviation [s], ≥ 0; 1.
    pub clear_time_s: f64,
    /// Distance beyond the formation's depth the leader must have flown since
    /// the obstacles were last seen [m], ≥ 0; 0.5.
    pub clear_margin_m: f64,
}

impl Default for MaintenanceConfig {
    fn default() -> Self {
        Self {
            cruiser: CruiserShape::default(),
            line: LineShape::default(),
            deviation_input: DeviationInput::default(),
            max_deviation_rate_radps: 0.35,
            clear_time_s: 1.0,
            clear_margin_m: 0.5,
        }
    }
}

impl MaintenanceConfig {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), ParamError> {
        Shape::Cruiser(self.cruiser).validate()?;
        Shape::Line(self.line).validate()?;
        if self.max_deviation_rate_radps.is_nan() || self.max_deviation_rate_radps <= 0.0 {
            return Err(ParamError::new(
                "max_deviation_rate_radps",
                self.max_deviation_rate_radps,
                "> 0",
            ));
        }
        non_negative("clear_time_s", self.clear_time_s)?;
        non_negative("clear_margin_m", self.clear_margin_m)
    }
}

/// One tick's result; the desired positions go to the caller's buffer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FormationOutput {
    /// The mode after this tick.
    pub mode: FormationMode,
    /// Mode switches since construction.
    pub switches: u64,
    /// The deviation angles applied.
    pub deviation: Deviation,
    /// Their target: the fuzzy system's output, or the one held.
    pub deviation_target: Deviation,
}

/// The velocity of a worker's place between two references `dt_s` apart, the
/// feed-forward the leader sends with it: the place's finite difference, or zero
/// across a switch of formation (cruiser ↔ safe line), where the place jumps to
/// another slot rather than moving (quadral-fuzzy: 5.6 m in 50 ms, a
/// 110 m/s "velocity" the worker would chase for one period).
pub fn place_velocity(
    previous: &[f64; 3],
    current: &[f64; 3],
    dt_s: f64,
    switched: bool,
) -> [f64; 3] {
    if switched || dt_s.is_nan() || dt_s <= 0.0 {
        return [0.0; 3];
    }
    [0, 1, 2].map(|i| (current[i] - previous[i]) / dt_s)
}

/// Time since a condition last held, where the leader then was, and how far
/// ahead of it its obstacles were (the leader must pass them too).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Clearance {
    time_s: f64,
    /// The leader's position when it last held; `None`: never held.
    held_at: Option<[f64; 3]>,
    ahead_m: f64,
}

impl Clearance {
    const CLEAR: Self = Self {
        time_s: f64::INFINITY,
        held_at: None,
        ahead_m: 0.0,
    };

    /// Holding now, with the leader at `at`, for obstacles up to `ahead_m`
    /// ahead of it.
    fn held(at: [f64; 3], ahead_m: f64) -> Self {
        Self {
            time_s: 0.0,
            held_at: Some(at),
            ahead_m: ahead_m.max(0.0),
        }
    }

    fn advance(&mut self, dt_s: f64) {
        self.time_s += dt_s;
    }

    /// Gone for `time_s`, and the leader, now at `leader`, past the obstacles
    /// by `distance_m`. Measured as the distance from where it last held, not
    /// the path flown: summed over ticks, pose noise alone would add metres.
    fn cleared(&self, time_s: f64, distance_m: f64, leader: [f64; 3]) -> bool {
        let away = self.held_at.map_or(f64::INFINITY, |at| {
            (0..3)
                .map(|axis| (leader[axis] - at[axis]).powi(2))
                .sum::<f64>()
                .sqrt()
        });
        self.time_s >= time_s && away >= distance_m + self.ahead_m
    }
}

/// The formation function of Fig. 10 for a fixed number of workers.
#[derive(Debug, Clone)]
pub struct FormationMaintenance {
    config: MaintenanceConfig,
    deviation_system: FuzzySystem,
    cruiser: Vec<[f64; 3]>,
    line: Vec<[f64; 3]>,
    /// Distances to fly clear of what was seen: each shape's depth + the
    /// margin (the cruiser's releases a deviation, the line's leaves safe mode).
    cruiser_clear_m: f64,
    line_clear_m: f64,
    mode: FormationMode,
    switches: u64,
    deviation: Deviation,
    target: Deviation,
    since_both_sides: Clearance,
    since_deviating: Clearance,
}

impl FormationMaintenance {
    /// A cruiser formation of `workers` workers, undeviated.
    pub fn new(config: MaintenanceConfig, workers: usize) -> Result<Self, ParamError> {
        config.validate()?;
        let shape = |shape: Shape| {
            let mut vd = vec![[0.0; 3]; workers];
            shape.displacements(&mut vd);
            vd
        };
        let cruiser = shape(Shape::Cruiser(config.cruiser));
        let line = shape(Shape::Line(config.line));
        let clear =
            |vd: &[[f64; 3]]| vd.iter().map(|v| -v[0]).fold(0.0, f64::max) + config.clear_margin_m;
        Ok(Self {
            cruiser_clear_m: clear(&cruiser),
            line_clear_m: clear(&line),
            config,
            deviation_system: formation_deviation(),
            cruiser,
            line,
            mode: FormationMode::Cruiser,
            switches: 0,
            deviation: Deviation::ZERO,
            target: Deviation::ZERO,
            since_both_sides: Clearance::CLEAR,
            since_deviating: Clearance::CLEAR,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &MaintenanceConfig {
        &self.config
    }

    /// The number of workers.
    pub fn workers(&self) -> usize {
        self.cruiser.len()
    }

    /// The current mode.
    pub fn mode(&self) -> FormationMode {
        self.mode
    }

    /// Mode switches since construction.
    pub fn switches(&self) -> u64 {
        self.switches
    }

    /// One tick of `dt_s`: the leader's heading frame and this tick's
    /// obstacle report in; the workers' desired world positions written to
    /// `positions` (one per worker, in worker order).
    ///
    /// # Panics
    ///
    /// If `positions` does not hold one entry per worker.
    pub fn update(
        &mut self,
        dt_s: f64,
        leader: &HeadingFrame,
        report: &ObstacleReport,
        positions: &mut [[f64; 3]],
    ) -> Result<FormationOutput, InputError> {
        assert_eq!(positions.len(), self.workers(), "one position per worker");
        if !(dt_s > 0.0 && dt_s.is_finite()) {
            return Err(InputError::InvalidTimeStep(dt_s));
        }
        if !(leader.origin.iter().all(|c| c.is_finite()) && leader.yaw_rad.is_finite()) {
            return Err(InputError::NonFinite);
        }
        // The fuzzy system is the only fallible step left: evaluate it first
        // so that an error leaves the state untouched.
        let single = report.obstacles().len() == 1;
        let deviating = match self.config.deviation_input {
            DeviationInput::SingleObstacle if single => report.closest(),
            DeviationInput::Closest => report.closest(),
            DeviationInput::SingleObstacle => None,
        };
        let fuzzy_target = match deviating {
            Some(obstacle) => {
                let mut degrees = [0.0; 2];
                self.deviation_system
                    .evaluate(&obstacle.fuzzy_inputs(), &mut degrees)?;
                let [yaw, pitch] = degrees.map(f64::to_radians);
                let deviation = Deviation {
                    roll_rad: 0.0,
                    pitch_rad: pitch,
                    yaw_rad: yaw,
                };
                Some((deviation, obstacle.nearest[0]))
            }
            None => None,
        };

        let time = self.config.clear_time_s;

        self.since_both_sides.advance(dt_s);
        if report.both_sides_within {
            let ahead = report
                .obstacles()
                .iter()
                .map(|o| o.nearest[0])
                .fold(0.0, f64::max);
            self.since_both_sides = Clearance::held(leader.origin, ahead);
        }
        let next = match self.mode {
            FormationMode::Cruiser if report.both_sides_within => FormationMode::Safe,
            FormationMode::Safe
                if self
                    .since_both_sides
                    .cleared(time, self.line_clear_m, leader.origin) =>
            {
                FormationMode::Cruiser
            }
            mode => mode,
        };
        if next != self.mode {
            self.mode = next;
            self.switches += 1;
            self.deviation = Deviation::ZERO;
            self.target = Deviation::ZERO;
            self.since_deviating = Clearance::CLEAR;
        }

        let vd = match self.mode {
            FormationMode::Cruiser => {
                self.since_deviating.advance(dt_s);
                if let Some((target, ahead)) = fuzzy_target {
                    self.target = target;
                    self.since_deviating = Clearance::held(leader.origin, ahead);
                } else if self
                    .since_deviating
                    .cleared(time, self.cruiser_clear_m, leader.origin)
                {
                    self.target = Deviation::ZERO;
                }
                let step = self.config.max_deviation_rate_radps * dt_s;
                let toward = |from: f64, to: f64| from + (to - from).clamp(-step, step);
                self.deviation = Deviation {
                    roll_rad: 0.0,
                    pitch_rad: toward(self.deviation.pitch_rad, self.target.pitch_rad),
                    yaw_rad: toward(self.deviation.yaw_rad, self.target.yaw_rad),
                };
                &self.cruiser
            }
            FormationMode::Safe => &self.line,
        };
        desired_positions(leader, &self.deviation, vd, positions);
        Ok(FormationOutput {
            mode: self.mode,
            switches: self.switches,
            deviation: self.deviation,
            deviation_target: self.target,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::Obstacle;

    const DT: f64 = 0.05;

    #[test]
    fn a_place_s_velocity_is_its_difference_except_across_a_switch() {
        let (a, b) = ([0.0, 1.0, 2.0], [0.1, 0.8, 2.0]);
        let v = place_velocity(&a, &b, 0.05, false);
        assert!((v[0] - 2.0).abs() < 1e-12 && (v[1] + 4.0).abs() < 1e-12 && v[2] == 0.0);
        assert_eq!(place_velocity(&a, &[5.6, 1.0, 2.0], 0.05, true), [0.0; 3]);
        assert_eq!(place_velocity(&a, &b, 0.0, false), [0.0; 3]);
    }

    fn maintenance(workers: usize) -> FormationMaintenance {
        FormationMaintenance::new(MaintenanceConfig::default(), workers).unwrap()
    }

    fn leader_at(x: f64) -> HeadingFrame {
        HeadingFrame {
            origin: [x, 1.0, 2.0],
            yaw_rad: 0.4,
        }
    }

    fn report(obstacles: &[Obstacle]) -> ObstacleReport {
        ObstacleReport::new(obstacles, &crate::perception::DetectorConfig::default())
    }

    fn both_sides() -> ObstacleReport {
        report(&[
            Obstacle::point([0.7, 0.4, 0.0]),
            Obstacle::point([0.7, -0.4, 0.0]),
        ])
    }

    fn cruiser_positions(leader: &HeadingFrame, deviation: &Deviation) -> [[f64; 3]; 3] {
        let mut vd = [[0.0; 3]; 3];
        Shape::Cruiser(CruiserShape::default()).displacements(&mut vd);
        let mut wdp = [[0.0; 3]; 3];
        desired_positions(leader, deviation, &vd, &mut wdp);
        wdp
    }

    #[test]
    fn cruiser_without_obstacles_is_the_geometry() {
        let mut formation = maintenance(3);
        let mut positions = [[f64::NAN; 3]; 3];
        for tick in 0..20 {
            let leader = leader_at(0.1 * f64::from(tick));
            let out = formation
                .update(DT, &leader, &report(&[]), &mut positions)
                .unwrap();
            assert_eq!(out.mode, FormationMode::Cruiser);
            assert_eq!(out.deviation, Deviation::ZERO);
            assert_eq!(positions, cruiser_positions(&leader, &Deviation::ZERO));
        }
        assert_eq!(formation.switches(), 0);
    }

    #[test]
    fn an_obstacle_on_the_left_swings_the_formation_right_at_a_limited_rate() {
        let mut formation = maintenance(3);
        let left = report(&[Obstacle::point([1.2, 0.6, 0.0])]);
        let leader = leader_at(0.0);
        let undeviated = cruiser_positions(&leader, &Deviation::ZERO);
        let mut positions = [[0.0; 3]; 3];
        let first = formation
            .update(DT, &leader, &left, &mut positions)
            .unwrap();
        assert!(first.deviation_target.yaw_rad > 0.5, "{first:?}");
        assert!((first.deviation.yaw_rad - 0.35 * DT).abs() < 1e-12);
        let mut out = first;
        for _ in 0..100 {
            out = formation
                .update(DT, &leader, &left, &mut positions)
                .unwrap();
        }
        assert_eq!(out.deviation, out.deviation_target);
        let local = |wdp: &[[f64; 3]; 3]| wdp.map(|w| leader.to_local(w));
        let (now, before) = (local(&positions), local(&undeviated));
        // Swung to the leader's right, away from the obstacle: the middle
        // worker, straight behind before, and the formation as a whole. Same
        // distances; level (the obstacle is level with the leader).
        let mean_y = |ws: &[[f64; 3]; 3]| ws.iter().map(|w| w[1]).sum::<f64>() / 3.0;
        assert!(
            mean_y(&now) < mean_y(&before) - 0.15,
            "{now:?} vs {before:?}"
        );
        assert!(now[1][1] < -0.2);
        let norm = |v: [f64; 3]| v.iter().map(|c| c * c).sum::<f64>().sqrt();
        for (now, before) in now.iter().zip(&before) {
            assert!((norm(*now) - norm(*before)).abs() < 1e-12);
            assert!(now[2].abs() < 1e-12);
        }
        let right = report(&[Obstacle::point([1.2, -0.6, 0.0])]);
        let out = formation
            .update(DT, &leader, &right, &mut positions)
            .unwrap();
        assert!(out.deviation_target.yaw_rad < -0.5);
    }

    #[test]
    fn a_deviation_is_held_until_the_formation_has_passed() {
        let mut formation = maintenance(3);
        let left = report(&[Obstacle::point([1.2, 0.6, 0.0])]);
        let mut positions = [[0.0; 3]; 3];
        let mut x = 0.0;
        for _ in 0..60 {
            formation
                .update(DT, &leader_at(x), &left, &mut positions)
                .unwrap();
        }
        let held = formation
            .update(DT, &leader_at(x), &report(&[]), &mut positions)
            .unwrap();
        assert!(held.deviation_target.yaw_rad > 0.5);
        // Hovering: time passes, no distance; then flying 0.1 m per tick the
        // target drops after the obstacle's 1.2 m ahead + the depth (1.5 m) +
        // 0.5 m.
        for _ in 0..40 {
            let out = formation
                .update(DT, &leader_at(x), &report(&[]), &mut positions)
                .unwrap();
            assert_eq!(out.deviation_target, held.deviation_target);
        }
        let mut released_after = None;
        for tick in 1..=40 {
            x += 0.1;
            let out = formation
                .update(DT, &leader_at(x), &report(&[]), &mut positions)
                .unwrap();
            if out.deviation_target == Deviation::ZERO && released_after.is_none() {
                released_after = Some(tick);
            }
        }
        assert!(
            matches!(released_after, Some(32..=33)),
            "{released_after:?}"
        );
    }

    #[test]
    fn obstacles_on_both_sides_line_the_formation_up_until_clear() {
        let mut formation = maintenance(3);
        let mut positions = [[0.0; 3]; 3];
        let mut x = 0.0;
        let mut tick = |formation: &mut FormationMaintenance, report: &ObstacleReport| {
            x += 0.02;
            let out = formation
                .update(DT, &leader_at(x), report, &mut positions)
                .unwrap();
            (out, leader_at(x), positions)
        };
        let (out, leader, wdp) = tick(&mut formation, &both_sides());
        assert_eq!((out.mode, out.switches), (FormationMode::Safe, 1));
        assert_eq!(out.deviation, Deviation::ZERO);
        // Single file, the middle worker first, then the left, then the right.
        for (w, slot) in wdp.iter().zip([1.0, 0.0, 2.0]) {
            let local = leader.to_local(*w);
            assert!((local[0] + slot + 1.0).abs() < 1e-12, "{local:?}");
            assert!(local[1].abs() < 1e-12 && local[2].abs() < 1e-12);
        }
        // The condition flickers off and on: still safe, no new switch.
        for step in 0..50 {
            let flicker = if step % 3 == 0 {
                both_sides()
            } else {
                report(&[])
            };
            assert_eq!(tick(&mut formation, &flicker).0.mode, FormationMode::Safe);
        }
        // Clear: the gap's 0.7 m ahead + the line's depth 3 m + 0.5 m at
        // 0.02 m per tick is 210 ticks.
        let mut back_after = None;
        for step in 1..=250 {
            let (out, leader, wdp) = tick(&mut formation, &report(&[]));
            if out.mode == FormationMode::Cruiser && back_after.is_none() {
                back_after = Some(step);
                assert_eq!(out.switches, 2);
                assert_eq!(wdp, cruiser_positions(&leader, &Deviation::ZERO));
            }
        }
        assert!(matches!(back_after, Some(209..=211)), "{back_after:?}");
        assert_eq!(formation.switches(), 2);
        assert_eq!(tick(&mut formation, &both_sides()).0.switches, 3);
    }

    #[test]
    fn pose_noise_while_hovering_does_not_count_as_distance_flown() {
        let mut formation = maintenance(3);
        let mut positions = [[0.0; 3]; 3];
        let left = report(&[Obstacle::point([1.2, 0.6, 0.0])]);
        formation
            .update(DT, &leader_at(0.0), &left, &mut positions)
            .unwrap();
        // 2 mm of jitter every tick for 100 s: 10 m of path, no way flown.
        for tick in 0..2000 {
            let jitter = if tick % 2 == 0 { 0.002 } else { -0.002 };
            let out = formation
                .update(DT, &leader_at(jitter), &report(&[]), &mut positions)
                .unwrap();
            assert!(out.deviation_target.yaw_rad > 0.5, "released at {tick}");
        }
    }

    #[test]
    fn several_obstacles_deviate_only_when_configured_to() {
        let two = report(&[
            Obstacle::point([1.2, 0.6, 0.0]),
            Obstacle::point([3.0, 0.5, 0.0]),
        ]);
        assert!(!two.both_sides_within);
        let mut positions = [[0.0; 3]; 3];
        let mut paper = maintenance(3);
        let out = paper
            .update(DT, &leader_at(0.0), &two, &mut positions)
            .unwrap();
        assert_eq!(out.deviation_target, Deviation::ZERO);
        let mut closest = FormationMaintenance::new(
            MaintenanceConfig {
                deviation_input: DeviationInput::Closest,
                ..MaintenanceConfig::default()
            },
            3,
        )
        .unwrap();
        let out = closest
            .update(DT, &leader_at(0.0), &two, &mut positions)
            .unwrap();
        assert!(out.deviation_target.yaw_rad > 0.5);
    }

    #[test]
    fn an_obstacle_below_lifts_eight_workers() {
        let mut formation = maintenance(8);
        let below = report(&[Obstacle::point([1.0, 0.0, -0.8])]);
        let mut positions = [[0.0; 3]; 8];
        let leader = leader_at(0.0);
        let mut out = None;
        for _ in 0..100 {
            out = Some(
                formation
                    .update(DT, &leader, &below, &mut positions)
                    .unwrap(),
            );
        }
        assert!(out.unwrap().deviation.pitch_rad > 0.5);
        assert!(positions.iter().all(|w| w[2] > leader.origin[2] + 0.5));
    }

    #[test]
    fn bad_inputs_are_rejected_without_a_state_change() {
        let mut formation = maintenance(3);
        let mut positions = [[1.0; 3]; 3];
        assert_eq!(
            formation.update(0.0, &leader_at(0.0), &report(&[]), &mut positions),
            Err(InputError::InvalidTimeStep(0.0))
        );
        let lost = HeadingFrame {
            yaw_rad: f64::NAN,
            ..leader_at(0.0)
        };
        assert_eq!(
            formation.update(DT, &lost, &both_sides(), &mut positions),
            Err(InputError::NonFinite)
        );
        assert_eq!(positions, [[1.0; 3]; 3]);
        assert_eq!(formation.mode(), FormationMode::Cruiser);
        let bad = MaintenanceConfig {
            max_deviation_rate_radps: 0.0,
            ..MaintenanceConfig::default()
        };
        assert_eq!(
            FormationMaintenance::new(bad, 3).unwrap_err().field,
            "max_deviation_rate_radps"
        );
    }
}

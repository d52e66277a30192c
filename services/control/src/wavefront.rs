//! The wavefront planner of uav-ugv-leader-follower §3.5.2, with its obstacle
//! marking.
//!
//! **Grid.** "The entire working space is evenly covered with virtual dots at a
//! distance of 0.1 m": a 60 × 40 matrix of 10 cm cells over a 6 × 4 m field,
//! "constraints along the edges" (border walls) so that no path leaves it. The
//! field's min corner is [`WavefrontConfig::origin_m`], (−3, −2) m for the lab
//! frame centred on the floor. Cells are half-open, `[i·c, (i+1)·c)`; a point
//! within 1e-9 cell of a boundary counts as on it.
//!
//! **Marking.** On a trigger of the forward rangers "the QBot 2e placed a 30 cm
//! forward obstacle": a row of cells 30 cm ahead of the robot's front, to the
//! left of its centreline for the left sensor, to the right for the right one,
//! and a continuous wall across (60 cm in the paper) for both
//! ([`WavefrontPlanner::mark_sensor_detection`]). The corrected alternative marks
//! each echo where it was measured, on its ranger's axis
//! ([`WavefrontPlanner::mark_ranged_detection`]). Marks persist ("recorded all
//! the obstacles it encountered") until [`WavefrontPlanner::clear_obstacles`].
//!
//! **Inflation.** A marked cell means "something somewhere in this square", so
//! it blocks every cell whose centre lies within
//! [`WavefrontConfig::inflation_radius_m`] of any point of it (inclusive): a
//! robot on a free cell's centre keeps that clearance. The paper's 17.5 cm
//! (half the QBot 2e's diameter) is the default: 5 × 5 cells less the corners
//! around each mark, so a gap of fewer than 5 cells between marks closes.
//! Border walls are virtual and are not inflated.
//!
//! **Presets.** [`WavefrontConfig::paper`] has no inflation: the paper's
//! "area to the right and left of the obstacle that was half the QBot 2e's
//! diameter" is built into its wall ("theoretically requiring a 70 cm or 7 index
//! wall", the 35 cm robot plus 2 × 17.5 cm, cut to 60 cm in practice), which is
//! one cell thick, so its paths pass one cell from the marks ("too close to
//! obstacles", §4.2 limitation 3). [`WavefrontConfig::corrected`], the default,
//! inflates every mark by 17.5 cm in every direction.
//!
//! **Wavefront.** "4 neighboring points become 2, the points around these points
//! become 3, and so on": a 4-connected breadth-first distance transform; 8
//! connectivity (no corner cutting) is available. The paper counts from the
//! robot and reads the path back from the drone; here the transform is seeded at
//! the goal and the path descends it from the start, which gives the same
//! shortest paths. Among equally short next cells the descent takes the one
//! nearest the straight start–goal line, so an open field gives a staircase
//! along that line rather than an L.
//!
//! **Relaxed ends.** [`WavefrontPlanner::plan_relaxed`] serves a robot that
//! stands in the inflation of a mark it has just made and a target that lies in
//! an obstacle (the drone above a box) or beyond marks it cannot pass: it leads
//! the start out to the nearest free cell and ends at the reachable free cell
//! nearest the target.
//!
//! Every buffer is allocated once by [`WavefrontPlanner::new`]; marking and
//! re-planning reuse them.

use nalgebra::{Point2, Vector2};

/// Points this close to a cell boundary (in cells) count as on it.
const SNAP_CELLS: f64 = 1e-9;
/// Largest grid, in cells (about 16 M: a 400 × 400 m field at 0.1 m).
pub const MAX_CELLS: usize = 1 << 24;
/// Largest inflation radius, in cells.
pub const MAX_INFLATION_CELLS: f64 = 32.0;
const UNREACHED: u32 = u32::MAX;

const FOUR: [(i32, i32); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];
const EIGHT: [(i32, i32); 8] = [
    (1, 0),
    (0, 1),
    (-1, 0),
    (0, -1),
    (1, 1),
    (-1, 1),
    (-1, -1),
    (1, -1),
];

/// A planar pose: position [m] and yaw [rad], counter-clockwise from +x.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose2 {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

impl Pose2 {
    pub fn new(x: f64, y: f64, yaw: f64) -> Self {
        Self { x, y, yaw }
    }

    pub fn position(&self) -> Point2<f64> {
        Point2::new(self.x, self.y)
    }

    /// Unit vector along the heading.
    pub fn forward(&self) -> Vector2<f64> {
        Vector2::new(self.yaw.cos(), self.yaw.sin())
    }

    /// Unit vector to the robot's left.
    pub fn left(&self) -> Vector2<f64> {
        Vector2::new(-self.yaw.sin(), self.yaw.cos())
    }

    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.yaw.is_finite()
    }
}

/// A grid cell: `col` along world x, `row` along world y.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct GridCell {
    pub col: usize,
    pub row: usize,
}

impl GridCell {
    pub fn new(col: usize, row: usize) -> Self {
        Self { col, row }
    }
}

/// Which cells are a cell's neighbours in the wavefront.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Connectivity {
    /// The paper's: the 4 edge neighbours.
    #[default]
    Four,
    /// Edge and corner neighbours; a diagonal step needs both cells it passes
    /// between to be free (no corner cutting). Steps count 1 either way.
    Eight,
}

/// What occupies a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellState {
    Free,
    /// Within the inflation radius of an obstacle: blocked for planning.
    Inflated,
    /// Marked from a sensor detection (or by [`WavefrontPlanner::mark_obstacle_cell`]).
    Obstacle,
    /// The field's border.
    Wall,
}

impl CellState {
    pub fn is_free(self) -> bool {
        self == CellState::Free
    }
}

/// Where the rangers' detections are marked, in the robot frame (§3.5.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorMarking {
    /// Robot centre to its front, where the rangers sit [m]: 0.175, half the
    /// QBot 2e's 35 cm diameter.
    pub front_offset_m: f64,
    /// How far ahead of the front a trigger is marked [m]: 0.3, the trigger
    /// distance ("a continuous 60 cm obstacle appeared in the matrix 30 cm from
    /// the front of the QBot 2e").
    pub ahead_of_front_m: f64,
    /// Lateral extent of one sensor's mark from the centreline [m], rounded to
    /// whole cells (at least one). The paper's 0.3 gives its "6 indices or 60 cm"
    /// wall for both sensors.
    pub half_width_m: f64,
    /// Each ranger's offset from the centreline [m], where
    /// [`WavefrontPlanner::mark_ranged_detection`] marks its echoes: 0.1, our
    /// reading of Fig. 4.4 (the sensors sit "on either side" of the front).
    pub ranger_lateral_m: f64,
}

impl SensorMarking {
    /// The paper's marking: 30 cm ahead of the front, 30 cm to each side (the
    /// lateral half-diameter margin is built into the 60 cm wall).
    pub fn paper() -> Self {
        Self {
            front_offset_m: 0.175,
            ahead_of_front_m: 0.3,
            half_width_m: 0.3,
            ranger_lateral_m: 0.1,
        }
    }

    /// Robot centre to the marked row [m].
    pub fn mark_distance_m(&self) -> f64 {
        self.front_offset_m + self.ahead_of_front_m
    }
}

impl Default for SensorMarking {
    fn default() -> Self {
        Self::paper()
    }
}

/// Configuration of a [`WavefrontPlanner`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WavefrontConfig {
    /// Cells along world x (60).
    pub cols: usize,
    /// Cells along world y (40).
    pub rows: usize,
    /// Side of a square cell [m] (0.1).
    pub cell_size_m: f64,
    /// World position of the grid's min-x, min-y corner [m] ((−3, −2)).
    pub origin_m: Point2<f64>,
    /// Whether the outermost ring of cells is wall (the paper's edge constraints).
    pub border_walls: bool,
    /// Obstacle inflation radius [m], ≥ 0 (0.175 by default, 0 in [`Self::paper`]).
    pub inflation_radius_m: f64,
    pub connectivity: Connectivity,
    pub marking: SensorMarking,
}

impl WavefrontConfig {
    /// §3.5.2 as built: 60 × 40 × 0.1 m, border walls, 4-connected, the 60 cm
    /// wall marking and no inflation beyond it.
    pub fn paper() -> Self {
        Self {
            cols: 60,
            rows: 40,
            cell_size_m: 0.1,
            origin_m: Point2::new(-3.0, -2.0),
            border_walls: true,
            inflation_radius_m: 0.0,
            connectivity: Connectivity::Four,
            marking: SensorMarking::paper(),
        }
    }

    /// The paper's grid with every mark inflated by the robot's radius (17.5 cm)
    /// in every direction, for marks made where the echoes are
    /// ([`WavefrontPlanner::mark_ranged_detection`]). This is the default.
    pub fn corrected() -> Self {
        Self {
            inflation_radius_m: 0.175,
            ..Self::paper()
        }
    }

    pub fn validate(&self) -> Result<(), ParamError> {
        if self.cols == 0 {
            return Err(ParamError::new("cols", 0.0, "≥ 1"));
        }
        if self.rows == 0 {
            return Err(ParamError::new("rows", 0.0, "≥ 1"));
        }
        if self
            .cols
            .checked_mul(self.rows)
            .is_none_or(|cells| cells > MAX_CELLS)
        {
            return Err(ParamError::new(
                "rows",
                self.rows as f64,
                "such that cols·rows ≤ MAX_CELLS",
            ));
        }
        positive("cell_size_m", self.cell_size_m)?;
        if !(self.origin_m.x.is_finite() && self.origin_m.y.is_finite()) {
            return Err(ParamError::new("origin_m", f64::NAN, "finite"));
        }
        non_negative("inflation_radius_m", self.inflation_radius_m)?;
        if self.inflation_radius_m / self.cell_size_m > MAX_INFLATION_CELLS {
            return Err(ParamError::new(
                "inflation_radius_m",
                self.inflation_radius_m,
                "at most MAX_INFLATION_CELLS cells",
            ));
        }
        let m = &self.marking;
        non_negative("marking.front_offset_m", m.front_offset_m)?;
        non_negative("marking.ahead_of_front_m", m.ahead_of_front_m)?;
        non_negative("marking.half_width_m", m.half_width_m)?;
        non_negative("marking.ranger_lateral_m", m.ranger_lateral_m)?;
        if m.half_width_m / self.cell_size_m > MAX_INFLATION_CELLS {
            return Err(ParamError::new(
                "marking.half_width_m",
                m.half_width_m,
                "at most MAX_INFLATION_CELLS cells",
            ));
        }
        Ok(())
    }
}

impl Default for WavefrontConfig {
    fn default() -> Self {
        Self::corrected()
    }
}

/// A rejected configuration value; `field` names the config field.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("{field} must be {expected}, got {value}")]
pub struct ParamError {
    pub field: &'static str,
    pub value: f64,
    pub expected: &'static str,
}

impl ParamError {
    pub(crate) fn new(field: &'static str, value: f64, expected: &'static str) -> Self {
        Self {
            field,
            value,
            expected,
        }
    }
}

pub(crate) fn positive(field: &'static str, value: f64) -> Result<(), ParamError> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(ParamError::new(field, value, "finite and > 0"))
    }
}

pub(crate) fn non_negative(field: &'static str, value: f64) -> Result<(), ParamError> {
    if value >= 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(ParamError::new(field, value, "finite and ≥ 0"))
    }
}

/// Which end of a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Endpoint {
    Start,
    Goal,
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Endpoint::Start => "start",
            Endpoint::Goal => "goal",
        })
    }
}

/// Why no path was planned. The previous path is gone either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PlanError {
    #[error("non-finite start or goal")]
    NonFinite,
    #[error("{0} lies outside the grid")]
    OutsideGrid(Endpoint),
    #[error("{endpoint} cell ({}, {}) is {state:?}", cell.col, cell.row)]
    Blocked {
        endpoint: Endpoint,
        cell: GridCell,
        state: CellState,
    },
    #[error("the goal cannot be reached from the start")]
    Unreachable,
}

/// Grid size, for index arithmetic away from the borrowed buffers.
#[derive(Debug, Clone, Copy)]
struct Dims {
    cols: usize,
    rows: usize,
}

impl Dims {
    fn index(&self, cell: GridCell) -> usize {
        cell.row * self.cols + cell.col
    }

    fn cell(&self, index: usize) -> GridCell {
        GridCell::new(index % self.cols, index / self.cols)
    }

    fn offset(&self, index: usize, (dc, dr): (i32, i32)) -> Option<usize> {
        let col = (index % self.cols).checked_add_signed(dc as isize)?;
        let row = (index / self.cols).checked_add_signed(dr as isize)?;
        (col < self.cols && row < self.rows).then(|| row * self.cols + col)
    }

    /// The neighbour of `index` at `step`, if it and (for a diagonal step) both
    /// cells the step passes between are `passable`.
    fn step(
        &self,
        cells: &[CellState],
        index: usize,
        step: (i32, i32),
        passable: impl Fn(CellState) -> bool,
    ) -> Option<usize> {
        let next = self.offset(index, step)?;
        if !passable(cells[next]) {
            return None;
        }
        if step.0 != 0 && step.1 != 0 {
            let side_a = self.offset(index, (step.0, 0))?;
            let side_b = self.offset(index, (0, step.1))?;
            if !(passable(cells[side_a]) && passable(cells[side_b])) {
                return None;
            }
        }
        Some(next)
    }
}

/// The §3.5.2 wavefront planner; see the [module documentation](self).
#[derive(Debug, Clone)]
pub struct WavefrontPlanner {
    config: WavefrontConfig,
    dims: Dims,
    cells: Vec<CellState>,
    /// Cell offsets blocked around an obstacle cell, excluding (0, 0).
    inflation: Vec<(i32, i32)>,
    distance: Vec<u32>,
    queue: Vec<u32>,
    parent: Vec<u32>,
    path_cells: Vec<GridCell>,
    path: Vec<Point2<f64>>,
    /// Cells at the head of the path that lead a start out of the inflation.
    lead_out: usize,
    obstacle_cells: usize,
}

impl WavefrontPlanner {
    /// Allocates every buffer the planner will use.
    pub fn new(config: WavefrontConfig) -> Result<Self, ParamError> {
        config.validate()?;
        let n = config.cols * config.rows;
        let mut planner = Self {
            config,
            dims: Dims {
                cols: config.cols,
                rows: config.rows,
            },
            cells: vec![CellState::Free; n],
            inflation: inflation_offsets(config.inflation_radius_m / config.cell_size_m),
            distance: vec![UNREACHED; n],
            queue: Vec::with_capacity(n),
            parent: vec![0; n],
            path_cells: Vec::with_capacity(n),
            path: Vec::with_capacity(n),
            lead_out: 0,
            obstacle_cells: 0,
        };
        planner.clear_obstacles();
        Ok(planner)
    }

    pub fn config(&self) -> &WavefrontConfig {
        &self.config
    }

    /// Forgets every marked obstacle and the path; border walls stay.
    pub fn clear_obstacles(&mut self) {
        let Dims { cols, rows } = self.dims;
        for (index, state) in self.cells.iter_mut().enumerate() {
            let (col, row) = (index % cols, index / cols);
            let border = col == 0 || row == 0 || col == cols - 1 || row == rows - 1;
            *state = if self.config.border_walls && border {
                CellState::Wall
            } else {
                CellState::Free
            };
        }
        self.obstacle_cells = 0;
        self.path_cells.clear();
        self.path.clear();
        self.lead_out = 0;
    }

    /// The cell containing a world point, if inside the grid.
    pub fn cell_of(&self, point: Point2<f64>) -> Option<GridCell> {
        let u = (point - self.config.origin_m) / self.config.cell_size_m;
        let (col, row) = ((u.x + SNAP_CELLS).floor(), (u.y + SNAP_CELLS).floor());
        let inside = col >= 0.0
            && row >= 0.0
            && col < self.config.cols as f64
            && row < self.config.rows as f64;
        inside.then(|| GridCell::new(col as usize, row as usize))
    }

    /// World position of a cell's centre (the cell need not be inside the grid).
    pub fn cell_center(&self, cell: GridCell) -> Point2<f64> {
        cell_centre(self.config.origin_m, self.config.cell_size_m, cell)
    }

    /// A cell's state, `None` outside the grid.
    pub fn cell_state(&self, cell: GridCell) -> Option<CellState> {
        self.contains(cell)
            .then(|| self.cells[self.dims.index(cell)])
    }

    /// Whether a cell is inside the grid and free for planning.
    pub fn is_free(&self, cell: GridCell) -> bool {
        self.cell_state(cell) == Some(CellState::Free)
    }

    /// Number of cells marked as obstacles (walls and inflation excluded).
    pub fn obstacle_cell_count(&self) -> usize {
        self.obstacle_cells
    }

    /// Marks a cell as an obstacle and inflates around it; `true` if it was not
    /// an obstacle or wall before (and is inside the grid).
    pub fn mark_obstacle_cell(&mut self, cell: GridCell) -> bool {
        if !self.contains(cell) {
            return false;
        }
        let index = self.dims.index(cell);
        if matches!(self.cells[index], CellState::Obstacle | CellState::Wall) {
            return false;
        }
        self.cells[index] = CellState::Obstacle;
        self.obstacle_cells += 1;
        for &step in &self.inflation {
            if let Some(near) = self.dims.offset(index, step)
                && self.cells[near] == CellState::Free
            {
                self.cells[near] = CellState::Inflated;
            }
        }
        true
    }

    /// [`mark_obstacle_cell`](Self::mark_obstacle_cell) on the cell containing
    /// a world point; `false` outside the grid.
    pub fn mark_obstacle_at(&mut self, point: Point2<f64>) -> bool {
        self.cell_of(point)
            .is_some_and(|cell| self.mark_obstacle_cell(cell))
    }

    /// Marks a trigger of the forward rangers (§3.5.2): a row of cells
    /// [`SensorMarking::mark_distance_m`] ahead of the robot's centre, across
    /// the heading, from the centreline to `half_width_m` on the triggered
    /// side(s). Marks outside the grid are dropped. Returns the number of newly
    /// marked cells: 0 means the map did not change.
    pub fn mark_sensor_detection(&mut self, pose: Pose2, left: bool, right: bool) -> usize {
        if !pose.is_finite() {
            return 0;
        }
        let marking = self.config.marking;
        let c = self.config.cell_size_m;
        let per_side = ((marking.half_width_m / c).round() as usize).max(1);
        let row_centre = pose.position() + pose.forward() * marking.mark_distance_m();
        let mut marked = 0;
        for (triggered, sign) in [(left, 1.0), (right, -1.0)] {
            if !triggered {
                continue;
            }
            // One sample per cell width, at the centres of `per_side` equal parts.
            for k in 0..per_side {
                let lateral = sign * (k as f64 + 0.5) * c;
                marked += usize::from(self.mark_obstacle_at(row_centre + pose.left() * lateral));
            }
        }
        marked
    }

    /// Marks what the forward rangers measured where they measured it: for each
    /// ranger with a range, the cell of the echo on its axis
    /// ([`SensorMarking::ranger_lateral_m`] off the centreline, the range ahead of
    /// the front). Readings of an obstacle already on the map mark the same cells
    /// again, so a robot that slows down in front of a wall does not thicken it,
    /// and parts of an obstacle not yet on the map are added as the rangers find
    /// them. The echo comes from the nearest surface anywhere in the ranger's cone
    /// (±7.5° for the HC-SR04): a mark on the axis is off by at most the cone's
    /// half-width at that range, toward the axis. Returns the number of newly
    /// marked cells.
    pub fn mark_ranged_detection(
        &mut self,
        pose: Pose2,
        left_range_m: Option<f64>,
        right_range_m: Option<f64>,
    ) -> usize {
        if !pose.is_finite() {
            return 0;
        }
        let marking = self.config.marking;
        let mut marked = 0;
        for (range, sign) in [(left_range_m, 1.0), (right_range_m, -1.0)] {
            let Some(range) = range.filter(|r| r.is_finite() && *r >= 0.0) else {
                continue;
            };
            let echo = pose.position()
                + pose.forward() * (marking.front_offset_m + range)
                + pose.left() * (sign * marking.ranger_lateral_m);
            marked += usize::from(self.mark_obstacle_at(echo));
        }
        marked
    }

    /// Whether every cell the segment `a`–`b` crosses is inside the grid and free.
    pub fn segment_is_free(&self, a: Point2<f64>, b: Point2<f64>) -> bool {
        self.all_cells_on_segment(a, b, CellState::is_free)
    }

    /// Plans the shortest path from `start` to `goal` over free cells. Returns
    /// the centres of its cells in world coordinates, from the start's cell to
    /// the goal's; one step per cell, so `len − 1` is the wavefront distance.
    pub fn plan(
        &mut self,
        start: Point2<f64>,
        goal: Point2<f64>,
    ) -> Result<&[Point2<f64>], PlanError> {
        self.path_cells.clear();
        self.path.clear();
        self.lead_out = 0;
        let (start, goal) = self.endpoints(start, goal)?;
        for (endpoint, index) in [(Endpoint::Start, start), (Endpoint::Goal, goal)] {
            self.require_free(endpoint, index)?;
        }
        self.wavefront_and_descend(start, goal)
    }

    /// Like [`plan`](Self::plan), for a robot that may stand in the inflation
    /// and a target that may lie in an obstacle or out of reach:
    ///
    /// * a start that is not free (inflated, or marked by a stray echo) is led
    ///   out first, along the fewest steps through cells that are not walls, to
    ///   the nearest free cell (the *exit*);
    /// * the path ends at the free cell nearest the goal point (Euclidean, between
    ///   cell centres; ties to the fewer steps) among those reachable from the
    ///   exit: the goal's own cell when it is free and reachable. Compare
    ///   [`path_cells`](Self::path_cells)' last cell with the goal's to tell.
    ///
    /// Errors: non-finite ends, ends outside the grid, a start in a wall or with
    /// no free cell to lead out to.
    pub fn plan_relaxed(
        &mut self,
        start: Point2<f64>,
        goal: Point2<f64>,
    ) -> Result<&[Point2<f64>], PlanError> {
        self.path_cells.clear();
        self.path.clear();
        self.lead_out = 0;
        let (start, goal) = self.endpoints(start, goal)?;
        let exit = match self.cells[start] {
            CellState::Free => start,
            CellState::Wall => {
                return Err(PlanError::Blocked {
                    endpoint: Endpoint::Start,
                    cell: self.dims.cell(start),
                    state: CellState::Wall,
                });
            }
            CellState::Inflated | CellState::Obstacle => {
                let exit = self.nearest_free(start)?;
                // The route from the start to (not including) the exit, via parents.
                let mut len = 0;
                let mut index = exit;
                while index != start {
                    index = self.parent[index] as usize;
                    len += 1;
                }
                self.path_cells.resize(len, GridCell::new(0, 0));
                let mut index = exit;
                for slot in (0..len).rev() {
                    index = self.parent[index] as usize;
                    self.path_cells[slot] = self.dims.cell(index);
                }
                self.lead_out = len;
                exit
            }
        };
        let goal = self.nearest_reachable(exit, goal);
        self.wavefront_and_descend(exit, goal)
    }

    /// The last planned path (cell centres), empty after a failed plan.
    pub fn path(&self) -> &[Point2<f64>] {
        &self.path
    }

    /// The cells of the last planned path.
    pub fn path_cells(&self) -> &[GridCell] {
        &self.path_cells
    }

    /// Whether marks made since the last plan block its path from cell `index`
    /// on: a cell after the lead-out of [`plan_relaxed`](Self::plan_relaxed) that
    /// is no longer free (the lead-out crossed blocked cells by design).
    pub fn path_blocked_from(&self, index: usize) -> bool {
        self.path_cells
            .iter()
            .skip(index.max(self.lead_out))
            .any(|&cell| !self.is_free(cell))
    }

    /// Steps from a cell to the goal in the last wavefront, `None` where it did
    /// not reach (blocked or cut off) or before the first plan.
    pub fn distance(&self, cell: GridCell) -> Option<u32> {
        self.contains(cell)
            .then(|| self.distance[self.dims.index(cell)])
            .filter(|&d| d != UNREACHED)
    }

    fn contains(&self, cell: GridCell) -> bool {
        cell.col < self.dims.cols && cell.row < self.dims.rows
    }

    fn steps(&self) -> &'static [(i32, i32)] {
        match self.config.connectivity {
            Connectivity::Four => &FOUR,
            Connectivity::Eight => &EIGHT,
        }
    }

    fn endpoints(
        &self,
        start: Point2<f64>,
        goal: Point2<f64>,
    ) -> Result<(usize, usize), PlanError> {
        if !(start.coords.iter().chain(goal.coords.iter())).all(|v| v.is_finite()) {
            return Err(PlanError::NonFinite);
        }
        let index = |point, endpoint| {
            self.cell_of(point)
                .map(|cell| self.dims.index(cell))
                .ok_or(PlanError::OutsideGrid(endpoint))
        };
        Ok((index(start, Endpoint::Start)?, index(goal, Endpoint::Goal)?))
    }

    fn require_free(&self, endpoint: Endpoint, index: usize) -> Result<(), PlanError> {
        match self.cells[index] {
            CellState::Free => Ok(()),
            state => Err(PlanError::Blocked {
                endpoint,
                cell: self.dims.cell(index),
                state,
            }),
        }
    }

    /// Breadth-first search from a start that is not free, through every cell
    /// but walls, to the nearest free one, recording parents.
    fn nearest_free(&mut self, from: usize) -> Result<usize, PlanError> {
        let (dims, steps) = (self.dims, self.steps());
        self.distance.fill(UNREACHED);
        self.queue.clear();
        self.distance[from] = 0;
        self.queue.push(from as u32);
        let mut head = 0;
        while let Some(&index) = self.queue.get(head) {
            head += 1;
            let index = index as usize;
            if self.cells[index] == CellState::Free {
                return Ok(index);
            }
            for &step in steps {
                if let Some(next) = dims.step(&self.cells, index, step, |s| s != CellState::Wall)
                    && self.distance[next] == UNREACHED
                {
                    self.distance[next] = self.distance[index] + 1;
                    self.parent[next] = index as u32;
                    self.queue.push(next as u32);
                }
            }
        }
        Err(PlanError::Blocked {
            endpoint: Endpoint::Start,
            cell: dims.cell(from),
            state: self.cells[from],
        })
    }

    /// Of the free cells reachable from the free cell `from`, the one whose centre
    /// is nearest `goal`'s; of equally near ones, the first in breadth-first
    /// order (the fewest steps from `from`).
    fn nearest_reachable(&mut self, from: usize, goal: usize) -> usize {
        let (dims, steps) = (self.dims, self.steps());
        self.distance.fill(UNREACHED);
        self.queue.clear();
        self.distance[from] = 0;
        self.queue.push(from as u32);
        let target = dims.cell(goal);
        let squared = |cell: GridCell| {
            let (dc, dr) = (cell.col.abs_diff(target.col), cell.row.abs_diff(target.row));
            dc * dc + dr * dr
        };
        let mut best = (squared(dims.cell(from)), from);
        let mut head = 0;
        while let Some(&index) = self.queue.get(head) {
            head += 1;
            let index = index as usize;
            let key = (squared(dims.cell(index)), index);
            if key.0 < best.0 {
                best = key;
            }
            if index == goal {
                break;
            }
            for &step in steps {
                if let Some(next) = dims.step(&self.cells, index, step, CellState::is_free)
                    && self.distance[next] == UNREACHED
                {
                    self.distance[next] = self.distance[index] + 1;
                    self.queue.push(next as u32);
                }
            }
        }
        best.1
    }

    /// The distance transform from `goal` over free cells, then the descent
    /// from `start`, appended to `path_cells`; fills `path`.
    fn wavefront_and_descend(
        &mut self,
        start: usize,
        goal: usize,
    ) -> Result<&[Point2<f64>], PlanError> {
        let (dims, steps) = (self.dims, self.steps());
        self.distance.fill(UNREACHED);
        self.queue.clear();
        self.distance[goal] = 0;
        self.queue.push(goal as u32);
        let mut head = 0;
        while let Some(&index) = self.queue.get(head) {
            head += 1;
            let index = index as usize;
            for &step in steps {
                if let Some(next) = dims.step(&self.cells, index, step, CellState::is_free)
                    && self.distance[next] == UNREACHED
                {
                    self.distance[next] = self.distance[index] + 1;
                    self.queue.push(next as u32);
                }
            }
        }
        if self.distance[start] == UNREACHED {
            self.path_cells.clear();
            return Err(PlanError::Unreachable);
        }

        // Steepest descent; ties go to the cell nearest the start–goal line.
        let (s, g) = (dims.cell(start), dims.cell(goal));
        let line = (g.col as i64 - s.col as i64, g.row as i64 - s.row as i64);
        let off_line = |cell: GridCell| {
            let rel = (
                cell.col as i64 - s.col as i64,
                cell.row as i64 - s.row as i64,
            );
            (line.0 * rel.1 - line.1 * rel.0).abs()
        };
        let mut index = start;
        self.path_cells.push(s);
        while self.distance[index] > 0 {
            let want = self.distance[index] - 1;
            let mut best: Option<(usize, i64)> = None;
            for &step in steps {
                if let Some(next) = dims.step(&self.cells, index, step, CellState::is_free)
                    && self.distance[next] == want
                {
                    let score = off_line(dims.cell(next));
                    if best.is_none_or(|(_, best_score)| score < best_score) {
                        best = Some((next, score));
                    }
                }
            }
            // Every reached cell but the goal has a neighbour one step nearer,
            // because steps are symmetric.
            let Some((next, _)) = best else {
                debug_assert!(false, "wavefront without descent at {index}");
                self.path_cells.clear();
                return Err(PlanError::Unreachable);
            };
            index = next;
            self.path_cells.push(dims.cell(index));
        }
        let (origin, c) = (self.config.origin_m, self.config.cell_size_m);
        self.path.extend(
            self.path_cells
                .iter()
                .map(|&cell| cell_centre(origin, c, cell)),
        );
        Ok(&self.path)
    }

    /// Walks the cells the segment crosses (Amanatides–Woo); `false` as soon as
    /// one leaves the grid or fails `ok`.
    fn all_cells_on_segment(
        &self,
        a: Point2<f64>,
        b: Point2<f64>,
        ok: impl Fn(CellState) -> bool,
    ) -> bool {
        let (Some(first), Some(last)) = (self.cell_of(a), self.cell_of(b)) else {
            return false;
        };
        let ua = (a - self.config.origin_m) / self.config.cell_size_m;
        let ub = (b - self.config.origin_m) / self.config.cell_size_m;
        let delta = ub - ua;
        let axis = |from: f64, d: f64, cell: usize| -> (isize, f64, f64) {
            if d > 0.0 {
                (1, (cell as f64 + 1.0 - from) / d, 1.0 / d)
            } else if d < 0.0 {
                (-1, (from - cell as f64) / -d, -1.0 / d)
            } else {
                (0, f64::INFINITY, f64::INFINITY)
            }
        };
        let (step_c, mut t_c, dt_c) = axis(ua.x, delta.x, first.col);
        let (step_r, mut t_r, dt_r) = axis(ua.y, delta.y, first.row);
        let (mut left_c, mut left_r) = (first.col.abs_diff(last.col), first.row.abs_diff(last.row));
        let mut cell = first;
        loop {
            if !self.cell_state(cell).is_some_and(&ok) {
                return false;
            }
            if left_c == 0 && left_r == 0 {
                return true;
            }
            if left_r == 0 || (left_c > 0 && t_c < t_r) {
                cell.col = cell.col.wrapping_add_signed(step_c);
                t_c += dt_c;
                left_c -= 1;
            } else {
                cell.row = cell.row.wrapping_add_signed(step_r);
                t_r += dt_r;
                left_r -= 1;
            }
        }
    }
}

fn cell_centre(origin: Point2<f64>, cell_size: f64, cell: GridCell) -> Point2<f64> {
    origin
        + Vector2::new(
            (cell.col as f64 + 0.5) * cell_size,
            (cell.row as f64 + 0.5) * cell_size,
        )
}

/// Offsets (in cells) of the cells whose centres lie within `radius_cells` of
/// some point of cell (0, 0), itself excluded. Distances within 1e-9 cell of
/// the radius count as on it, so a radius of exactly k + ½ cells reaches k + 1.
fn inflation_offsets(radius_cells: f64) -> Vec<(i32, i32)> {
    let reach = radius_cells.floor() as i32 + 1;
    let limit = radius_cells * radius_cells + SNAP_CELLS;
    // Centre of a cell `d` away to the nearest point of the square: |d| − ½.
    let gap = |d: i32| (f64::from(d.abs()) - 0.5).max(0.0);
    let mut offsets = Vec::new();
    for dr in -reach..=reach {
        for dc in -reach..=reach {
            if (dc, dr) != (0, 0) && gap(dc).powi(2) + gap(dr).powi(2) <= limit {
                offsets.push((dc, dr));
            }
        }
    }
    offsets
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::{Rng, SeedableRng};
    use std::f64::consts::FRAC_PI_2;

    fn planner(config: WavefrontConfig) -> WavefrontPlanner {
        WavefrontPlanner::new(config).unwrap()
    }

    /// An open grid without walls or inflation, origin at (0, 0).
    fn bare(cols: usize, rows: usize, connectivity: Connectivity) -> WavefrontConfig {
        WavefrontConfig {
            cols,
            rows,
            origin_m: Point2::origin(),
            border_walls: false,
            inflation_radius_m: 0.0,
            connectivity,
            ..WavefrontConfig::paper()
        }
    }

    fn cells(list: &[(usize, usize)]) -> Vec<GridCell> {
        list.iter().map(|&(c, r)| GridCell::new(c, r)).collect()
    }

    fn obstacles(planner: &WavefrontPlanner) -> Vec<GridCell> {
        let mut found = Vec::new();
        for row in 0..planner.config().rows {
            for col in 0..planner.config().cols {
                let cell = GridCell::new(col, row);
                if planner.cell_state(cell) == Some(CellState::Obstacle) {
                    found.push(cell);
                }
            }
        }
        found.sort();
        found
    }

    fn sorted(mut list: Vec<GridCell>) -> Vec<GridCell> {
        list.sort();
        list
    }

    /// The reference: `pathfinding`'s BFS over the planner's own free cells.
    fn reference_bfs(
        planner: &WavefrontPlanner,
        start: GridCell,
        goal: GridCell,
    ) -> Option<Vec<GridCell>> {
        let eight = planner.config().connectivity == Connectivity::Eight;
        pathfinding::prelude::bfs(
            &start,
            |&cell| {
                let mut next = Vec::new();
                for dr in -1i64..=1 {
                    for dc in -1i64..=1 {
                        let diagonal = dc != 0 && dr != 0;
                        if (dc, dr) == (0, 0) || (diagonal && !eight) {
                            continue;
                        }
                        let at = |dc: i64, dr: i64| {
                            let col = usize::try_from(cell.col as i64 + dc).ok()?;
                            let row = usize::try_from(cell.row as i64 + dr).ok()?;
                            let cell = GridCell::new(col, row);
                            planner.is_free(cell).then_some(cell)
                        };
                        if let Some(n) = at(dc, dr)
                            && (!diagonal || (at(dc, 0).is_some() && at(0, dr).is_some()))
                        {
                            next.push(n);
                        }
                    }
                }
                next
            },
            |&cell| cell == goal,
        )
    }

    fn adjacent(a: GridCell, b: GridCell, connectivity: Connectivity) -> bool {
        let (dc, dr) = (a.col.abs_diff(b.col), a.row.abs_diff(b.row));
        match connectivity {
            Connectivity::Four => dc + dr == 1,
            Connectivity::Eight => dc.max(dr) == 1,
        }
    }

    #[test]
    fn paths_are_as_short_as_a_reference_bfs_on_random_grids() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut reachable = 0;
        for trial in 0..300 {
            let connectivity = if trial % 2 == 0 {
                Connectivity::Four
            } else {
                Connectivity::Eight
            };
            let (cols, rows) = (
                5 + rng.next_u32() as usize % 40,
                5 + rng.next_u32() as usize % 30,
            );
            let mut p = planner(WavefrontConfig {
                border_walls: trial % 3 == 0,
                ..bare(cols, rows, connectivity)
            });
            let density = rng.next_u32() % 40;
            for row in 0..rows {
                for col in 0..cols {
                    if rng.next_u32() % 100 < density {
                        p.mark_obstacle_cell(GridCell::new(col, row));
                    }
                }
            }
            let mut random_cell = || {
                GridCell::new(
                    rng.next_u32() as usize % cols,
                    rng.next_u32() as usize % rows,
                )
            };
            let (start, goal) = (random_cell(), random_cell());
            let result = p
                .plan(p.cell_center(start), p.cell_center(goal))
                .map(|path| path.len());
            if !p.is_free(start) || !p.is_free(goal) {
                assert!(matches!(result, Err(PlanError::Blocked { .. })), "{trial}");
                continue;
            }
            match reference_bfs(&p, start, goal) {
                None => assert_eq!(result, Err(PlanError::Unreachable), "trial {trial}"),
                Some(reference) => {
                    reachable += 1;
                    assert_eq!(result, Ok(reference.len()), "trial {trial}");
                    let path = p.path_cells();
                    assert_eq!((path[0], path[path.len() - 1]), (start, goal));
                    assert!(path.iter().all(|&cell| p.is_free(cell)), "trial {trial}");
                    for pair in path.windows(2) {
                        assert!(
                            adjacent(pair[0], pair[1], connectivity),
                            "{trial}: {pair:?}"
                        );
                    }
                    assert_eq!(p.distance(start), Some(path.len() as u32 - 1));
                    for (cell, point) in path.iter().zip(p.path()) {
                        assert_eq!(p.cell_of(*point), Some(*cell));
                    }
                }
            }
        }
        assert!(reachable > 100, "too few reachable trials: {reachable}");
    }

    #[test]
    fn the_default_grid_is_the_papers_with_walls_on_its_edges() {
        let p = planner(WavefrontConfig::default());
        assert_eq!((p.config().cols, p.config().rows), (60, 40));
        assert_eq!(
            p.cell_of(Point2::new(-3.0, -2.0)),
            Some(GridCell::new(0, 0))
        );
        assert_eq!(
            p.cell_of(Point2::new(2.999, 1.999)),
            Some(GridCell::new(59, 39))
        );
        assert_eq!(p.cell_of(Point2::new(3.0, 0.0)), None);
        assert_eq!(p.cell_of(Point2::new(f64::NAN, 0.0)), None);
        let centre = p.cell_center(GridCell::new(30, 20));
        assert!((centre - Point2::new(0.05, 0.05)).norm() < 1e-12);
        for cell in [(0, 5), (59, 5), (7, 0), (7, 39)] {
            assert_eq!(
                p.cell_state(GridCell::new(cell.0, cell.1)),
                Some(CellState::Wall)
            );
        }
        assert_eq!(p.cell_state(GridCell::new(1, 1)), Some(CellState::Free));
        assert_eq!(p.cell_state(GridCell::new(60, 1)), None);
    }

    #[test]
    fn an_open_field_path_runs_along_the_start_goal_line() {
        let mut p = planner(WavefrontConfig::paper());
        let path = p
            .plan(Point2::new(-2.0, -1.0), Point2::new(2.0, 1.0))
            .unwrap();
        assert_eq!(path.len(), 40 + 20 + 1);
        // A staircase: never more than a cell from the straight line.
        let (s, g) = (path[0], path[path.len() - 1]);
        let dir = (g - s).normalize();
        for point in path {
            let off = (point - s).perp(&dir).abs();
            assert!(off <= 0.1 + 1e-9, "{point} is {off} m off the line");
        }
    }

    #[test]
    fn inflation_is_exact_at_cell_boundaries() {
        let blocked_offsets = |radius_m: f64| {
            let mut p = planner(WavefrontConfig {
                inflation_radius_m: radius_m,
                ..bare(21, 21, Connectivity::Four)
            });
            assert!(p.mark_obstacle_cell(GridCell::new(10, 10)));
            let mut offsets = Vec::new();
            for row in 0..21 {
                for col in 0..21 {
                    match p.cell_state(GridCell::new(col, row)).unwrap() {
                        CellState::Inflated => offsets.push((col as i32 - 10, row as i32 - 10)),
                        CellState::Free => {}
                        state => assert_eq!((col, row, state), (10, 10, CellState::Obstacle)),
                    }
                }
            }
            offsets
        };
        // The distance that matters is from a cell's centre to the nearest
        // point of the obstacle cell: half a cell for an edge neighbour.
        assert!(blocked_offsets(0.0).is_empty());
        assert!(blocked_offsets(0.05 - 1e-6).is_empty());
        let half = blocked_offsets(0.05);
        assert_eq!(half.len(), 4);
        assert!(half.iter().all(|&(c, r)| c * c + r * r == 1));
        // The corner neighbours at √2 / 2 cells.
        assert_eq!(blocked_offsets(0.005f64.sqrt()).len(), 8);
        assert_eq!(blocked_offsets(0.005f64.sqrt() - 1e-6).len(), 4);
        // 0.15 m / 0.1 m is 1.4999999999999998 in floating point: still 1.5 cells.
        assert!(blocked_offsets(0.15).contains(&(-2, 0)));
        assert!(!blocked_offsets(0.15 - 1e-6).contains(&(-2, 0)));
        // 0.35 m / 0.1 m is 3.4999999999999996: still reaches 4 cells out.
        assert!(blocked_offsets(0.35).contains(&(0, 4)));
        assert!(!blocked_offsets(0.35 - 1e-6).contains(&(0, 4)));
        // The knight's move, at √(1.5² + 0.5²) cells.
        assert!(blocked_offsets(0.025f64.sqrt()).contains(&(2, -1)));
        assert!(!blocked_offsets(0.025f64.sqrt() - 1e-6).contains(&(2, -1)));
        // The QBot 2e's 17.5 cm: 5 × 5 less its corners.
        let qbot = blocked_offsets(0.175);
        assert_eq!(qbot.len(), 20);
        assert!(qbot.iter().all(|&(c, r)| c.abs() <= 2 && r.abs() <= 2));
        assert!(!qbot.contains(&(2, 2)) && !qbot.contains(&(-2, 2)));
    }

    #[test]
    fn the_qbot_inflation_closes_gaps_under_five_cells() {
        let through = |gap: usize| {
            let mut p = planner(WavefrontConfig::corrected());
            for row in 1..39 {
                if !(18..18 + gap).contains(&row) {
                    p.mark_obstacle_cell(GridCell::new(30, row));
                }
            }
            p.plan(Point2::new(-1.0, 0.0), Point2::new(1.0, 0.0))
                .map(|path| path.len())
        };
        assert_eq!(through(4), Err(PlanError::Unreachable));
        assert_eq!(through(5), Ok(21));
    }

    #[test]
    fn inflation_leaves_walls_and_obstacles_and_skips_outside_cells() {
        let mut p = planner(WavefrontConfig {
            inflation_radius_m: 0.175,
            ..WavefrontConfig::paper()
        });
        assert!(p.mark_obstacle_cell(GridCell::new(1, 1)));
        assert!(p.mark_obstacle_cell(GridCell::new(2, 2)));
        assert!(!p.mark_obstacle_cell(GridCell::new(2, 2)), "already marked");
        assert!(!p.mark_obstacle_cell(GridCell::new(0, 3)), "a wall");
        assert!(!p.mark_obstacle_cell(GridCell::new(60, 3)), "outside");
        assert_eq!(p.obstacle_cell_count(), 2);
        assert_eq!(p.cell_state(GridCell::new(0, 0)), Some(CellState::Wall));
        assert_eq!(p.cell_state(GridCell::new(1, 2)), Some(CellState::Inflated));
        assert_eq!(p.cell_state(GridCell::new(3, 3)), Some(CellState::Inflated));
        assert_eq!(p.cell_state(GridCell::new(4, 4)), Some(CellState::Free));
        p.clear_obstacles();
        assert_eq!(p.obstacle_cell_count(), 0);
        assert_eq!(p.cell_state(GridCell::new(1, 2)), Some(CellState::Free));
        assert_eq!(p.cell_state(GridCell::new(0, 0)), Some(CellState::Wall));
    }

    #[test]
    fn sensor_marks_sit_30_cm_ahead_of_the_front_on_the_triggered_side() {
        // Robot inside cell (30, 20), off its centre so no sample sits on a boundary.
        let mark = |yaw: f64, left: bool, right: bool| {
            let mut p = planner(WavefrontConfig::paper());
            let n = p.mark_sensor_detection(Pose2::new(0.02, 0.03, yaw), left, right);
            let found = obstacles(&p);
            assert_eq!(n, found.len());
            found
        };
        // Facing +x: the row 0.475 m ahead is x = 0.495 (column 34); left is +y.
        let left = cells(&[(34, 20), (34, 21), (34, 22)]);
        let right = cells(&[(34, 17), (34, 18), (34, 19)]);
        assert_eq!(mark(0.0, true, false), left);
        assert_eq!(mark(0.0, false, true), right);
        let both = mark(0.0, true, true);
        assert_eq!(both, sorted([left, right].concat()));
        assert_eq!(both.len(), 6, "the paper's 6-index, 60 cm wall");
        assert!(mark(0.0, false, false).is_empty());
        // Facing +y: the row is y = 0.505 (row 25); left is −x.
        assert_eq!(
            mark(FRAC_PI_2, true, false),
            cells(&[(27, 25), (28, 25), (29, 25)])
        );
        assert_eq!(
            mark(FRAC_PI_2, false, true),
            cells(&[(30, 25), (31, 25), (32, 25)])
        );
        // Diagonal: the wall stays closed, a chain of 8-neighbours.
        let diagonal = mark(std::f64::consts::FRAC_PI_4, true, true);
        assert_eq!(diagonal.len(), 6);
        let mut chain = vec![diagonal[0]];
        while let Some(next) = diagonal.iter().find(|c| {
            !chain.contains(c)
                && chain
                    .iter()
                    .any(|k| k.col.abs_diff(c.col).max(k.row.abs_diff(c.row)) == 1)
        }) {
            chain.push(*next);
        }
        assert_eq!(chain.len(), diagonal.len(), "{diagonal:?}");
        // Marks beyond the grid are dropped.
        let mut p = planner(WavefrontConfig::paper());
        assert_eq!(
            p.mark_sensor_detection(Pose2::new(2.8, 0.0, 0.0), true, true),
            0
        );
        assert_eq!(
            p.mark_sensor_detection(Pose2::new(0.0, f64::NAN, 0.0), true, true),
            0
        );
    }

    #[test]
    fn ranged_marks_sit_on_each_rangers_axis_at_the_echo() {
        let mut p = planner(WavefrontConfig {
            inflation_radius_m: 0.0,
            ..WavefrontConfig::corrected()
        });
        // Left echo at 0.2 m: (0.02 + 0.175 + 0.2, 0.03 + 0.1); right at 0.35 m:
        // (0.02 + 0.175 + 0.35, 0.03 − 0.1).
        let pose = Pose2::new(0.02, 0.03, 0.0);
        assert_eq!(p.mark_ranged_detection(pose, Some(0.2), Some(0.35)), 2);
        assert_eq!(obstacles(&p), cells(&[(33, 21), (35, 19)]));
        // The same echoes again mark nothing new; no echo or a bad range, nothing.
        assert_eq!(p.mark_ranged_detection(pose, Some(0.2), Some(0.35)), 0);
        for bad in [None, Some(-0.1), Some(f64::NAN)] {
            assert_eq!(p.mark_ranged_detection(pose, bad, bad), 0);
        }
        // Facing +y, the left ranger is on the −x side.
        let facing_up = Pose2::new(0.0, 0.0, FRAC_PI_2);
        assert_eq!(p.mark_ranged_detection(facing_up, Some(0.2), None), 1);
        assert!(obstacles(&p).contains(&GridCell::new(29, 23)));
        assert_eq!(
            p.mark_ranged_detection(Pose2::new(f64::NAN, 0.0, 0.0), Some(0.2), None),
            0
        );
    }

    #[test]
    fn blocked_ends_and_unreachable_goals_are_errors() {
        let mut p = planner(WavefrontConfig::paper());
        let (start, goal) = (Point2::new(-1.0, 0.05), Point2::new(1.0, 0.05));
        let goal_cell = p.cell_of(goal).unwrap();
        // Box the goal in: a ring of obstacles around its cell.
        for dc in -1i64..=1 {
            for dr in -1i64..=1 {
                if (dc, dr) != (0, 0) {
                    let col = (goal_cell.col as i64 + dc) as usize;
                    let row = (goal_cell.row as i64 + dr) as usize;
                    p.mark_obstacle_cell(GridCell::new(col, row));
                }
            }
        }
        assert_eq!(p.plan(start, goal), Err(PlanError::Unreachable));
        assert!(p.path().is_empty());
        let wall = Point2::new(-2.95, 0.0);
        assert_eq!(
            p.plan(wall, goal),
            Err(PlanError::Blocked {
                endpoint: Endpoint::Start,
                cell: GridCell::new(0, 20),
                state: CellState::Wall
            })
        );
        let on_ring = p.cell_center(GridCell::new(goal_cell.col + 1, goal_cell.row));
        assert!(matches!(
            p.plan(start, on_ring),
            Err(PlanError::Blocked {
                endpoint: Endpoint::Goal,
                state: CellState::Obstacle,
                ..
            })
        ));
        assert_eq!(
            p.plan(start, Point2::new(5.0, 0.0)),
            Err(PlanError::OutsideGrid(Endpoint::Goal))
        );
        assert_eq!(
            p.plan(Point2::new(f64::INFINITY, 0.0), goal),
            Err(PlanError::NonFinite)
        );
        assert_eq!(
            PlanError::Unreachable.to_string(),
            "the goal cannot be reached from the start"
        );
    }

    #[test]
    fn replanning_routes_around_newly_marked_obstacles() {
        let mut p = planner(WavefrontConfig::paper());
        let (start, goal) = (Point2::new(-1.0, 0.05), Point2::new(1.0, 0.05));
        let direct = p.plan(start, goal).unwrap().len();
        assert_eq!(direct, 21);
        // The robot, facing the goal, sees a wall with both sensors.
        let pose = Pose2::new(-0.5, 0.05, 0.0);
        assert_eq!(p.mark_sensor_detection(pose, true, true), 6);
        let around = p.plan(start, goal).unwrap().to_vec();
        assert!(around.len() > direct);
        assert!(p.path_cells().iter().all(|&cell| p.is_free(cell)));
        // A second wall on the detour side lengthens it again.
        let first_detour = around.len();
        let side = if around.iter().any(|q| q.y > 0.3) {
            1.0
        } else {
            -1.0
        };
        for k in 0..10 {
            p.mark_obstacle_at(Point2::new(-0.2 + 0.1 * k as f64, side * 0.35));
        }
        let again = p.plan(start, goal).unwrap();
        assert!(again.len() >= first_detour);
        assert!(p.path_cells().iter().all(|&cell| p.is_free(cell)));
        assert_eq!(p.reference_len(start, goal), Some(p.path().len()));
    }

    impl WavefrontPlanner {
        fn reference_len(&self, start: Point2<f64>, goal: Point2<f64>) -> Option<usize> {
            let (s, g) = (self.cell_of(start)?, self.cell_of(goal)?);
            reference_bfs(self, s, g).map(|path| path.len())
        }
    }

    #[test]
    fn relaxed_planning_leads_out_of_the_inflation() {
        let mut p = planner(WavefrontConfig::corrected());
        let obstacle = GridCell::new(30, 20);
        p.mark_obstacle_cell(obstacle);
        let start = p.cell_center(GridCell::new(31, 21)); // in the inflation
        let goal = p.cell_center(GridCell::new(40, 21));
        assert!(matches!(
            p.plan(start, goal),
            Err(PlanError::Blocked {
                endpoint: Endpoint::Start,
                state: CellState::Inflated,
                ..
            })
        ));
        let path = p.plan_relaxed(start, goal).unwrap().to_vec();
        let cells = p.path_cells().to_vec();
        assert_eq!(cells[0], GridCell::new(31, 21));
        // Out through inflated cells, then only free ones to the goal.
        let exit = cells.iter().position(|&c| p.is_free(c)).unwrap();
        assert_eq!(exit, 2, "{cells:?}");
        assert!(
            cells[..exit]
                .iter()
                .all(|&c| p.cell_state(c) == Some(CellState::Inflated))
        );
        assert!(cells[exit..].iter().all(|&c| p.is_free(c)));
        assert!(
            cells
                .windows(2)
                .all(|w| adjacent(w[0], w[1], Connectivity::Four))
        );
        assert_eq!(*cells.last().unwrap(), GridCell::new(40, 21));
        assert_eq!(path.len(), 2 + (40 - 33) + 1);
        // An inflated goal is replaced by the nearest free cell.
        let inflated_goal = p.cell_center(GridCell::new(29, 20));
        p.plan_relaxed(goal, inflated_goal).unwrap();
        let end = *p.path_cells().last().unwrap();
        assert!(p.is_free(end));
        assert_eq!(end, GridCell::new(27, 20));
        // A start on a (stray) mark is led out too; a start in a wall is an error.
        p.plan_relaxed(p.cell_center(obstacle), goal).unwrap();
        assert_eq!(p.path_cells()[0], obstacle);
        assert_eq!(p.path_cells().last(), Some(&GridCell::new(40, 21)));
        assert!(matches!(
            p.plan_relaxed(Point2::new(-2.95, 0.0), goal),
            Err(PlanError::Blocked {
                endpoint: Endpoint::Start,
                state: CellState::Wall,
                ..
            })
        ));
    }

    #[test]
    fn relaxed_planning_ends_at_the_nearest_reachable_free_cell() {
        let mut p = planner(WavefrontConfig::corrected());
        // A 3 × 3 box of marks; the target above its middle (the drone over it).
        for col in 30..33 {
            for row in 20..23 {
                p.mark_obstacle_cell(GridCell::new(col, row));
            }
        }
        let start = p.cell_center(GridCell::new(20, 21));
        let over_the_box = p.cell_center(GridCell::new(31, 21));
        assert!(matches!(
            p.plan(start, over_the_box),
            Err(PlanError::Blocked {
                endpoint: Endpoint::Goal,
                state: CellState::Obstacle,
                ..
            })
        ));
        p.plan_relaxed(start, over_the_box).unwrap();
        // Two inflated cells out from the box's near side, on the robot's side.
        assert_eq!(p.path_cells().last(), Some(&GridCell::new(27, 21)));
        assert_eq!(p.path().len(), 8);
        assert_eq!(p.lead_out, 0);
        assert!(!p.path_blocked_from(0));
        // A mark on the path blocks it from there on, not behind it.
        p.mark_obstacle_cell(GridCell::new(24, 23));
        assert!(p.path_blocked_from(0));
        assert!(!p.path_blocked_from(6), "columns 26 and 27 are still free");

        // A free target walled in (a ring of marks two cells out): the nearest
        // reachable cell outside the ring's inflation, on the robot's side.
        let mut p = planner(WavefrontConfig::paper());
        let centre = GridCell::new(40, 20);
        for d in -2i64..=2 {
            for (dc, dr) in [(d, -2), (d, 2), (-2, d), (2, d)] {
                let cell = GridCell::new((40 + dc) as usize, (20 + dr) as usize);
                p.mark_obstacle_cell(cell);
            }
        }
        let target = p.cell_center(centre);
        assert_eq!(p.plan(start, target), Err(PlanError::Unreachable));
        p.plan_relaxed(start, target).unwrap();
        assert_eq!(p.path_cells().last(), Some(&GridCell::new(37, 20)));
        assert!(p.path_cells().iter().all(|&c| p.is_free(c)));
    }

    #[test]
    fn segments_are_free_only_if_every_crossed_cell_is() {
        let mut p = planner(WavefrontConfig::paper());
        let (a, b) = (Point2::new(-1.0, -0.52), Point2::new(1.0, 0.48));
        assert!(p.segment_is_free(a, b));
        // A cell the segment clips near its corner blocks it.
        p.mark_obstacle_at(Point2::new(0.05, -0.05));
        assert!(!p.segment_is_free(a, b));
        assert!(p.segment_is_free(a, Point2::new(-1.0, 1.0)));
        assert!(
            !p.segment_is_free(a, Point2::new(10.0, 0.0)),
            "leaves the grid"
        );
        assert!(
            !p.segment_is_free(Point2::new(-2.95, 0.0), a),
            "starts in the wall"
        );
    }

    #[test]
    fn invalid_configs_are_rejected() {
        let bad = |change: fn(&mut WavefrontConfig)| {
            let mut config = WavefrontConfig::default();
            change(&mut config);
            WavefrontPlanner::new(config).unwrap_err().field
        };
        assert_eq!(bad(|c| c.cols = 0), "cols");
        assert_eq!(bad(|c| c.rows = usize::MAX), "rows");
        assert_eq!(bad(|c| c.cell_size_m = 0.0), "cell_size_m");
        assert_eq!(bad(|c| c.origin_m.x = f64::NAN), "origin_m");
        assert_eq!(bad(|c| c.inflation_radius_m = -0.1), "inflation_radius_m");
        assert_eq!(bad(|c| c.inflation_radius_m = 10.0), "inflation_radius_m");
        assert_eq!(
            bad(|c| c.marking.half_width_m = f64::NAN),
            "marking.half_width_m"
        );
        assert_eq!(WavefrontConfig::paper().validate(), Ok(()));
    }
}

//! The run's pictures, drawn from the world's ground truth (`world/truth.csv`):
//! `plots/trajectories.svg`, a top view of every vehicle's path inside the lab's
//! bounds (equal axes) with the obstacles' footprints, each vehicle's height over
//! time, and, for vehicles holding a position, their distance to the setpoint over
//! time; `plots/links.svg`, what the lab network did to each link; and for a
//! formation flight `plots/formation.svg` and `plots/fig15.svg`; for a path following
//! `plots/path-following.svg`.

use std::ops::Range;
use std::path::{Path, PathBuf};

use plotters::prelude::*;
use scenario::Scenario;

use crate::truth::{self, TruthError};

#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error(transparent)]
    Input(#[from] TruthError),
    #[error("drawing {path}: {detail}")]
    Draw { path: PathBuf, detail: String },
}

/// Draws `plots/trajectories.svg` in `run_dir`; returns its path.
pub fn trajectories(run_dir: &Path, scenario: &Scenario) -> Result<PathBuf, PlotError> {
    let tracks = truth::read_tracks(run_dir)?;
    let out = run_dir.join("plots").join("trajectories.svg");
    let draw = |detail: String| PlotError::Draw {
        path: out.clone(),
        detail,
    };
    std::fs::create_dir_all(out.parent().expect("plots dir")).map_err(|e| draw(e.to_string()))?;
    let [min_x, min_y, _] = scenario.world.bounds.min;
    let [max_x, max_y, max_z] = scenario.world.bounds.max;
    let (x_axis, y_axis, z_axis) = (axis(min_x, max_x), axis(min_y, max_y), axis(0.0, max_z));
    // The top view keeps equal axes: its panel's aspect is the lab's, within reason.
    let top_height = 480;
    let aspect = (x_axis.end - x_axis.start) / (y_axis.end - y_axis.start);
    let top_width = (aspect * f64::from(top_height))
        .clamp(120.0, 1920.0)
        .round() as u32;
    let t_end = tracks
        .values()
        .filter_map(|track| track.last().map(|s| s.t_s))
        .fold(0.0, f64::max)
        .max(f64::EPSILON);
    let svg_path = out.clone();
    let root = SVGBackend::new(&svg_path, (top_width + 1280, top_height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw(e.to_string()))?;
    let (top, rest) = root.split_horizontally(top_width);
    let (side, error_area) = rest.split_horizontally(640);
    let setpoints = truth::setpoints(scenario);
    let error_of =
        |name: &str, s: &truth::Sample| setpoints.get(name).map(|p| truth::distance(s, p));
    // The error axis shows the hold, not the take-off: it spans the largest error of
    // the second half of the run, with a floor of 1 cm.
    let max_error = tracks
        .iter()
        .flat_map(|(name, track)| {
            track
                .iter()
                .filter(|s| s.t_s >= t_end / 2.0)
                .filter_map(|s| error_of(name, s))
        })
        .fold(0.01, f64::max);

    let mut top_chart = ChartBuilder::on(&top)
        .caption("top view (x, y) [m]", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(x_axis.clone(), y_axis.clone())
        .map_err(|e| draw(e.to_string()))?;
    top_chart
        .configure_mesh()
        .draw()
        .map_err(|e| draw(e.to_string()))?;
    let mut side_chart = ChartBuilder::on(&side)
        .caption("height z(t) [m]", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(axis(0.0, t_end), z_axis.clone())
        .map_err(|e| draw(e.to_string()))?;
    side_chart
        .configure_mesh()
        .x_desc("t [s]")
        .draw()
        .map_err(|e| draw(e.to_string()))?;
    let mut error_chart = ChartBuilder::on(&error_area)
        .caption("distance to setpoint [m]", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(axis(0.0, t_end), axis(0.0, max_error * 1.1))
        .map_err(|e| draw(e.to_string()))?;
    error_chart
        .configure_mesh()
        .x_desc("t [s]")
        .draw()
        .map_err(|e| draw(e.to_string()))?;
    for obstacle in &scenario.world.obstacles {
        let (outline, _) = obstacle_outlines(obstacle);
        top_chart
            .draw_series([Polygon::new(outline, BLACK.mix(0.3).filled())])
            .map_err(|e| draw(e.to_string()))?;
    }
    for (index, (name, track)) in tracks.iter().enumerate() {
        let colour = Palette99::pick(index).to_rgba();
        top_chart
            .draw_series(LineSeries::new(
                track
                    .iter()
                    .map(|s| (on(&x_axis, s.position[0]), on(&y_axis, s.position[1]))),
                colour.stroke_width(2),
            ))
            .map_err(|e| draw(e.to_string()))?
            .label(name.as_str())
            .legend(line_key(colour));
        side_chart
            .draw_series(LineSeries::new(
                track.iter().map(|s| (s.t_s, on(&z_axis, s.position[2]))),
                colour.stroke_width(2),
            ))
            .map_err(|e| draw(e.to_string()))?;
        if setpoints.contains_key(name.as_str()) {
            let errors = track
                .iter()
                .filter_map(|s| error_of(name, s).map(|e| (s.t_s, e.min(max_error * 1.1))));
            error_chart
                .draw_series(LineSeries::new(errors, colour.stroke_width(2)))
                .map_err(|e| draw(e.to_string()))?;
        }
    }
    legend(&mut top_chart).map_err(draw)?;
    root.present().map_err(|e| draw(e.to_string()))?;
    Ok(out)
}

/// Most links drawn in `plots/links.svg` (those with the most decisions).
const MAX_LINK_PANELS: usize = 6;
/// Width of a time bin of `plots/links.svg` (ns, and s).
const LINK_BIN_NS: u64 = runtime::network::DELAY_WINDOW_NS;
const LINK_BIN_S: f64 = LINK_BIN_NS as f64 * 1e-9;

/// What `faults.jsonl` says about one link, binned over time.
#[derive(Default)]
struct LinkTimeline {
    decisions: usize,
    /// Per bin: injected drops, and the largest delay (ms) of a delayed sample.
    drops: Vec<u32>,
    max_delay_ms: Vec<f64>,
}

/// Draws `plots/links.svg` from the run's `faults.jsonl`: for each faulted link,
/// the injected drops per second and the largest delay over time, with the
/// process faults as vertical lines. Returns `None` when nothing was injected.
pub fn link_faults(run_dir: &Path, sim_time_s: f64) -> Result<Option<PathBuf>, PlotError> {
    let out = run_dir.join("plots").join("links.svg");
    let draw = |detail: String| PlotError::Draw {
        path: out.clone(),
        detail,
    };
    let text = std::fs::read_to_string(run_dir.join("faults.jsonl")).unwrap_or_default();
    let bins = (sim_time_s / LINK_BIN_S).ceil().max(1.0) as usize;
    let mut links: std::collections::BTreeMap<String, LinkTimeline> = Default::default();
    let mut process_faults: Vec<(f64, String)> = Vec::new();
    for line in text.lines() {
        let Ok(record) = serde_json::from_str::<serde_json::Value>(line) else {
            continue;
        };
        let t_ns = record["t_ns"].as_u64().unwrap_or(0);
        let t_s = t_ns as f64 * 1e-9;
        if let Some(fault) = record["fault"].as_str() {
            let subject = record["process"].as_str().unwrap_or_default();
            process_faults.push((t_s, format!("{fault} {subject}")));
            continue;
        }
        let service = record["service"].as_str().unwrap_or_default();
        let name = format!(
            "{} -> {} ({})",
            record["from"].as_str().unwrap_or("?"),
            record["to"].as_str().unwrap_or("?"),
            service.rsplit('/').next().unwrap_or(service)
        );
        let link = links.entry(name).or_insert_with(|| LinkTimeline {
            drops: vec![0; bins],
            max_delay_ms: vec![0.0; bins],
            ..LinkTimeline::default()
        });
        let bin = ((t_ns / LINK_BIN_NS) as usize).min(bins - 1);
        // A delay line stands for `count` decisions.
        link.decisions += record["count"].as_u64().unwrap_or(1) as usize;
        match record["fate"].as_str() {
            Some("drop") => link.drops[bin] += 1,
            // A line per window's delays (`DelayRange`).
            Some("delay") => {
                let delay_ms = record["delay_max_ns"].as_u64().unwrap_or(0) as f64 * 1e-6;
                link.max_delay_ms[bin] = link.max_delay_ms[bin].max(delay_ms);
            }
            _ => {}
        }
    }
    if links.is_empty() && process_faults.is_empty() {
        return Ok(None);
    }
    let mut shown: Vec<(String, LinkTimeline)> = links.into_iter().collect();
    shown.sort_by_key(|(_, link)| std::cmp::Reverse(link.decisions));
    shown.truncate(MAX_LINK_PANELS);
    std::fs::create_dir_all(out.parent().expect("plots dir")).map_err(|e| draw(e.to_string()))?;
    let panels = shown.len().max(1);
    let svg_path = out.clone();
    let root = SVGBackend::new(&svg_path, (1280, 220 * panels as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw(e.to_string()))?;
    let areas = root.split_evenly((panels, 1));
    for (area, (name, link)) in areas.iter().zip(&shown) {
        let max_rate = link.drops.iter().copied().max().unwrap_or(0) as f64 / LINK_BIN_S;
        let max_delay = link.max_delay_ms.iter().copied().fold(0.0, f64::max);
        let mut chart = ChartBuilder::on(area)
            .caption(name, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(55)
            .right_y_label_area_size(55)
            .build_cartesian_2d(
                axis(0.0, sim_time_s.max(LINK_BIN_S)),
                axis(0.0, (max_rate * 1.1).max(1.0)),
            )
            .map_err(|e| draw(e.to_string()))?
            .set_secondary_coord(
                axis(0.0, sim_time_s.max(LINK_BIN_S)),
                axis(0.0, (max_delay * 1.1).max(1.0)),
            );
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc("drops / s")
            .draw()
            .map_err(|e| draw(e.to_string()))?;
        chart
            .configure_secondary_axes()
            .y_desc("largest delay [ms]")
            .draw()
            .map_err(|e| draw(e.to_string()))?;
        let bin_t = |bin: usize| bin as f64 * LINK_BIN_S;
        chart
            .draw_series(link.drops.iter().enumerate().filter(|(_, d)| **d > 0).map(
                |(bin, drops)| {
                    Rectangle::new(
                        [
                            (bin_t(bin), 0.0),
                            (bin_t(bin + 1), f64::from(*drops) / LINK_BIN_S),
                        ],
                        RED.mix(0.6).filled(),
                    )
                },
            ))
            .map_err(|e| draw(e.to_string()))?;
        chart
            .draw_secondary_series(LineSeries::new(
                link.max_delay_ms
                    .iter()
                    .enumerate()
                    .map(|(bin, delay)| (bin_t(bin), *delay)),
                BLUE.stroke_width(1),
            ))
            .map_err(|e| draw(e.to_string()))?;
        for (t_s, label) in &process_faults {
            let top = (max_rate * 1.1).max(1.0);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    [(*t_s, 0.0), (*t_s, top)],
                    BLACK.stroke_width(1),
                )))
                .map_err(|e| draw(e.to_string()))?;
            chart
                .draw_series(std::iter::once(Text::new(
                    label.clone(),
                    (*t_s, top * 0.95),
                    ("sans-serif", 12),
                )))
                .map_err(|e| draw(e.to_string()))?;
        }
    }
    root.present().map_err(|e| draw(e.to_string()))?;
    Ok(Some(out))
}

/// Largest coordinate magnitude a chart axis spans.
const AXIS_LIMIT: f64 = 1e12;

/// A chart axis from `lo` to `hi` that plotters can draw: its tick search spins
/// for ever on an infinite width (bounds of ±1e308) and divides by a zero one.
/// Ends are clamped to ±[`AXIS_LIMIT`] (NaN to 0); a degenerate axis spans ±1
/// about its end.
fn axis(lo: f64, hi: f64) -> Range<f64> {
    let clamp = |v: f64| {
        if v.is_nan() {
            0.0
        } else {
            v.clamp(-AXIS_LIMIT, AXIS_LIMIT)
        }
    };
    let (lo, hi) = (clamp(lo), clamp(hi));
    if lo < hi { lo..hi } else { lo - 1.0..lo + 1.0 }
}

/// `value` clamped into `axis` (NaN stays NaN): a point far outside a chart
/// overflows plotters' pixel arithmetic.
/// Draws a chart's legend, boxed on a light background.
fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()
        .map_err(|e| e.to_string())
}

/// A legend entry's key: a short line in the series' colour.
fn line_key(colour: impl Color) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    let colour = colour.to_rgba();
    move |(x, y)| PathElement::new([(x, y), (x + 16, y)], colour)
}

fn on(axis: &Range<f64>, value: f64) -> f64 {
    value.clamp(axis.start, axis.end)
}

/// A closed polygon in a chart's coordinates.
type Outline = Vec<(f64, f64)>;

/// An obstacle's outline in the top view (x, y) and its x–z extent in the side
/// view.
fn obstacle_outlines(obstacle: &scenario::Obstacle) -> (Outline, Outline) {
    use scenario::Obstacle;
    let rectangle = |(x0, x1): (f64, f64), (y0, y1): (f64, f64)| {
        vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]
    };
    let circle = |(cx, cy): (f64, f64), r: f64| {
        (0..=24)
            .map(|k| {
                let a = f64::from(k) * std::f64::consts::TAU / 24.0;
                (cx + r * a.cos(), cy + r * a.sin())
            })
            .collect::<Vec<_>>()
    };
    // A rectangle of half extents `(hx, hy)` about `centre`, turned by `yaw`.
    let turned = |centre: (f64, f64), (hx, hy): (f64, f64), yaw: f64| {
        let (sin, cos) = yaw.sin_cos();
        [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy), (-hx, -hy)]
            .iter()
            .map(|&(x, y)| (centre.0 + cos * x - sin * y, centre.1 + sin * x + cos * y))
            .collect::<Vec<_>>()
    };
    let x_extent = |points: &[(f64, f64)]| {
        points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.0), hi.max(p.0))
            })
    };
    let top = match *obstacle {
        Obstacle::Box {
            center,
            size,
            yaw_deg,
        } => turned(
            (center[0], center[1]),
            (size[0] / 2.0, size[1] / 2.0),
            yaw_deg.to_radians(),
        ),
        Obstacle::Cylinder { base, radius, .. } => circle((base[0], base[1]), radius),
        Obstacle::Sphere { center, radius } => circle((center[0], center[1]), radius),
        Obstacle::Wall {
            from,
            to,
            thickness,
            ..
        } => {
            let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
            turned(
                ((from[0] + to[0]) / 2.0, (from[1] + to[1]) / 2.0),
                ((dx * dx + dy * dy).sqrt() / 2.0, thickness / 2.0),
                dy.atan2(dx),
            )
        }
    };
    let heights = match *obstacle {
        Obstacle::Box { center, size, .. } => {
            (center[2] - size[2] / 2.0, center[2] + size[2] / 2.0)
        }
        Obstacle::Cylinder { height, .. } | Obstacle::Wall { height, .. } => (0.0, height),
        Obstacle::Sphere { center, radius } => (center[2] - radius, center[2] + radius),
    };
    let side = rectangle(x_extent(&top), heights);
    (top, side)
}

/// Draws `plots/formation.svg`: the fleet's paths seen from above and from the
/// side with the obstacles (the paper's Fig. 14), and the worst pair-distance
/// error over time, grey where a regroup after a change of shape left it out of
/// the check (Fig. 15).
pub fn formation(
    run_dir: &Path,
    scenario: &Scenario,
    report: &crate::formation::Report,
) -> Result<PathBuf, PlotError> {
    let tracks = truth::read_tracks(run_dir)?;
    let out = run_dir.join("plots").join("formation.svg");
    let draw = |detail: String| PlotError::Draw {
        path: out.clone(),
        detail,
    };
    std::fs::create_dir_all(out.parent().expect("plots dir")).map_err(|e| draw(e.to_string()))?;
    let [min_x, min_y, min_z] = scenario.world.bounds.min;
    let [max_x, max_y, max_z] = scenario.world.bounds.max;
    let width = 1600;
    let svg_path = out.clone();
    let root = SVGBackend::new(&svg_path, (width, 1000)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw(e.to_string()))?;
    let panels = root.split_evenly((3, 1));
    let t_end = report.timeline.last().map_or(1.0, |s| s.t_s.max(1.0));
    let (x_axis, y_axis, z_axis) = (axis(min_x, max_x), axis(min_y, max_y), axis(min_z, max_z));
    let chart = |area, caption: &str, x: Range<f64>, y: Range<f64>| {
        ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(x, y)
    };
    let mut top = chart(
        &panels[0],
        "top view (x, y) [m]",
        x_axis.clone(),
        y_axis.clone(),
    )
    .map_err(|e| draw(e.to_string()))?;
    let mut side = chart(
        &panels[1],
        "side view (x, z) [m]",
        x_axis.clone(),
        z_axis.clone(),
    )
    .map_err(|e| draw(e.to_string()))?;
    let worst = report
        .timeline
        .iter()
        .map(|s| s.worst_error_m)
        .fold(0.3, f64::max);
    let mut error = chart(
        &panels[2],
        "worst |pair distance − nominal| [m] (grey: regroup after a change of shape, left out)",
        axis(0.0, t_end),
        axis(0.0, worst * 1.05),
    )
    .map_err(|e| draw(e.to_string()))?;
    for chart in [&mut top, &mut side] {
        chart
            .configure_mesh()
            .draw()
            .map_err(|e| draw(e.to_string()))?;
    }
    error
        .configure_mesh()
        .x_desc("t [s]")
        .draw()
        .map_err(|e| draw(e.to_string()))?;
    for obstacle in &scenario.world.obstacles {
        let (outline_top, outline_side) = obstacle_outlines(obstacle);
        top.draw_series([Polygon::new(outline_top, BLACK.mix(0.3).filled())])
            .map_err(|e| draw(e.to_string()))?;
        side.draw_series([Polygon::new(outline_side, BLACK.mix(0.3).filled())])
            .map_err(|e| draw(e.to_string()))?;
    }
    let formation = scenario.formation.as_ref();
    for (index, (name, track)) in tracks.iter().enumerate() {
        if formation.is_some_and(|f| !f.members().any(|m| m == name)) {
            continue;
        }
        let colour = Palette99::pick(index).to_rgba();
        top.draw_series(LineSeries::new(
            track
                .iter()
                .map(|s| (on(&x_axis, s.position[0]), on(&y_axis, s.position[1]))),
            colour.stroke_width(2),
        ))
        .map_err(|e| draw(e.to_string()))?
        .label(name.as_str())
        .legend(line_key(colour));
        side.draw_series(LineSeries::new(
            track
                .iter()
                .map(|s| (on(&x_axis, s.position[0]), on(&z_axis, s.position[2]))),
            colour.stroke_width(2),
        ))
        .map_err(|e| draw(e.to_string()))?;
    }
    legend(&mut top).map_err(draw)?;
    let points = |counted: bool| {
        report
            .timeline
            .iter()
            .filter(move |s| s.counted == counted)
            .map(move |s| {
                let style = if counted {
                    BLUE.filled()
                } else {
                    BLACK.mix(0.3).filled()
                };
                Circle::new((s.t_s, s.worst_error_m), 2, style)
            })
    };
    error
        .draw_series(points(false))
        .map_err(|e| draw(e.to_string()))?;
    error
        .draw_series(points(true))
        .map_err(|e| draw(e.to_string()))?;
    root.present().map_err(|e| draw(e.to_string()))?;
    Ok(out)
}

/// Draws `plots/fig15.svg`, the paper's Fig. 15 box plots: a panel per
/// reference drone, with a box of its counted distance errors to each other
/// drone and one of them all (the summary's `by_reference`), whiskers at min
/// and max; the limits of the scenario's `formation_distance_error_max_m`
/// checks in red.
pub fn fig15(
    run_dir: &Path,
    scenario: &Scenario,
    report: &crate::formation::Report,
) -> Result<PathBuf, PlotError> {
    use crate::formation::FiveNumbers;
    let out = run_dir.join("plots").join("fig15.svg");
    let draw = |detail: String| PlotError::Draw {
        path: out.clone(),
        detail,
    };
    std::fs::create_dir_all(out.parent().expect("plots dir")).map_err(|e| draw(e.to_string()))?;
    let limits: Vec<f64> = scenario
        .checks
        .iter()
        .filter(|c| c.metric == scenario::Metric::FormationDistanceErrorMax)
        .filter_map(|c| c.max)
        .collect();
    let top = report
        .distance_error_max(None)
        .into_iter()
        .chain(limits.iter().copied())
        .fold(0.05, f64::max)
        * 1.1;
    let members = &report.members;
    let columns = members.len().clamp(1, 4);
    let rows = members.len().div_ceil(columns).max(1);
    let svg_path = out.clone();
    let root =
        SVGBackend::new(&svg_path, (400 * columns as u32, 360 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw(e.to_string()))?;
    for (reference, area) in root.split_evenly((rows, columns)).iter().enumerate() {
        let Some(name) = members.get(reference) else {
            continue;
        };
        // A box per other drone, then the reference's whole box.
        let boxes: Vec<(String, Option<FiveNumbers>)> = report
            .pairs
            .iter()
            .filter_map(|p| match (p.a == reference, p.b == reference) {
                (true, _) => Some((&members[p.b], p)),
                (_, true) => Some((&members[p.a], p)),
                _ => None,
            })
            .map(|(other, p)| (other.clone(), FiveNumbers::of(&p.errors)))
            .chain([(
                "all".to_owned(),
                FiveNumbers::of(&report.reference_errors(name)),
            )])
            .collect();
        let labels: Vec<String> = boxes.iter().map(|(label, _)| label.clone()).collect();
        let mut chart = ChartBuilder::on(area)
            .caption(format!("reference {name}"), ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(axis(-0.5, boxes.len() as f64 - 0.5), axis(0.0, top))
            .map_err(|e| draw(e.to_string()))?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(boxes.len())
            .x_label_formatter(&|x| {
                let index = x.round();
                (index >= 0.0 && (x - index).abs() < 1e-6)
                    .then(|| labels.get(index as usize).cloned())
                    .flatten()
                    .unwrap_or_default()
            })
            .y_desc("|distance − nominal| [m]")
            .draw()
            .map_err(|e| draw(e.to_string()))?;
        for &limit in &limits {
            chart
                .draw_series([PathElement::new(
                    [(-0.5, limit), (boxes.len() as f64 - 0.5, limit)],
                    RED.stroke_width(1),
                )])
                .map_err(|e| draw(e.to_string()))?;
        }
        for (index, (_, numbers)) in boxes.iter().enumerate() {
            let Some(f) = numbers else { continue };
            let x = index as f64;
            let colour = if index + 1 == boxes.len() {
                BLACK
            } else {
                BLUE
            };
            let line = |points: [(f64, f64); 2]| PathElement::new(points, colour.stroke_width(1));
            chart
                .draw_series([
                    line([(x, f.min), (x, f.q1)]),
                    line([(x, f.q3), (x, f.max)]),
                    line([(x - 0.1, f.min), (x + 0.1, f.min)]),
                    line([(x - 0.1, f.max), (x + 0.1, f.max)]),
                    PathElement::new(
                        [(x - 0.3, f.median), (x + 0.3, f.median)],
                        colour.stroke_width(2),
                    ),
                ])
                .map_err(|e| draw(e.to_string()))?;
            chart
                .draw_series([Rectangle::new(
                    [(x - 0.3, f.q1), (x + 0.3, f.q3)],
                    colour.mix(0.2).filled(),
                )])
                .map_err(|e| draw(e.to_string()))?;
        }
    }
    root.present().map_err(|e| draw(e.to_string()))?;
    Ok(out)
}

/// Draws `plots/path-following.svg` like the paper's figures: the path with both
/// vehicles' tracks from above (Figs. 6, 9, 10, 13, 14), the formation errors q̃
/// over time with the drone's rides on the robot shaded (Figs. 7, 11, 15), and
/// the robot's linear and angular speeds with V_d (Figs. 8, 12, 16).
pub fn path_following(
    run_dir: &Path,
    scenario: &Scenario,
    report: &crate::path_following::Report,
) -> Result<PathBuf, PlotError> {
    let Some(mission) = scenario.path_following.as_ref() else {
        return Err(PlotError::Draw {
            path: run_dir.to_owned(),
            detail: "the scenario has no [path_following]".into(),
        });
    };
    let tracks = truth::read_tracks(run_dir)?;
    let out = run_dir.join("plots").join("path-following.svg");
    let draw = |detail: String| PlotError::Draw {
        path: out.clone(),
        detail,
    };
    std::fs::create_dir_all(out.parent().expect("plots dir")).map_err(|e| draw(e.to_string()))?;
    let svg_path = out.clone();
    let root = SVGBackend::new(&svg_path, (1600, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw(e.to_string()))?;
    let (top_area, right) = root.split_horizontally(640);
    let (error_area, speed_area) = right.split_vertically(400);
    let chart = |area, caption: &str, x: Range<f64>, y: Range<f64>| {
        ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(x, y)
    };
    let path = &mission.path;
    let (half_x, half_y) = (path.x_amplitude_m + 0.6, path.y_amplitude_m + 0.6);
    let half = half_x.max(half_y);
    let (x_axis, y_axis) = (axis(-half, half), axis(-half, half));
    let mut top = chart(
        &top_area,
        "top view (x, y) [m]",
        x_axis.clone(),
        y_axis.clone(),
    )
    .map_err(|e| draw(e.to_string()))?;
    top.configure_mesh()
        .draw()
        .map_err(|e| draw(e.to_string()))?;
    let curve = (0..=2000).map(|i| {
        let s = f64::from(i) / 2000.0 * 2.0 * path.period;
        let phase = std::f64::consts::PI * s / path.period;
        (
            path.x_amplitude_m * (2.0 * phase).sin(),
            path.y_amplitude_m * phase.sin(),
        )
    });
    top.draw_series(LineSeries::new(curve, BLACK.mix(0.4).stroke_width(1)))
        .map_err(|e| draw(e.to_string()))?
        .label("path")
        .legend(line_key(BLACK.mix(0.4)));
    for (name, colour) in [(&mission.ugv, BLUE), (&mission.uav, RED)] {
        let Some(track) = tracks.get(name.as_str()) else {
            continue;
        };
        top.draw_series(LineSeries::new(
            track
                .iter()
                .map(|s| (on(&x_axis, s.position[0]), on(&y_axis, s.position[1]))),
            colour.stroke_width(2),
        ))
        .map_err(|e| draw(e.to_string()))?
        .label(name.as_str())
        .legend(line_key(colour));
    }
    top.draw_series(report.touchdowns.iter().filter_map(|t| {
        let uav = truth::at(tracks.get(&mission.uav)?, t.t_s)?;
        Some(Cross::new(
            (uav.position[0], uav.position[1]),
            6,
            GREEN.stroke_width(3),
        ))
    }))
    .map_err(|e| draw(e.to_string()))?
    .label("touchdown")
    .legend(|(x, y)| Cross::new((x + 8, y), 5, GREEN.stroke_width(3)));
    legend(&mut top).map_err(draw)?;

    let t_end = report
        .station
        .last()
        .map_or(1.0, |r| r.t_s)
        .max(report.deviation.last().map_or(1.0, |d| d.0));
    let flying = || {
        report
            .station
            .iter()
            .filter(|r| r.phase != "landed" && r.phase != "done")
    };
    let worst = flying()
        .flat_map(|r| [r.error[0], r.error[1], r.error[3], r.error[4], r.error[5]])
        .map(f64::abs)
        .fold(0.2, f64::max)
        .min(4.0);
    let mut errors = chart(
        &error_area,
        "formation errors q̃ (blue bands: the drone rides the robot)",
        axis(0.0, t_end),
        axis(-worst, worst),
    )
    .map_err(|e| draw(e.to_string()))?;
    errors
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc("m, rad")
        .draw()
        .map_err(|e| draw(e.to_string()))?;
    errors
        .draw_series(
            report
                .rides
                .iter()
                .map(|&(a, b)| Rectangle::new([(a, -worst), (b, worst)], BLUE.mix(0.12).filled())),
        )
        .map_err(|e| draw(e.to_string()))?;
    let error_axis = axis(-worst, worst);
    for (index, (label, colour)) in [
        (0, ("x̃_f [m]", Palette99::pick(0).to_rgba())),
        (1, ("ỹ_f [m]", Palette99::pick(1).to_rgba())),
        (3, ("ρ̃_f [m]", Palette99::pick(2).to_rgba())),
        (4, ("α̃_f [rad]", Palette99::pick(3).to_rgba())),
        (5, ("β̃_f [rad]", Palette99::pick(4).to_rgba())),
    ] {
        // Breaks at the landed periods, where the shape has no value.
        let mut segments: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for row in &report.station {
            if row.phase == "landed" || row.phase == "done" {
                segments.push(Vec::new());
            } else if let Some(segment) = segments.last_mut() {
                segment.push((row.t_s, on(&error_axis, row.error[index])));
            }
        }
        let mut first = true;
        for segment in segments.into_iter().filter(|s| !s.is_empty()) {
            let series = errors
                .draw_series(LineSeries::new(segment, colour.stroke_width(1)))
                .map_err(|e| draw(e.to_string()))?;
            if std::mem::take(&mut first) {
                series.label(label).legend(line_key(colour));
            }
        }
    }
    legend(&mut errors).map_err(draw)?;

    // The robot's speeds by differencing its ground truth over 0.1 s.
    let ugv = tracks
        .get(mission.ugv.as_str())
        .map_or(&[][..], Vec::as_slice);
    let stride = ((0.1 * f64::from(scenario.world.tick_hz)).round() as usize).max(1);
    let speeds: Vec<(f64, f64, f64)> = ugv
        .iter()
        .zip(ugv.iter().skip(stride))
        .step_by(stride)
        .map(|(a, b)| {
            let dt = (b.t_s - a.t_s).max(f64::EPSILON);
            let (dx, dy) = (b.position[0] - a.position[0], b.position[1] - a.position[1]);
            let forward = dx * a.yaw.cos() + dy * a.yaw.sin();
            let turn = (b.yaw - a.yaw).sin().atan2((b.yaw - a.yaw).cos());
            (b.t_s, forward / dt, turn / dt)
        })
        .collect();
    let top_speed = speeds
        .iter()
        .flat_map(|&(_, v, w)| [v.abs(), w.abs()])
        .fold(1.0, f64::max)
        .min(10.0);
    let speed_axis = axis(-top_speed, top_speed);
    let mut speed = chart(
        &speed_area,
        "the robot's speeds: v [m/s], ω [rad/s], V_d [m/s]",
        axis(0.0, t_end),
        speed_axis.clone(),
    )
    .map_err(|e| draw(e.to_string()))?;
    speed
        .configure_mesh()
        .x_desc("t [s]")
        .draw()
        .map_err(|e| draw(e.to_string()))?;
    for (label, colour, values) in [
        (
            "v",
            BLUE,
            speeds.iter().map(|&(t, v, _)| (t, v)).collect::<Vec<_>>(),
        ),
        ("ω", RED, speeds.iter().map(|&(t, _, w)| (t, w)).collect()),
        (
            "V_d",
            BLACK,
            report
                .station
                .iter()
                .map(|r| (r.t_s, r.desired_speed_mps))
                .collect(),
        ),
    ] {
        speed
            .draw_series(LineSeries::new(
                values.into_iter().map(|(t, v)| (t, on(&speed_axis, v))),
                colour.stroke_width(1),
            ))
            .map_err(|e| draw(e.to_string()))?
            .label(label)
            .legend(line_key(colour));
    }
    legend(&mut speed).map_err(draw)?;
    root.present().map_err(|e| draw(e.to_string()))?;
    drop(root);
    // A picture to look at where no SVG viewer is at hand.
    let svg = std::fs::read_to_string(&out).map_err(|e| draw(e.to_string()))?;
    png(&svg, &out.with_extension("png")).map_err(draw)?;
    Ok(out)
}

/// Draws `plots/tree-avoidance.svg` (and `.png`): the flight seen from above with
/// the trees, the original line, the planner's reference and the flown path
/// (lidar-tree-avoidance-sdnlc Fig. 15); the tracking errors against the
/// autopilot's estimate (Fig. 13); the speeds on the ground truth (Fig. 12); and
/// the companion's lap with the most kept points, every return and the ones
/// eq. (12) keeps (Figs. 3–4).
pub fn tree_avoidance(
    run_dir: &Path,
    scenario: &Scenario,
    report: &crate::tree_avoidance::Report,
) -> Result<PathBuf, PlotError> {
    let out = run_dir.join("plots").join("tree-avoidance.svg");
    let draw = |detail: String| PlotError::Draw {
        path: out.clone(),
        detail,
    };
    std::fs::create_dir_all(out.parent().expect("plots dir")).map_err(|e| draw(e.to_string()))?;
    let svg_path = out.clone();
    let root = SVGBackend::new(&svg_path, (1600, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw(e.to_string()))?;
    let (left, right) = root.split_horizontally(900);
    let (top_area, lap_area) = left.split_vertically(560);
    let (error_area, speed_area) = right.split_vertically(450);
    let chart = |area, caption: &str, x: Range<f64>, y: Range<f64>| {
        ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(x, y)
    };

    // Top view over the trees near the flight.
    let points = report
        .track
        .iter()
        .map(|s| (s.position[0], s.position[1]))
        .chain(
            report
                .rows
                .iter()
                .filter_map(|r| Some((r.ref_x?, r.ref_y?))),
        )
        .chain([(report.goal[0], report.goal[1])]);
    let (mut lo, mut hi) = (
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for (x, y) in points {
        lo = (lo.0.min(x), lo.1.min(y));
        hi = (hi.0.max(x), hi.1.max(y));
    }
    let (x_axis, y_axis) = (axis(lo.0 - 1.5, hi.0 + 1.5), axis(lo.1 - 1.5, hi.1 + 1.5));
    let mut top = chart(
        &top_area,
        "top view (x, y) [m] (Fig. 15)",
        x_axis.clone(),
        y_axis.clone(),
    )
    .map_err(|e| draw(e.to_string()))?;
    top.configure_mesh()
        .draw()
        .map_err(|e| draw(e.to_string()))?;
    let bark = RGBColor(120, 80, 40);
    for obstacle in &scenario.world.obstacles {
        let (outline, _) = obstacle_outlines(obstacle);
        let inside = outline
            .iter()
            .all(|&(x, y)| x_axis.contains(&x) && y_axis.contains(&y));
        if inside {
            top.draw_series(std::iter::once(Polygon::new(
                outline,
                bark.mix(0.7).filled(),
            )))
            .map_err(|e| draw(e.to_string()))?;
        }
    }
    let start = report
        .track
        .first()
        .map_or((0.0, 0.0), |s| (s.position[0], s.position[1]));
    top.draw_series(DashedLineSeries::new(
        [start, (report.goal[0], report.goal[1])],
        6,
        4,
        GREEN.stroke_width(2),
    ))
    .map_err(|e| draw(e.to_string()))?
    .label("the line")
    .legend(line_key(GREEN));
    let mission = || report.rows.iter().filter(|r| r.phase == "mission");
    top.draw_series(LineSeries::new(
        mission().filter_map(|r| Some((on(&x_axis, r.ref_x?), on(&y_axis, r.ref_y?)))),
        CYAN.stroke_width(2),
    ))
    .map_err(|e| draw(e.to_string()))?
    .label("reference")
    .legend(line_key(CYAN));
    top.draw_series(LineSeries::new(
        report
            .track
            .iter()
            .map(|s| (on(&x_axis, s.position[0]), on(&y_axis, s.position[1]))),
        BLUE.stroke_width(2),
    ))
    .map_err(|e| draw(e.to_string()))?
    .label(format!("{} (ground truth)", report.vehicle))
    .legend(line_key(BLUE));
    let repulsions = report.events.iter().filter(|e| e["event"] == "repulsion");
    top.draw_series(repulsions.filter_map(|e| {
        let xy = e["obstacle"].as_array()?;
        Some(Cross::new(
            (xy.first()?.as_f64()?, xy.get(1)?.as_f64()?),
            5,
            RED.stroke_width(2),
        ))
    }))
    .map_err(|e| draw(e.to_string()))?
    .label("trunk as a repulsion saw it")
    .legend(|(x, y)| Cross::new((x + 8, y), 4, RED.stroke_width(2)));
    legend(&mut top).map_err(draw)?;

    // The tracking errors against the estimate (Fig. 13).
    let t_end = report.rows.last().map_or(1.0, |r| r.t_s);
    let errors: Vec<(f64, [f64; 3])> = mission()
        .filter_map(|r| {
            Some((
                r.t_s,
                [
                    r.ref_x? - r.est_x?,
                    r.ref_y? - r.est_y?,
                    r.ref_z? - r.est_z?,
                ],
            ))
        })
        .collect();
    three_over_time(
        &error_area,
        "tracking error, reference − estimate [m] (Fig. 13)",
        t_end,
        &errors,
        ["e_x", "e_y", "e_z"],
        (0.2, 5.0),
    )
    .map_err(draw)?;

    // Speeds on the ground truth, differenced over 0.1 s (Fig. 12).
    let stride = ((0.1 * f64::from(scenario.world.tick_hz)).round() as usize).max(1);
    let speeds: Vec<(f64, [f64; 3])> = report
        .track
        .iter()
        .zip(report.track.iter().skip(stride))
        .step_by(stride)
        .map(|(a, b)| {
            let dt = (b.t_s - a.t_s).max(f64::EPSILON);
            (
                b.t_s,
                [0, 1, 2].map(|i| (b.position[i] - a.position[i]) / dt),
            )
        })
        .collect();
    three_over_time(
        &speed_area,
        "speeds (ground truth) [m/s] (Fig. 12)",
        t_end,
        &speeds,
        ["ẋ", "ẏ", "ż"],
        (1.0, 20.0),
    )
    .map_err(draw)?;

    // The companion's fullest lap, in the body frame (Figs. 3–4).
    let lap: serde_json::Value = std::fs::read_to_string(
        run_dir
            .join("tree-avoidance")
            .join(format!("{}-companion-lap.json", report.vehicle)),
    )
    .ok()
    .and_then(|text| serde_json::from_str(&text).ok())
    .unwrap_or_default();
    let body = |value: &serde_json::Value| -> Option<(f64, f64)> {
        let range = value.get(0)?.as_f64()?;
        let angle = value.get(1)?.as_f64()?;
        Some((range * angle.cos(), range * angle.sin()))
    };
    let ranged: Vec<(f64, f64)> = lap["returns"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|r| {
            r.get(2)
                .and_then(serde_json::Value::as_f64)
                .is_some_and(|h| h > 0.0)
        })
        .filter_map(body)
        .collect();
    let kept: Vec<(f64, f64)> = lap["kept"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(body)
        .collect();
    let reach = 6.0;
    let mut lap_chart = chart(
        &lap_area,
        &format!(
            "LiDAR lap at t = {:.1} s, body frame [m]: returns and eq. (12)'s points (Figs. 3–4)",
            lap["t_s"].as_f64().unwrap_or(0.0)
        ),
        axis(-reach * 1.6, reach * 1.6),
        axis(-reach, reach),
    )
    .map_err(|e| draw(e.to_string()))?;
    lap_chart
        .configure_mesh()
        .draw()
        .map_err(|e| draw(e.to_string()))?;
    let within = |&(x, y): &(f64, f64)| x.abs() <= reach * 1.6 && y.abs() <= reach;
    lap_chart
        .draw_series(
            ranged
                .iter()
                .filter(|p| within(p))
                .map(|&p| Circle::new(p, 2, BLACK.mix(0.4).filled())),
        )
        .map_err(|e| draw(e.to_string()))?
        .label("returns")
        .legend(|(x, y)| Circle::new((x + 8, y), 3, BLACK.mix(0.4).filled()));
    lap_chart
        .draw_series(
            kept.iter()
                .filter(|p| within(p))
                .map(|&p| Circle::new(p, 3, RED.filled())),
        )
        .map_err(|e| draw(e.to_string()))?
        .label("kept (eq. 12)")
        .legend(|(x, y)| Circle::new((x + 8, y), 3, RED.filled()));
    legend(&mut lap_chart).map_err(draw)?;

    root.present().map_err(|e| draw(e.to_string()))?;
    drop(root);
    let svg = std::fs::read_to_string(&out).map_err(|e| draw(e.to_string()))?;
    png(&svg, &out.with_extension("png")).map_err(draw)?;
    Ok(out)
}

/// Three signals (x, y, z: red, blue, green) over `[0, t_end]` on a chart
/// symmetric about zero, as high as their largest magnitude kept within
/// `(least, most)`.
fn three_over_time(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    caption: &str,
    t_end: f64,
    samples: &[(f64, [f64; 3])],
    labels: [&str; 3],
    (least, most): (f64, f64),
) -> Result<(), String> {
    let height = samples
        .iter()
        .flat_map(|(_, v)| v.iter().map(|v| v.abs()))
        .fold(least, f64::max)
        .min(most);
    let value_axis = axis(-height, height);
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(axis(0.0, t_end), value_axis.clone())
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .draw()
        .map_err(|e| e.to_string())?;
    for (i, (label, colour)) in labels.into_iter().zip([RED, BLUE, GREEN]).enumerate() {
        chart
            .draw_series(LineSeries::new(
                samples.iter().map(|(t, v)| (*t, on(&value_axis, v[i]))),
                colour.stroke_width(1),
            ))
            .map_err(|e| e.to_string())?
            .label(label)
            .legend(line_key(colour));
    }
    legend(&mut chart)
}

/// Renders the SVG to a PNG with the machine's fonts (text is left out if it has none).
pub fn png(svg: &str, path: &Path) -> Result<(), String> {
    let fonts = resvg::usvg::FontdbResolver::new(|| {
        let mut db = resvg::usvg::fontdb::Database::new();
        db.load_system_fonts();
        // The plot asks for the generic `sans-serif`, which fontdb maps to a named
        // family the machine may not have: map it to one it has.
        let installed = |name: &str| {
            db.faces()
                .flat_map(|face| &face.families)
                .any(|(family, _)| family == name)
        };
        let family = ["DejaVu Sans", "Liberation Sans", "Noto Sans"]
            .into_iter()
            .find(|name| installed(name))
            .map(str::to_owned)
            .or_else(|| {
                db.faces()
                    .find_map(|face| face.families.first().map(|(name, _)| name.clone()))
            });
        if let Some(family) = family {
            db.set_sans_serif_family(family);
        }
        db
    });
    let resolvers = resvg::usvg::Resolvers {
        font: &fonts,
        ..Default::default()
    };
    let tree = resvg::usvg::Tree::from_str(svg, &resvg::usvg::Options::default(), &resolvers)
        .map_err(|e| format!("the SVG: {e}"))?;
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height())
        .ok_or_else(|| format!("a {}×{} picture", size.width(), size.height()))?;
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::default(),
        &mut pixmap.as_mut(),
    );
    pixmap
        .save_png(path)
        .map_err(|e| format!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_are_finite_and_of_positive_width() {
        assert_eq!(axis(-3.0, 3.0), -3.0..3.0);
        assert_eq!(axis(-1e308, 1e308), -AXIS_LIMIT..AXIS_LIMIT);
        assert_eq!(axis(0.0, f64::INFINITY), 0.0..AXIS_LIMIT);
        assert_eq!(axis(2.0, 2.0), 1.0..3.0);
        assert_eq!(axis(f64::NAN, f64::NAN), -1.0..1.0);
    }

    /// Regression: world bounds of ±1e308 (which validation now refuses) made
    /// the top view's tick search spin for ever.
    #[test]
    fn huge_bounds_are_drawn() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut scenario = Scenario::from_path(&root.join("../scenarios/hover.toml"))
            .unwrap_or_else(|e| panic!("{e}"));
        scenario.world.bounds.min = [-1e308; 3];
        scenario.world.bounds.max = [1e308; 3];
        let run_dir = std::env::temp_dir().join(format!("fleetlab-plot-{}", std::process::id()));
        std::fs::create_dir_all(run_dir.join("world")).expect("temp dir");
        std::fs::write(
            run_dir.join("world/truth.csv"),
            "t_s,vehicle,x,y,z,yaw\n0,qdrone,0,0,0,0\n1,qdrone,1e300,0,1,0\n",
        )
        .expect("truth.csv");
        let drawn = trajectories(&run_dir, &scenario);
        std::fs::remove_dir_all(&run_dir).expect("cleanup");
        drawn.unwrap_or_else(|e| panic!("{e}"));
    }
}

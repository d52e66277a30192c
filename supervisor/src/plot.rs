//! The run's pictures, drawn from the world's ground truth (`world/truth.csv`):
//! `plots/trajectories.svg`, a top view of every vehicle's path inside the lab's
//! bounds (equal axes) with the obstacles' footprints, each vehicle's height over
//! time, and, for vehicles holding a position, their distance to the setpoint over
//! time; `plots/links.svg`, what the lab network did to each link; and for a
//! formation flight `plots/formation.svg`.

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
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], colour));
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
    top_chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()
        .map_err(|e| draw(e.to_string()))?;
    root.present().map_err(|e| draw(e.to_string()))?;
    Ok(out)
}

/// Most links drawn in `plots/links.svg` (those with the most decisions).
const MAX_LINK_PANELS: usize = 6;
/// Width of a time bin of `plots/links.svg` (ns, and s).
const LINK_BIN_NS: u64 = 100_000_000;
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
        link.decisions += 1;
        match record["fate"].as_str() {
            Some("drop") => link.drops[bin] += 1,
            _ => {
                let release_s = record["release_ns"].as_u64().unwrap_or(0) as f64 * 1e-9;
                let delay_ms = (release_s - t_s).max(0.0) * 1e3;
                link.max_delay_ms[bin] = link.max_delay_ms[bin].max(delay_ms);
            }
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
/// error over time, grey where a manoeuvre left it out of the check (Fig. 15).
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
        .filter_map(|s| s.worst_error_m)
        .fold(0.3, f64::max);
    let mut error = chart(
        &panels[2],
        "worst pair distance − formation value [m] (grey: manoeuvre, not checked)",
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
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], colour));
        side.draw_series(LineSeries::new(
            track
                .iter()
                .map(|s| (on(&x_axis, s.position[0]), on(&z_axis, s.position[2]))),
            colour.stroke_width(2),
        ))
        .map_err(|e| draw(e.to_string()))?;
    }
    top.configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()
        .map_err(|e| draw(e.to_string()))?;
    let points = |held: bool| {
        report
            .timeline
            .iter()
            .filter(move |s| s.held == held)
            .filter_map(move |s| {
                let style = if held {
                    BLUE.filled()
                } else {
                    BLACK.mix(0.3).filled()
                };
                s.worst_error_m.map(|e| Circle::new((s.t_s, e), 2, style))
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

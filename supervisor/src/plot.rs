//! The run's picture: `plots/trajectories.svg`, drawn from the world's ground truth
//! (`world/truth.csv`): a top view of every vehicle's path inside the lab's bounds
//! (equal axes), each vehicle's height over time, and, for vehicles holding a
//! position, their distance to the setpoint over time.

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
    // The top view keeps equal axes: its panel's aspect is the lab's.
    let top_height = 480;
    let top_width = ((max_x - min_x) / (max_y - min_y) * f64::from(top_height)).round() as u32;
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
        .build_cartesian_2d(min_x..max_x, min_y..max_y)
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
        .build_cartesian_2d(0.0..t_end, 0.0..max_z)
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
        .build_cartesian_2d(0.0..t_end, 0.0..max_error * 1.1)
        .map_err(|e| draw(e.to_string()))?;
    error_chart
        .configure_mesh()
        .x_desc("t [s]")
        .draw()
        .map_err(|e| draw(e.to_string()))?;
    for (index, (name, track)) in tracks.iter().enumerate() {
        let colour = Palette99::pick(index).to_rgba();
        top_chart
            .draw_series(LineSeries::new(
                track.iter().map(|s| (s.position[0], s.position[1])),
                colour.stroke_width(2),
            ))
            .map_err(|e| draw(e.to_string()))?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 16, y)], colour));
        side_chart
            .draw_series(LineSeries::new(
                track.iter().map(|s| (s.t_s, s.position[2])),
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
                0.0..sim_time_s.max(LINK_BIN_S),
                0.0..(max_rate * 1.1).max(1.0),
            )
            .map_err(|e| draw(e.to_string()))?
            .set_secondary_coord(
                0.0..sim_time_s.max(LINK_BIN_S),
                0.0..(max_delay * 1.1).max(1.0),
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

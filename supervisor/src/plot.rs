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
        |name: &str, s: &truth::Sample| setpoints.get(name).map(|p| truth::distance(s, *p));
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

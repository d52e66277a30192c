//! `sweep.svg` and `sweep.png`: per check, the pass rate of each grid point and the
//! distribution of the check's value over the seeds (one dot per run, red when it
//! failed), with the check's limits as dashed lines. The PNG is the SVG rendered.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::Plan;
use super::report::{self, Limits, RunRecord};

const ROW_HEIGHT: u32 = 200;
const RATE_WIDTH: u32 = 360;
const VALUE_WIDTH: u32 = 760;
const TITLE_HEIGHT: u32 = 40;

/// Draws both files; returns their paths.
pub fn draw(
    dir: &Path,
    plan: &Plan,
    limits: &[BTreeMap<String, Limits>],
    records: &[RunRecord],
) -> Result<Vec<PathBuf>, String> {
    let svg = svg(plan, limits, records).map_err(|e| format!("drawing: {e}"))?;
    let svg_path = dir.join("sweep.svg");
    std::fs::write(&svg_path, &svg).map_err(|e| format!("{}: {e}", svg_path.display()))?;
    let png_path = dir.join("sweep.png");
    crate::plot::png(&svg, &png_path)?;
    Ok(vec![svg_path, png_path])
}

fn svg(
    plan: &Plan,
    limits: &[BTreeMap<String, Limits>],
    records: &[RunRecord],
) -> Result<String, Box<dyn std::error::Error>> {
    let checks: Vec<String> = report::summarise(records, None, |_| true)
        .into_iter()
        .map(|s| s.check)
        .collect();
    let points = plan.variants.len();
    let height = TITLE_HEIGHT + ROW_HEIGHT * checks.len() as u32;
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (RATE_WIDTH + VALUE_WIDTH, height))
            .into_drawing_area();
        root.fill(&WHITE)?;
        let (title, body) = root.split_vertically(TITLE_HEIGHT);
        let passed = records.iter().filter(|r| r.passed).count();
        title.titled(
            &format!(
                "{}: {passed}/{} runs passed, seeds {}",
                plan.scenario,
                records.len(),
                super::seed_text(&plan.seeds)
            ),
            ("sans-serif", 20),
        )?;
        let rows = body.split_evenly((checks.len(), 1));
        for (check, row) in checks.iter().zip(rows) {
            let (rate_area, value_area) = row.split_horizontally(RATE_WIDTH);
            let results: Vec<(usize, bool, Option<f64>)> = records
                .iter()
                .map(|r| {
                    let c = if check == report::RUN_ROW {
                        Some((r.passed, r.sim_time_s))
                    } else {
                        r.checks
                            .iter()
                            .find(|c| &c.name == check)
                            .map(|c| (c.passed, c.value))
                    };
                    let (passed, value) = c.unwrap_or((false, None));
                    (r.variant, passed, value)
                })
                .collect();
            let x_range = -0.5..(points as f64 - 0.5);
            let mut rate = ChartBuilder::on(&rate_area)
                .caption(format!("{check}: pass rate"), ("sans-serif", 15))
                .margin(8)
                .x_label_area_size(25)
                .y_label_area_size(40)
                .build_cartesian_2d(x_range.clone(), 0.0..1.05)?;
            rate.configure_mesh()
                .x_labels(points.min(12))
                .x_label_formatter(&|x| variant_tick(*x, points))
                .y_labels(6)
                .disable_x_mesh()
                .draw()?;
            rate.draw_series((0..points).map(|v| {
                let of_point: Vec<_> = results.iter().filter(|(p, _, _)| *p == v).collect();
                let share = of_point.iter().filter(|(_, ok, _)| *ok).count() as f64
                    / of_point.len().max(1) as f64;
                let colour = if share >= 1.0 {
                    GREEN.mix(0.6)
                } else {
                    RED.mix(0.6)
                };
                Rectangle::new(
                    [(v as f64 - 0.3, 0.0), (v as f64 + 0.3, share)],
                    colour.filled(),
                )
            }))?;
            let check_limits = limits
                .first()
                .and_then(|l| l.get(check).copied())
                .unwrap_or_default();
            let values: Vec<f64> = results.iter().filter_map(|(_, _, v)| *v).collect();
            let (low, high) = value_range(&values, check_limits);
            let limit = records
                .iter()
                .flat_map(|r| &r.checks)
                .find(|c| &c.name == check)
                .map_or("sim time reached [s]", |c| c.limit.as_str());
            let mut chart = ChartBuilder::on(&value_area)
                .caption(
                    format!("{check}: value per run ({limit})"),
                    ("sans-serif", 15),
                )
                .margin(8)
                .x_label_area_size(25)
                .y_label_area_size(60)
                .build_cartesian_2d(x_range, low..high)?;
            chart
                .configure_mesh()
                .x_labels(points.min(12))
                .x_label_formatter(&|x| variant_tick(*x, points))
                .y_labels(6)
                .disable_x_mesh()
                .draw()?;
            for limit in [check_limits.min, check_limits.max].into_iter().flatten() {
                if (low..=high).contains(&limit) {
                    chart.draw_series(DashedLineSeries::new(
                        [(-0.5, limit), (points as f64 - 0.5, limit)],
                        6,
                        4,
                        BLACK.stroke_width(1),
                    ))?;
                }
            }
            // The runs of a grid point are spread across its column in seed order.
            let mut seen = vec![0usize; points];
            let per_point = plan.seeds.len().max(1) as f64;
            chart.draw_series(results.iter().filter_map(|(v, passed, value)| {
                let value = (*value)?;
                let k = seen[*v];
                seen[*v] += 1;
                let x = *v as f64 - 0.35 + 0.7 * (k as f64 + 0.5) / per_point;
                let colour = if *passed { BLUE.mix(0.7) } else { RED.mix(0.9) };
                Some(Circle::new((x, value), 3, colour.filled()))
            }))?;
        }
        root.present()?;
    }
    Ok(out)
}

/// Tick labels name the grid point (`v0`, `v1`, …; `sweep.json` maps them to values).
fn variant_tick(x: f64, points: usize) -> String {
    let index = x.round();
    if (x - index).abs() < 1e-6 && index >= 0.0 && (index as usize) < points {
        if points == 1 {
            "all seeds".to_owned()
        } else {
            format!("v{index}")
        }
    } else {
        String::new()
    }
}

/// The value axis: the values, and the limits where they are near them (a limit far
/// from every value would squeeze the values into a line).
fn value_range(values: &[f64], limits: Limits) -> (f64, f64) {
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let (mut low, mut high) = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    if finite.is_empty() {
        (low, high) = (0.0, 1.0);
    }
    if high - low <= high.abs().max(low.abs()) * 1e-9 {
        // Every run gave the same value: centre it.
        let half = (high.abs() * 0.1).max(1.0);
        (low, high) = (low - half, high + half);
    }
    let span = (high - low).max(high.abs().max(low.abs()) * 0.1).max(1e-9);
    for limit in [limits.min, limits.max].into_iter().flatten() {
        if limit.is_finite() && limit >= low - 2.0 * span && limit <= high + 2.0 * span {
            low = low.min(limit);
            high = high.max(limit);
        }
    }
    let pad = ((high - low) * 0.08).max(1e-9);
    (low - pad, high + pad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_value_axis_takes_near_limits_and_leaves_far_ones() {
        let near = Limits {
            min: None,
            max: Some(0.05),
        };
        let (low, high) = value_range(&[0.01, 0.03], near);
        assert!(low < 0.01 && high > 0.05, "{low} {high}");
        let far = Limits {
            min: None,
            max: Some(1e308),
        };
        let (low, high) = value_range(&[0.01, 0.03], far);
        assert!(high < 1.0, "{low} {high}");
        let (low, high) = value_range(&[], Limits::default());
        assert!(low < 0.0 && high > 1.0);
        let (low, high) = value_range(&[2.0, 2.0], Limits::default());
        assert!(low < 2.0 && high > 2.0);
    }
}

//! The validation curves of a training run as a PNG: for each val part
//! (dataset-1, the unseen style; dataset-2) a panel of every task's
//! network-to-fill MPJPE ratio against minutes of training (1 = no better
//! than the classical fill; lower is better).

use std::path::Path;

use phasemp_pae::plots::{color, have_font, FONT};
use plotters::prelude::*;

use crate::error::{CompletionError, Result};
use crate::training::EpochReport;

/// Writes the curves of `history` to `path` (PNG, 1400 × 520 px).
pub fn plot_val_curves(history: &[EpochReport], title: &str, path: &Path) -> Result<()> {
    let e = |err: String| CompletionError::Data(format!("{}: {err}", path.display()));
    let text = have_font();
    let parts: Vec<String> = history
        .first()
        .map(|h| h.val.iter().map(|p| p.part.clone()).collect())
        .unwrap_or_default();
    if parts.is_empty() {
        return Err(e("no validated epoch to plot".into()));
    }
    let minutes = |h: &EpochReport| (h.total_seconds / 60.0) as f32;
    let x_max = history.iter().map(minutes).fold(1.0f32, f32::max) * 1.03;
    let ratios = history.iter().flat_map(|h| {
        h.val
            .iter()
            .flat_map(|p| p.tasks.iter().map(|t| t.ratio() as f32))
    });
    let y_max = ratios.fold(0.0f32, f32::max).clamp(0.2, 2.0) * 1.05;
    let root = BitMapBackend::new(path, (1400, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let body = if text {
        root.titled(title, (FONT, 20))
            .map_err(|x| e(x.to_string()))?
    } else {
        root.clone()
    };
    let panels = body.split_evenly((1, parts.len()));
    for (pi, part) in parts.iter().enumerate() {
        let mut b = ChartBuilder::on(&panels[pi]);
        b.margin(12);
        if text {
            b.caption(
                format!("{part}: network / classical fill (MPJPE)"),
                (FONT, 16),
            )
            .x_label_area_size(36)
            .y_label_area_size(48);
        }
        let mut chart = b
            .build_cartesian_2d(0f32..x_max, 0f32..y_max)
            .map_err(|x| e(x.to_string()))?;
        let mut mesh = chart.configure_mesh();
        if text {
            mesh.x_desc("minutes of training").y_desc("ratio");
        } else {
            mesh.disable_x_mesh().disable_y_mesh();
        }
        mesh.draw().map_err(|x| e(x.to_string()))?;
        let tasks: Vec<String> = history[0].val[pi]
            .tasks
            .iter()
            .map(|t| t.task.clone())
            .collect();
        for (ti, task) in tasks.iter().enumerate() {
            let points: Vec<(f32, f32)> = history
                .iter()
                .filter_map(|h| {
                    let t = h.val.get(pi)?.tasks.iter().find(|t| &t.task == task)?;
                    Some((minutes(h), t.ratio() as f32))
                })
                .collect();
            let c = color(ti);
            let series = chart
                .draw_series(LineSeries::new(points.clone(), c.stroke_width(2)))
                .map_err(|x| e(x.to_string()))?;
            if text {
                series.label(task.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
            }
            chart
                .draw_series(points.iter().map(|&p| Circle::new(p, 3, c.filled())))
                .map_err(|x| e(x.to_string()))?;
        }
        // The classical fill itself.
        chart
            .draw_series(LineSeries::new(
                vec![(0.0, 1.0), (x_max, 1.0)],
                BLACK.mix(0.4),
            ))
            .map_err(|x| e(x.to_string()))?;
        if text {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.3))
                .label_font((FONT, 13))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|x| e(x.to_string()))?;
        }
    }
    root.present().map_err(|x| e(x.to_string()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validation::{PartFigures, TaskFigures};

    #[test]
    fn a_run_of_two_epochs_is_drawn_and_an_empty_one_refused() {
        let epoch = |i: usize| EpochReport {
            epoch: i,
            train_loss: 1.0,
            train_position_cm: 1.0,
            learning_rate: 1e-3,
            val: vec![PartFigures {
                part: "dataset-1".into(),
                tasks: vec![TaskFigures {
                    task: "keys30".into(),
                    windows: 4,
                    network_mm: 30.0 - i as f64,
                    fill_mm: 60.0,
                }],
            }],
            score: 0.5,
            best: true,
            seconds: 60.0,
            total_seconds: 60.0 * (i + 1) as f64,
        };
        let dir = std::env::temp_dir().join(format!("phasemp-curves-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("curves.png");
        plot_val_curves(&[epoch(0), epoch(1)], "test", &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        assert!(plot_val_curves(&[], "test", &path).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}

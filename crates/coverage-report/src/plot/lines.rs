use std::path::{Path, PathBuf};

use plotters::prelude::*;

use coverage_runlog::TickRow;

use super::{both, colour, Figure};
use crate::ReportError;

struct LineFigure<'a> {
    title: &'a str,
    y_label: &'a str,
    series: Vec<(&'a str, Vec<(f64, f64)>)>,
    log_y: bool,
}

fn e<E: std::fmt::Debug>(err: E) -> String {
    format!("{err:?}")
}

impl Figure for LineFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String> {
        root.fill(&WHITE).map_err(e)?;
        let pts = self.series.iter().flat_map(|s| s.1.iter());
        let (mut x1, mut y0, mut y1) = (0.0f64, f64::INFINITY, f64::NEG_INFINITY);
        for &(x, y) in pts {
            if y.is_finite() && (!self.log_y || y > 0.0) {
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        if !y0.is_finite() {
            (y0, y1) = (1e-6, 1.0);
        }
        if y1 <= y0 {
            y1 = y0 + 1.0;
        }
        let mut b = ChartBuilder::on(root);
        b.caption(self.title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(70);
        if self.log_y {
            let y0 = y0.max(y1 * 1e-12);
            let mut chart = b
                .build_cartesian_2d(0.0..x1.max(1e-9), (y0..y1 * 1.5).log_scale())
                .map_err(e)?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(self.y_label)
                .draw()
                .map_err(e)?;
            for (i, (name, s)) in self.series.iter().enumerate() {
                let c = colour(i);
                chart
                    .draw_series(LineSeries::new(
                        s.iter().copied().filter(|p| p.1 > 0.0),
                        c.stroke_width(2),
                    ))
                    .map_err(e)?
                    .label(*name)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .border_style(BLACK)
                .background_style(WHITE.mix(0.85))
                .draw()
                .map_err(e)?;
        } else {
            let pad = 0.05 * (y1 - y0);
            let mut chart = b
                .build_cartesian_2d(0.0..x1.max(1e-9), (y0 - pad).min(0.0)..y1 + pad)
                .map_err(e)?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(self.y_label)
                .draw()
                .map_err(e)?;
            for (i, (name, s)) in self.series.iter().enumerate() {
                let c = colour(i);
                chart
                    .draw_series(LineSeries::new(s.iter().copied(), c.stroke_width(2)))
                    .map_err(e)?
                    .label(*name)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .border_style(BLACK)
                .background_style(WHITE.mix(0.85))
                .draw()
                .map_err(e)?;
        }
        Ok(())
    }
}

/// Draws the paper's line figures into `dir`: `fig1_cumulative_cost`
/// (∫J dt), `fig2_cumulative_effort` (∫‖u‖² dt) and `fig4_cost` (J(t), log
/// scale), each as PNG and SVG.
///
/// # Errors
/// [`ReportError`] naming the file that could not be drawn.
pub fn line_plots(dir: &Path, laws: &[(&str, &[TickRow])]) -> Result<Vec<PathBuf>, ReportError> {
    let pick = |f: fn(&TickRow) -> f64| -> Vec<(&str, Vec<(f64, f64)>)> {
        laws.iter()
            .map(|(n, rows)| (*n, rows.iter().map(|r| (r.t, f(r))).collect()))
            .collect()
    };
    let mut out = Vec::new();
    let figs = [
        (
            "fig1_cumulative_cost",
            "Cumulative cost ∫J dt (Fig. 1)",
            "∫J dt",
            pick(|r| r.cumulative_j),
            false,
        ),
        (
            "fig2_cumulative_effort",
            "Cumulative effort ∫‖u‖² dt (Fig. 2)",
            "∫‖u‖² dt (m²/s)",
            pick(|r| r.cumulative_effort),
            true,
        ),
        (
            "fig4_cost",
            "Cost J(t) (Fig. 4)",
            "J (m²)",
            pick(|r| r.j),
            true,
        ),
    ];
    for (file, title, y_label, series, log_y) in figs {
        let f = LineFigure {
            title,
            y_label,
            series,
            log_y,
        };
        out.extend(both(&dir.join(file), (900, 560), &f)?);
    }
    Ok(out)
}

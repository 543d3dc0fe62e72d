use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::{both, colour, Figure};
use crate::ReportError;

/// One point of the cost–effort plot.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    /// Its label.
    pub label: String,
    /// `∫ J dt`.
    pub integral_j: f64,
    /// `∫ ‖u‖² dt`.
    pub integral_effort: f64,
    /// Whether it belongs to the swept family (a line) or is another law.
    pub swept: bool,
}

struct CostEffort<'a> {
    title: &'a str,
    points: &'a [SweepPoint],
}

fn e<E: std::fmt::Debug>(err: E) -> String {
    format!("{err:?}")
}

impl Figure for CostEffort<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String> {
        root.fill(&WHITE).map_err(e)?;
        let ok = |v: f64| v.is_finite() && v > 0.0;
        let pts: Vec<&SweepPoint> = self
            .points
            .iter()
            .filter(|p| ok(p.integral_j) && ok(p.integral_effort))
            .collect();
        let bounds = |f: fn(&SweepPoint) -> f64| {
            let lo = pts.iter().map(|p| f(p)).fold(f64::INFINITY, f64::min);
            let hi = pts.iter().map(|p| f(p)).fold(f64::NEG_INFINITY, f64::max);
            if lo.is_finite() {
                (lo / 2.0, hi * 2.0)
            } else {
                (1e-3, 1.0)
            }
        };
        let (x0, x1) = bounds(|p| p.integral_effort);
        let (y0, y1) = bounds(|p| p.integral_j);
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(70)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc("∫‖u‖² dt (m²/s)")
            .y_desc("∫J dt (m² s)")
            .draw()
            .map_err(e)?;
        let line: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| p.swept)
            .map(|p| (p.integral_effort, p.integral_j))
            .collect();
        chart
            .draw_series(std::iter::once(PathElement::new(
                line,
                colour(0).stroke_width(2),
            )))
            .map_err(e)?;
        for (i, p) in pts.iter().enumerate() {
            let c = if p.swept { colour(0) } else { colour(i + 1) };
            let at = (p.integral_effort, p.integral_j);
            chart
                .draw_series(std::iter::once(Circle::new(at, 5, c.filled())))
                .map_err(e)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    p.label.clone(),
                    at,
                    ("sans-serif", 13).into_font().color(&BLACK),
                )))
                .map_err(e)?;
        }
        Ok(())
    }
}

/// Draws the cost–effort trade-off (log–log) into `base.png`/`.svg`.
///
/// # Errors
/// [`ReportError`] naming the file that could not be drawn.
pub fn cost_effort_plot(
    base: &Path,
    title: &str,
    points: &[SweepPoint],
) -> Result<Vec<PathBuf>, ReportError> {
    both(base, (900, 620), &CostEffort { title, points })
}

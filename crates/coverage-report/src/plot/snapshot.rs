use std::path::{Path, PathBuf};

use plotters::prelude::*;

use coverage_density::Density;
use coverage_geometry::Vec2;
use coverage_runlog::Snapshot;
use coverage_scenario::Scenario;

use super::{both, colour, Figure};
use crate::ReportError;

/// Heat-map resolution (cells along x; y follows the aspect ratio).
const HEAT_COLUMNS: usize = 96;

struct SnapshotFigure<'a> {
    x: [f64; 2],
    y: [f64; 2],
    density: &'a Density,
    snap: &'a Snapshot,
    /// The obstacles' polygons, drawn over the density (nothing in them is
    /// covered).
    obstacles: Vec<Vec<(f64, f64)>>,
    title: String,
}

fn e<E: std::fmt::Debug>(err: E) -> String {
    format!("{err:?}")
}

/// White → orange → dark red.
fn heat(v: f64) -> RGBColor {
    let v = v.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64, t: f64| (a + (b - a) * t) as u8;
    if v < 0.5 {
        let t = v / 0.5;
        RGBColor(255, lerp(255.0, 170.0, t), lerp(255.0, 60.0, t))
    } else {
        let t = (v - 0.5) / 0.5;
        RGBColor(
            lerp(255.0, 150.0, t),
            lerp(170.0, 20.0, t),
            lerp(60.0, 20.0, t),
        )
    }
}

impl Figure for SnapshotFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String> {
        root.fill(&WHITE).map_err(e)?;
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(self.x[0]..self.x[1], self.y[0]..self.y[1])
            .map_err(e)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .draw()
            .map_err(e)?;
        // Density heat map (log scale of phi relative to its maximum).
        let frame = self.density.at(self.snap.t);
        let nx = HEAT_COLUMNS;
        let ny = ((nx as f64) * (self.y[1] - self.y[0]) / (self.x[1] - self.x[0]))
            .round()
            .max(1.0) as usize;
        let (dx, dy) = (
            (self.x[1] - self.x[0]) / nx as f64,
            (self.y[1] - self.y[0]) / ny as f64,
        );
        let mut values = Vec::with_capacity(nx * ny);
        for b in 0..ny {
            for a in 0..nx {
                let q = Vec2::new(
                    self.x[0] + (a as f64 + 0.5) * dx,
                    self.y[0] + (b as f64 + 0.5) * dy,
                );
                values.push(frame.phi(q));
            }
        }
        let max = values.iter().copied().fold(f64::MIN_POSITIVE, f64::max);
        let min = values
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .max(f64::MIN_POSITIVE);
        let span = (max / min).ln().max(1e-12);
        chart
            .draw_series(
                (0..ny)
                    .flat_map(|b| (0..nx).map(move |a| (a, b)))
                    .map(|(a, b)| {
                        let v = (values[b * nx + a] / min).ln() / span;
                        let x0 = self.x[0] + a as f64 * dx;
                        let y0 = self.y[0] + b as f64 * dy;
                        Rectangle::new([(x0, y0), (x0 + dx, y0 + dy)], heat(v).filled())
                    }),
            )
            .map_err(e)?;
        for poly in &self.obstacles {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    poly.clone(),
                    RGBColor(70, 70, 70).filled(),
                )))
                .map_err(e)?;
        }
        for (i, r) in self.snap.robots.iter().enumerate() {
            let c = colour(i);
            let mut ring: Vec<(f64, f64)> = r.cell.iter().map(|v| (v[0], v[1])).collect();
            if let Some(first) = ring.first().copied() {
                ring.push(first);
            }
            chart
                .draw_series(std::iter::once(PathElement::new(
                    ring,
                    BLACK.stroke_width(1),
                )))
                .map_err(e)?;
            let trail: Vec<(f64, f64)> = r.trail.iter().map(|v| (v[0], v[1])).collect();
            chart
                .draw_series(std::iter::once(PathElement::new(trail, c.stroke_width(2))))
                .map_err(e)?;
            chart
                .draw_series(std::iter::once(Circle::new(
                    (r.centroid[0], r.centroid[1]),
                    7,
                    RGBColor(120, 120, 120).filled(),
                )))
                .map_err(e)?;
            let (x, y, th) = (r.pose[0], r.pose[1], r.pose[2]);
            let tip = (x + 0.09 * th.cos(), y + 0.09 * th.sin());
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(x, y), tip],
                    BLACK.stroke_width(3),
                )))
                .map_err(e)?;
            chart
                .draw_series(std::iter::once(Circle::new((x, y), 6, c.filled())))
                .map_err(e)?;
        }
        Ok(())
    }
}

/// Draws a Fig. 3-like snapshot (density heat map, clipped cells, robots
/// with heading, centroids as grey discs, trails) into `base.png`/`.svg`.
///
/// # Errors
/// [`ReportError`] naming the file that could not be drawn.
pub fn snapshot_plot(
    base: &Path,
    scenario: &Scenario,
    label: &str,
    snap: &Snapshot,
) -> Result<Vec<PathBuf>, ReportError> {
    let title = format!("{} · {label} · t = {:.1} s", scenario.name, snap.t);
    let f = SnapshotFigure {
        x: scenario.arena.x,
        y: scenario.arena.y,
        density: &scenario.density,
        snap,
        obstacles: scenario
            .arena
            .obstacles
            .iter()
            .map(|o| o.polygon.iter().map(|p| (p[0], p[1])).collect())
            .collect(),
        title,
    };
    let w = 900u32;
    let aspect =
        (scenario.arena.y[1] - scenario.arena.y[0]) / (scenario.arena.x[1] - scenario.arena.x[0]);
    let h = ((w as f64 - 55.0) * aspect + 80.0).round() as u32;
    both(base, (w, h), &f)
}

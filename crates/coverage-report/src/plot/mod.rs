//! The figures, drawn with plotters into both PNG and SVG.

mod lines;
mod snapshot;
mod sweep;

pub use lines::line_plots;
pub use snapshot::snapshot_plot;
pub use sweep::{cost_effort_plot, SweepPoint};

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;

use crate::ReportError;

/// The font labels are drawn with in PNGs (SVG text needs none).
fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font shipped by the crate; if
        // registration failed, PNGs would only lack their text.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

/// A figure that can be drawn on any backend.
pub(crate) trait Figure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String>;
}

/// Draws `figure` into `base.png` and `base.svg`.
pub(crate) fn both(
    base: &Path,
    size: (u32, u32),
    figure: &impl Figure,
) -> Result<Vec<PathBuf>, ReportError> {
    register_font();
    let png = base.with_extension("png");
    let svg = base.with_extension("svg");
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        figure.draw(&root).map_err(|message| ReportError::Plot {
            path: png.clone(),
            message,
        })?;
        root.present().map_err(|e| ReportError::Plot {
            path: png.clone(),
            message: e.to_string(),
        })?;
    }
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        figure.draw(&root).map_err(|message| ReportError::Plot {
            path: svg.clone(),
            message,
        })?;
        root.present().map_err(|e| ReportError::Plot {
            path: svg.clone(),
            message: e.to_string(),
        })?;
    }
    Ok(vec![png, svg])
}

/// A distinct colour per series.
pub(crate) fn colour(i: usize) -> RGBColor {
    const C: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
    ];
    C[i % C.len()]
}

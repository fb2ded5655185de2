//! The toolkit's one way to draw a line-chart panel: `oham` (simulation and fit figures),
//! `oham-identify` (rig-data figures) and the forced-response figures all draw their panels
//! here, so a figure's look (fonts, margins, mesh, legend) is decided in one place.
//!
//! ```
//! use oham_plot::{Curve, line_panel};
//! use plotters::prelude::*;
//! let mut svg = String::new();
//! {
//!     let root = SVGBackend::with_string(&mut svg, (400, 300)).into_drawing_area();
//!     root.fill(&WHITE).unwrap();
//!     let t = [0.0, 1.0, 2.0];
//!     let x = [1.0, f64::NAN, -1.0];
//!     line_panel(&root, "x(t)", ("t", "x"), &[Curve::new(&t, &x)])?;
//!     root.present().unwrap();
//! }
//! assert!(svg.contains("x(t)"));
//! # Ok::<(), oham_plot::PlotError>(())
//! ```
//!
//! Drawing failures are [`PlotError`]s; callers wrap them in their own error with the file's
//! name. The crate never prints and never touches files (figures are drawn on the caller's
//! drawing area).

use plotters::coord::Shift;
use plotters::prelude::*;

/// A drawing step failed (the backend's message).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("drawing failed: {message}")]
pub struct PlotError {
    /// The backend's message.
    pub message: String,
}

impl PlotError {
    /// A drawing error from any backend error.
    pub fn from_display(e: &dyn std::fmt::Display) -> Self {
        Self {
            message: e.to_string(),
        }
    }
}

/// The plotted range of some values: their finite minimum and maximum, widened by 5 % of the
/// span (at least `1e-12·max(|hi|, 1)`, so a constant curve still has a range); `(−1, 1)` if no
/// value is finite (a NaN must not make the axis NaN).
pub fn range(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = 0.05 * (hi - lo).max(1e-12 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

/// One curve of a panel: points `(xs[i], ys[i])`, a colour, a stroke width, an optional
/// legend label (a legend is drawn when any curve of the panel has one), drawn as a line or
/// as markers (circles of radius `width + 2`).
#[derive(Debug, Clone)]
pub struct Curve<'a> {
    /// Abscissae.
    pub xs: &'a [f64],
    /// Ordinates (as many as `xs`; extra values of either are ignored).
    pub ys: &'a [f64],
    /// Stroke colour.
    pub color: RGBColor,
    /// Stroke width in pixels.
    pub width: u32,
    /// Legend label.
    pub label: Option<String>,
    /// Markers at the points instead of a line.
    pub markers: bool,
}

impl<'a> Curve<'a> {
    /// A black curve of width 2 without a label.
    pub fn new(xs: &'a [f64], ys: &'a [f64]) -> Self {
        Self {
            xs,
            ys,
            color: BLACK,
            width: 2,
            label: None,
            markers: false,
        }
    }

    /// The same curve in `color`, width `width`.
    #[must_use]
    pub fn styled(self, color: RGBColor, width: u32) -> Self {
        Self {
            color,
            width,
            ..self
        }
    }

    /// The same points drawn as markers.
    #[must_use]
    pub fn as_markers(self) -> Self {
        Self {
            markers: true,
            ..self
        }
    }

    /// The same curve with a legend label.
    #[must_use]
    pub fn labelled(self, label: impl Into<String>) -> Self {
        Self {
            label: Some(label.into()),
            ..self
        }
    }
}

/// Draws `curves` on `area` with a caption and axis descriptions `(x, y)`; the axes span all
/// curves' finite values ([`range`]).
///
/// # Errors
/// [`PlotError`] if a drawing step fails.
pub fn line_panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    caption: &str,
    (x_desc, y_desc): (&str, &str),
    curves: &[Curve<'_>],
) -> Result<(), PlotError> {
    let e = |x: &dyn std::fmt::Display| PlotError::from_display(x);
    let (x0, x1) = range(curves.iter().flat_map(|c| c.xs.iter().copied()));
    let (y0, y1) = range(curves.iter().flat_map(|c| c.ys.iter().copied()));
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 15))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(|x| e(&x))?;
    for c in curves {
        let color = c.color;
        let points = c.xs.iter().copied().zip(c.ys.iter().copied());
        let series = if c.markers {
            let r = c.width + 2;
            chart.draw_series(points.map(|p| Circle::new(p, r, color.filled())))
        } else {
            chart.draw_series(LineSeries::new(points, color.stroke_width(c.width)))
        }
        .map_err(|x| e(&x))?;
        if let Some(label) = &c.label {
            series
                .label(label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
        }
    }
    if curves.iter().any(|c| c.label.is_some()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|x| e(&x))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_ignores_non_finite_values_and_pads() {
        assert_eq!(range([f64::NAN, f64::INFINITY]), (-1.0, 1.0));
        let (lo, hi) = range([0.0, f64::NAN, 10.0]);
        assert_eq!((lo, hi), (-0.5, 10.5));
        let (lo, hi) = range([3.0, 3.0]);
        assert!(lo < 3.0 && hi > 3.0);
    }
}

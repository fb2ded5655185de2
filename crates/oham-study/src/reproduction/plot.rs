//! `fig5.svg`: the paper's Fig. 5 remade with plotters (SVG backend).
//!
//! Top panel: x(t) — reference solid, the published (41)–(43) dotted (as the paper draws its
//! approximation), our refined fit dashed, the paper's step boundaries as thin vertical lines.
//! Bottom panel: |x̄ − x_ref| on a log scale for the published formulas and our fits.

use crate::StudyError;
use plotters::prelude::*;
use std::path::Path;

/// A curve on the fine grid.
pub struct Curve<'a> {
    /// Legend label.
    pub label: String,
    /// Values on the fine grid.
    pub x: &'a [f64],
}

/// Everything the figure shows.
pub struct PlotData<'a> {
    /// Fine grid.
    pub t: &'a [f64],
    /// Reference solution on the grid.
    pub reference: &'a [f64],
    /// The printed formulas on the grid.
    pub published: &'a [f64],
    /// Our refined fit (dashed in the top panel), if available.
    pub refined: Option<Curve<'a>>,
    /// Further fits shown only in the error panel.
    pub others: Vec<Curve<'a>>,
    /// Step boundaries to mark.
    pub breakpoints: &'a [f64],
    /// A label per step (between the boundaries), e.g. "(41)".
    pub step_labels: Vec<String>,
}

/// Errors below this are drawn at it (log scale; the errors vanish at t = 0 by construction).
const ERR_FLOOR: f64 = 1e-12;

fn err_series(x: &[f64], r: &[f64], t: &[f64]) -> Vec<(f64, f64)> {
    t.iter()
        .zip(x.iter().zip(r))
        .map(|(&t, (a, b))| (t, (a - b).abs().max(ERR_FLOOR)))
        .collect()
}

/// Draw the figure into `path`.
pub fn draw(path: &Path, d: &PlotData<'_>) -> Result<(), StudyError> {
    let e = |e: &dyn std::fmt::Display| StudyError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let root = SVGBackend::new(path, (900, 860)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (top, bottom) = root.split_vertically(500);
    let t0 = d.t.first().copied().unwrap_or(0.0);
    let t1 = d.t.last().copied().unwrap_or(1.0);

    // ---- top panel: x(t)
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let curves: Vec<&[f64]> = [
        Some(d.reference),
        Some(d.published),
        d.refined.as_ref().map(|c| c.x),
    ]
    .into_iter()
    .flatten()
    .collect();
    for c in &curves {
        for &v in c.iter().filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    let pad = 0.06 * (hi - lo).max(1e-9);
    let mut chart = ChartBuilder::on(&top)
        .caption(
            "Fig. 5 remade: Bingham damper, c=0.1, μ=20, α=1, β=0.1, f0=0.1, A=5, v0=0.1",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(t0..t1, (lo - 5.0 * pad)..(hi + pad))
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("t (dimensionless)")
        .y_desc("x(t)")
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(|x| e(&x))?;
    let grey = RGBColor(150, 150, 150);
    for &b in d.breakpoints {
        chart
            .draw_series(LineSeries::new(
                [(b, lo - 5.0 * pad), (b, hi + pad)],
                grey.stroke_width(1),
            ))
            .map_err(|x| e(&x))?;
    }
    let mut edges = vec![t0];
    edges.extend_from_slice(d.breakpoints);
    edges.push(t1);
    for (w, label) in edges.windows(2).zip(&d.step_labels) {
        chart
            .draw_series(std::iter::once(Text::new(
                label.clone(),
                (0.5 * (w[0] + w[1]) - 0.02 * (t1 - t0), hi + 0.6 * pad),
                ("sans-serif", 15).into_font().color(&grey),
            )))
            .map_err(|x| e(&x))?;
    }
    let pts =
        |x: &[f64]| -> Vec<(f64, f64)> { d.t.iter().copied().zip(x.iter().copied()).collect() };
    chart
        .draw_series(LineSeries::new(pts(d.reference), BLACK.stroke_width(2)))
        .map_err(|x| e(&x))?
        .label("numerical reference (DOP853, tol 1e-12)")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 24, y)], BLACK.stroke_width(2)));
    let blue = RGBColor(20, 70, 200);
    chart
        .draw_series(DottedLineSeries::new(pts(d.published), 0, 6, move |c| {
            Circle::new(c, 2, blue.filled())
        }))
        .map_err(|x| e(&x))?
        .label("published (41)–(43), as printed")
        .legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + Circle::new((0, 0), 2, blue.filled())
                + Circle::new((6, 0), 2, blue.filled())
                + Circle::new((12, 0), 2, blue.filled())
                + Circle::new((18, 0), 2, blue.filled())
                + Circle::new((24, 0), 2, blue.filled())
        });
    let red = RGBColor(200, 30, 30);
    if let Some(r) = &d.refined {
        chart
            .draw_series(DashedLineSeries::new(pts(r.x), 8, 5, red.stroke_width(2)))
            .map_err(|x| e(&x))?
            .label(r.label.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 10, y)], red.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerMiddle)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(|x| e(&x))?;

    // ---- bottom panel: |error| on a log scale
    let mut emax: f64 = ERR_FLOOR * 10.0;
    let mut series = vec![(
        "published (41)–(43)".to_string(),
        err_series(d.published, d.reference, d.t),
    )];
    if let Some(r) = &d.refined {
        series.push((r.label.clone(), err_series(r.x, d.reference, d.t)));
    }
    for c in &d.others {
        series.push((c.label.clone(), err_series(c.x, d.reference, d.t)));
    }
    for (_, s) in &series {
        for &(_, v) in s {
            if v.is_finite() {
                emax = emax.max(v);
            }
        }
    }
    let emin = series
        .iter()
        .flat_map(|(_, s)| s.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold(emax, f64::min)
        .max(ERR_FLOOR)
        .max(emax * 1e-9);
    let lo_exp = emin.log10().floor();
    let hi_exp = emax.log10().ceil() + 3.0; // headroom for the legend
    let mut chart = ChartBuilder::on(&bottom)
        .caption("|x̄(t) − x_ref(t)|", ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(t0..t1, (10f64.powf(lo_exp)..10f64.powf(hi_exp)).log_scale())
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("t (dimensionless)")
        .y_desc("|error|")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(|x| e(&x))?;
    for &b in d.breakpoints {
        chart
            .draw_series(LineSeries::new(
                [(b, 10f64.powf(lo_exp)), (b, 10f64.powf(hi_exp))],
                grey.stroke_width(1),
            ))
            .map_err(|x| e(&x))?;
    }
    let palette = [
        blue,
        red,
        RGBColor(0, 140, 60),
        RGBColor(230, 140, 0),
        RGBColor(140, 60, 170),
        RGBColor(0, 150, 170),
        RGBColor(120, 80, 40),
    ];
    for (i, (label, s)) in series.into_iter().enumerate() {
        let col = palette[i % palette.len()];
        chart
            .draw_series(LineSeries::new(
                s,
                col.stroke_width(if i < 2 { 2 } else { 1 }),
            ))
            .map_err(|x| e(&x))?
            .label(label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], col.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

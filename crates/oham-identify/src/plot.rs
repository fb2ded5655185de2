//! SVG figures (plotters, SVG backend): per file the measured and model force against
//! displacement, velocity and time, and the residual; a summary of NRMSE per law and file;
//! the field dependence with error bars. Figures are returned as SVG text; the caller writes
//! them.

use crate::data::Measurement;
use crate::error::IdentifyError;
use crate::field::FieldFit;
use crate::fit::LawFit;
use crate::report::FileReport;
use oham_model::field_dependent;
use oham_plot::{Curve, line_panel, range};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// The error of a drawing step of figure `name`.
fn plot_error(name: &Path) -> impl Fn(&dyn std::fmt::Display) -> IdentifyError + '_ {
    move |x| IdentifyError::Plot {
        path: name.to_path_buf(),
        message: x.to_string(),
    }
}

/// A curve's data: `(xs, ys, colour, legend label)`.
type Series = (Vec<f64>, Vec<f64>, RGBColor, Option<String>);

/// One panel of [`Series`], drawn by the toolkit's one panel
/// ([`oham_plot::line_panel`]), thin lines.
fn panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    caption: &str,
    descs: (&str, &str),
    data: &[Series],
    name: &Path,
) -> Result<(), IdentifyError> {
    let curves: Vec<Curve<'_>> = data
        .iter()
        .map(|(xs, ys, c, l)| {
            let curve = Curve::new(xs, ys).styled(*c, 1);
            match l {
                Some(l) => curve.labelled(l.clone()),
                None => curve,
            }
        })
        .collect();
    line_panel(area, caption, descs, &curves).map_err(|x| plot_error(name)(&x.message))
}

/// The four panels of one file with the law `fit` (typically the best by BIC), over the
/// scored window, in the data's units.
///
/// # Errors
/// [`IdentifyError::Plot`] if drawing fails.
pub fn file_figure(m: &Measurement, fit: &LawFit, name: &Path) -> Result<String, IdentifyError> {
    let mut svg = String::new();
    {
        let e = plot_error(name);
        let root = SVGBackend::with_string(&mut svg, (1100, 800)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let title = format!(
            "{} — {} (NRMSE {:.4})",
            m.path
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            fit.spec.label(),
            fit.scores.nrmse
        );
        let root = root.titled(&title, ("sans-serif", 18)).map_err(|x| e(&x))?;
        let areas = root.split_evenly((2, 2));
        let r = m.scored_from..m.t.len();
        let u = &m.units;
        let sc = |v: &[f64], k: f64| -> Vec<f64> { v[r.clone()].iter().map(|a| a / k).collect() };
        let (t, x, v, f, g) = (
            sc(&m.t, u.t.si),
            sc(&m.x, u.x.si),
            sc(&m.v, u.v.si),
            sc(&m.f, u.f.si),
            sc(&fit.model, u.f.si),
        );
        let res: Vec<f64> = f.iter().zip(&g).map(|(a, b)| a - b).collect();
        let fl = format!("F [{}]", u.f.name);
        let grey = RGBColor(150, 150, 150);
        let red = RGBColor(200, 30, 30);
        let two = |xs: &[f64]| {
            vec![
                (xs.to_vec(), f.clone(), grey, Some("measured".to_string())),
                (xs.to_vec(), g.clone(), red, Some(fit.spec.label())),
            ]
        };
        for (area, caption, xd, data) in [
            (
                &areas[0],
                "force against displacement",
                format!("x [{}]", u.x.name),
                two(&x),
            ),
            (
                &areas[1],
                "force against velocity",
                format!("v [{}]", u.v.name),
                two(&v),
            ),
            (
                &areas[2],
                "force against time",
                format!("t [{}]", u.t.name),
                two(&t),
            ),
            (
                &areas[3],
                "residual (measured − model)",
                format!("t [{}]", u.t.name),
                vec![(t.clone(), res.clone(), BLACK, None)],
            ),
        ] {
            panel(area, caption, (&xd, &fl), &data, name)?;
        }
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// NRMSE per law (one line each) across files (x axis: file index, in report order).
///
/// # Errors
/// [`IdentifyError::Plot`] if drawing fails.
pub fn summary_figure(files: &[FileReport], name: &Path) -> Result<String, IdentifyError> {
    let mut svg = String::new();
    {
        let e = plot_error(name);
        let root = SVGBackend::with_string(&mut svg, (900, 550)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let mut laws: Vec<String> = Vec::new();
        for f in files {
            for fit in &f.fits {
                if !laws.contains(&fit.law) {
                    laws.push(fit.law.clone());
                }
            }
        }
        let ymax = files
            .iter()
            .flat_map(|f| f.fits.iter().map(|x| x.scores.nrmse))
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max)
            .max(1e-6);
        let n = files.len().max(1);
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "NRMSE per law and file (lower is better)",
                ("sans-serif", 17),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), 0.0f64..ymax * 1.1)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc("file (report order)")
            .y_desc("NRMSE")
            .x_labels(n.min(20))
            .x_label_formatter(&|v| format!("{}", v.round() as i64))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|x| e(&x))?;
        for (li, law) in laws.iter().enumerate() {
            let color = PALETTE[li % PALETTE.len()];
            let pts: Vec<(f64, f64)> = files
                .iter()
                .enumerate()
                .filter_map(|(i, f)| {
                    f.fits
                        .iter()
                        .find(|x| &x.law == law)
                        .map(|x| (i as f64, x.scores.nrmse))
                })
                .collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                .map_err(|x| e(&x))?
                .label(law.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                .map_err(|x| e(&x))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|x| e(&x))?;
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}

/// Each file's value with its error bar (±1 standard error) and the fitted eq. (4).
///
/// # Errors
/// [`IdentifyError::Plot`] if drawing fails.
pub fn field_figure(f: &FieldFit, name: &Path) -> Result<String, IdentifyError> {
    let mut svg = String::new();
    {
        let e = plot_error(name);
        let root = SVGBackend::with_string(&mut svg, (800, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let bmax = f
            .points
            .iter()
            .map(|p| p.b)
            .fold(0.0f64, f64::max)
            .max(1e-9)
            * 1.1;
        let (y0, y1) = range(
            f.points
                .iter()
                .flat_map(|p| [p.value - p.std_error, p.value + p.std_error])
                .chain([f.zero, f.saturated]),
        );
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "{} of {}: eq. (4) against {}",
                    f.parameter, f.law, f.variable
                ),
                ("sans-serif", 17),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0f64..bmax, y0..y1)
            .map_err(|x| e(&x))?;
        chart
            .configure_mesh()
            .x_desc(if f.variable == "current" {
                "current I [A]"
            } else {
                "field B"
            })
            .y_desc(format!("{} [{}]", f.parameter, f.unit))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|x| e(&x))?;
        let curve: Vec<(f64, f64)> = (0..=200)
            .map(|i| {
                let b = bmax * i as f64 / 200.0;
                (b, field_dependent(b, f.rate, f.zero, f.saturated))
            })
            .collect();
        chart
            .draw_series(LineSeries::new(
                curve,
                RGBColor(200, 30, 30).stroke_width(2),
            ))
            .map_err(|x| e(&x))?;
        for p in &f.points {
            chart
                .draw_series(LineSeries::new(
                    [(p.b, p.value - p.std_error), (p.b, p.value + p.std_error)],
                    BLACK.stroke_width(1),
                ))
                .map_err(|x| e(&x))?;
            chart
                .draw_series([Circle::new((p.b, p.value), 4, BLACK.filled())])
                .map_err(|x| e(&x))?;
        }
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}

/// A free-decay record ([`crate::decay`]): the measured and the fitted displacement against
/// time, and the residual, in the data's units.
///
/// # Errors
/// [`IdentifyError::Plot`] if drawing fails.
pub fn decay_figure(
    rec: &crate::decay::DecayRecord,
    fit: &crate::decay::DecayFit,
    name: &Path,
) -> Result<String, IdentifyError> {
    let mut svg = String::new();
    {
        let e = plot_error(name);
        let root = SVGBackend::with_string(&mut svg, (1100, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(|x| e(&x))?;
        let title = format!(
            "{} — {} (NRMSE {:.4})",
            rec.path
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
            crate::decay::LAW,
            fit.scores.nrmse
        );
        let root = root.titled(&title, ("sans-serif", 18)).map_err(|x| e(&x))?;
        let areas = root.split_evenly((2, 1));
        let u = &rec.units;
        let t: Vec<f64> = rec.t.iter().map(|v| v / u.t.si).collect();
        let x: Vec<f64> = rec.x.iter().map(|v| v / u.x.si).collect();
        let g: Vec<f64> = fit.model.iter().map(|v| v / u.x.si).collect();
        let res: Vec<f64> = x.iter().zip(&g).map(|(a, b)| a - b).collect();
        let (td, xd) = (format!("t [{}]", u.t.name), format!("x [{}]", u.x.name));
        let grey = RGBColor(150, 150, 150);
        let red = RGBColor(200, 30, 30);
        panel(
            &areas[0],
            "displacement against time",
            (&td, &xd),
            &[
                (t.clone(), x, grey, Some("measured".into())),
                (
                    t.clone(),
                    g,
                    red,
                    Some("eq. (29), reference solution".into()),
                ),
            ],
            name,
        )?;
        panel(
            &areas[1],
            "residual",
            (&td, &xd),
            &[(t, res, grey, Some("measured − model".into()))],
            name,
        )?;
        root.present().map_err(|x| e(&x))?;
    }
    Ok(svg)
}

//! SVG figures of the commands' results (plotters, SVG backend only: no system fonts needed).
//!
//! [`simulation`]: x(t), the phase portrait (x, x') and the damper force
//! `2c·y + c0·x' + φ(|x'|)·sgn(x')` of the law (`2c·y + β·sgn(x')` for the paper's) against x'
//! and against x (the holding force `−g(x)` while stuck, where friction balances the load) — the force–velocity and force–displacement loops
//! of MR damper papers. [`fit`]: x(t) of the approximation over the reference (piece ends as
//! thin lines, stuck pieces shaded), and `|x̄ − x_ref|` on a log scale.

use crate::error::Error;
use crate::run::{FitReport, Simulation};
use oham_model::DamperLaw;
use oham_model::Params;
use oham_plot::{Curve, line_panel, range};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

fn err(path: &Path) -> impl Fn(&dyn std::fmt::Display) -> Error + '_ {
    move |e| Error::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// One black curve on a panel, drawn by the toolkit's one panel ([`oham_plot::line_panel`]).
fn panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    caption: &str,
    xs: &[f64],
    ys: &[f64],
    descs: (&str, &str),
    path: &Path,
) -> Result<(), Error> {
    line_panel(area, caption, descs, &[Curve::new(xs, ys)]).map_err(|x| err(path)(&x.message))
}

/// The damper force at a sample, per the law: `2c·y + c0·v + φ(|v|)·sgn(v)` (`2c·y + β·sgn(v)`
/// for the paper's law); at rest, the force friction must hold, clamped to the yield force
/// `[−φ(0), φ(0)]` (Filippov: the holding force `−g(x)` less the memory part).
pub fn damper_force(p: &Params, x: f64, v: f64, y: f64) -> f64 {
    let memory = 2.0 * p.c() * y;
    if v != 0.0 {
        memory + p.dissipative_force(v, v.signum())
    } else {
        let friction = -(p.restoring(x) + memory);
        let level = p.yield_force();
        memory + friction.clamp(-level, level)
    }
}

/// Four panels of a reference run: x(t), phase portrait, force–velocity, force–displacement.
///
/// # Errors
/// [`Error::Write`] if the file cannot be written.
pub fn simulation(path: &Path, sim: &Simulation, p: &Params, title: &str) -> Result<(), Error> {
    let e = err(path);
    let root = SVGBackend::new(path, (1100, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let root = root.titled(title, ("sans-serif", 18)).map_err(|x| e(&x))?;
    let areas = root.split_evenly((2, 2));
    let label = if p.is_paper_law() {
        "2c·y + β·sgn(x')"
    } else if p.consistency() != 0.0 {
        "2c·y + c0·x' + (β + k|x'|^(1/m))·sgn(x')"
    } else {
        "2c·y + c0·x' + β·sgn(x')"
    };
    let force: Vec<f64> = (0..sim.t.len())
        .map(|i| damper_force(p, sim.x[i], sim.v[i], sim.y[i]))
        .collect();
    panel(&areas[0], "displacement", &sim.t, &sim.x, ("t", "x"), path)?;
    panel(
        &areas[1],
        "phase portrait",
        &sim.x,
        &sim.v,
        ("x", "x'"),
        path,
    )?;
    panel(
        &areas[2],
        "damper force against velocity",
        &sim.v,
        &force,
        ("x'", label),
        path,
    )?;
    panel(
        &areas[3],
        "damper force against displacement",
        &sim.x,
        &force,
        ("x", label),
        path,
    )?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

/// x(t) of the approximation over the reference, with piece boundaries; `|x̄ − x_ref|` below.
///
/// # Errors
/// [`Error::Write`] if the file cannot be written.
pub fn fit(path: &Path, rep: &FitReport, title: &str) -> Result<(), Error> {
    let e = err(path);
    let root = SVGBackend::new(path, (1000, 760)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let (top, bottom) = root.split_vertically(440);
    let t1 = rep.t_reached.max(f64::MIN_POSITIVE);
    let (y0, y1) = range(rep.x.iter().chain(&rep.reference_x).copied());
    let mut chart = ChartBuilder::on(&top)
        .caption(title, ("sans-serif", 17))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..t1, y0..y1)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("t")
        .y_desc("x")
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(|x| e(&x))?;
    let grey = RGBColor(170, 170, 170);
    let stuck = RGBColor(120, 170, 230).mix(0.25);
    chart
        .draw_series(
            rep.segments
                .iter()
                .filter(|s| s.kind == "stuck")
                .map(|s| Rectangle::new([(s.interval.0, y0), (s.interval.1, y1)], stuck.filled())),
        )
        .map_err(|x| e(&x))?
        .label("stuck (exact: x = x_s)")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 24, y + 5)], stuck.filled()));
    for s in &rep.segments {
        chart
            .draw_series(LineSeries::new(
                [(s.interval.1, y0), (s.interval.1, y1)],
                grey.stroke_width(1),
            ))
            .map_err(|x| e(&x))?;
    }
    let pts = |v: &[f64]| -> Vec<(f64, f64)> {
        rep.grid.iter().copied().zip(v.iter().copied()).collect()
    };
    chart
        .draw_series(LineSeries::new(
            pts(&rep.reference_x),
            BLACK.stroke_width(2),
        ))
        .map_err(|x| e(&x))?
        .label("reference (DOP853)")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 24, y)], BLACK.stroke_width(2)));
    let red = RGBColor(200, 30, 30);
    chart
        .draw_series(DashedLineSeries::new(
            pts(&rep.x),
            8,
            5,
            red.stroke_width(2),
        ))
        .map_err(|x| e(&x))?
        .label("OHAM")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], red.stroke_width(2)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()
        .map_err(|x| e(&x))?;
    let floor = 1e-14;
    let errs: Vec<(f64, f64)> = rep
        .grid
        .iter()
        .zip(rep.x.iter().zip(&rep.reference_x))
        .map(|(&t, (a, b))| (t, (a - b).abs().max(floor)))
        .collect();
    let emax = errs.iter().map(|p| p.1).fold(floor * 10.0, f64::max);
    let emin = errs
        .iter()
        .map(|p| p.1)
        .fold(emax, f64::min)
        .max(emax * 1e-10);
    let mut chart = ChartBuilder::on(&bottom)
        .caption("|x̄ − x_ref|", ("sans-serif", 16))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d(
            0.0..t1,
            (10f64.powf(emin.log10().floor())..10f64.powf(emax.log10().ceil())).log_scale(),
        )
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("t")
        .y_desc("|error|")
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(|x| e(&x))?;
    chart
        .draw_series(LineSeries::new(errs, red.stroke_width(1)))
        .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

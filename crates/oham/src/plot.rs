//! SVG figures of the commands' results (plotters, SVG backend only: no system fonts needed).
//!
//! [`simulation`]: x(t), the phase portrait (x, x') and the damper force
//! `2c·y + c0·x' + φ(|x'|)·sgn(x')` of the law (`2c·y + β·sgn(x')` for the paper's) against x'
//! and against x (while stuck, the load friction balances, `F(t) − g(x)`:
//! [`oham_model::system::resisting_force`]) — the force–velocity and force–displacement loops
//! of MR damper papers. [`fit`]: x(t) of the approximation over the reference (piece ends as
//! thin lines, stuck pieces shaded), and `|x̄ − x_ref|` on a log scale. [`response`]: the
//! frequency response (amplitude, phase, stuck fraction, peak force against Ω; stable and
//! unstable parts, turning points); [`loops`]: steady force–displacement and force–velocity
//! loops at chosen frequencies.

use crate::error::Error;
use crate::response::{ResponsePoint, SteadyLoop};
use crate::run::{FitReport, Simulation};
use oham_model::{Forcing, Params, State, system};
use oham_plot::{Curve, line_panel, range};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// A panel of the response figure: title, axis label and the quantity of a point.
type Quantity = (&'static str, &'static str, fn(&ResponsePoint) -> f64);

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

/// Four panels of a reference run under `forcing` ([`Forcing::default`]: none): x(t), phase
/// portrait, force–velocity, force–displacement.
///
/// # Errors
/// [`Error::Write`] if the file cannot be written.
pub fn simulation(
    path: &Path,
    sim: &Simulation,
    p: &Params,
    forcing: &Forcing,
    title: &str,
) -> Result<(), Error> {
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
        .map(|i| {
            let s = State::new(sim.x[i], sim.v[i], sim.y[i]);
            system::resisting_force(p, forcing, sim.t[i], &s)
        })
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

/// Runs of consecutive points with the same stability, each sharing its first point with the
/// run before so that the curve is unbroken: `(stable, first index, last index)`.
fn stability_runs(points: &[ResponsePoint]) -> Vec<(bool, usize, usize)> {
    let mut runs: Vec<(bool, usize, usize)> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        match runs.last_mut() {
            Some(r) if r.0 == p.stable => r.2 = i,
            Some(r) => {
                let start = r.2;
                runs.push((p.stable, start, i));
            }
            None => runs.push((p.stable, i, i)),
        }
    }
    runs
}

/// The response curve: amplitude, phase, stuck fraction and peak damper force against Ω in
/// arclength order, stable parts blue, unstable parts red, turning points marked.
///
/// # Errors
/// [`Error::Write`] if the file cannot be written.
pub fn response(path: &Path, points: &[ResponsePoint], title: &str) -> Result<(), Error> {
    let e = err(path);
    let root = SVGBackend::new(path, (1100, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let root = root.titled(title, ("sans-serif", 18)).map_err(|x| e(&x))?;
    let areas = root.split_evenly((2, 2));
    let omega: Vec<f64> = points.iter().map(|p| p.omega).collect();
    let runs = stability_runs(points);
    let (blue, red) = (RGBColor(31, 119, 180), RGBColor(214, 39, 40));
    let turning: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].turning_point)
        .collect();
    let quantities: [Quantity; 4] = [
        ("amplitude", "amplitude", |p| p.amplitude),
        ("phase behind the forcing", "phase [rad]", |p| p.phase),
        ("fraction of the period stuck", "stuck fraction", |p| {
            p.stuck_fraction
        }),
        ("peak damper force", "peak force", |p| p.peak_force),
    ];
    for (area, (caption, y_desc, f)) in areas.iter().zip(quantities) {
        let ys: Vec<f64> = points.iter().map(f).collect();
        let (tx, ty): (Vec<f64>, Vec<f64>) = turning.iter().map(|&i| (omega[i], ys[i])).unzip();
        let mut curves = Vec::new();
        let (mut said_stable, mut said_unstable) = (false, false);
        for &(stable, a, b) in &runs {
            let c = Curve::new(&omega[a..=b], &ys[a..=b]);
            let c = if stable {
                c.styled(blue, 2)
            } else {
                c.styled(red, 1)
            };
            let said = if stable {
                &mut said_stable
            } else {
                &mut said_unstable
            };
            curves.push(if *said {
                c
            } else {
                *said = true;
                c.labelled(if stable { "stable" } else { "unstable" })
            });
        }
        if !tx.is_empty() {
            curves.push(
                Curve::new(&tx, &ty)
                    .styled(BLACK, 1)
                    .as_markers()
                    .labelled("turning point"),
            );
        }
        line_panel(area, caption, ("Ω", y_desc), &curves).map_err(|x| e(&x.message))?;
    }
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

/// Steady force–displacement and force–velocity loops, one colour per frequency.
///
/// # Errors
/// [`Error::Write`] if the file cannot be written.
pub fn loops(path: &Path, loops: &[SteadyLoop], title: &str) -> Result<(), Error> {
    let e = err(path);
    let root = SVGBackend::new(path, (1100, 460)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let root = root.titled(title, ("sans-serif", 18)).map_err(|x| e(&x))?;
    let areas = root.split_evenly((1, 2));
    let palette = [
        RGBColor(31, 119, 180),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
        RGBColor(23, 190, 207),
    ];
    let label = |l: &SteadyLoop| match &l.note {
        None if l.stable => format!("Ω = {}", l.omega),
        None => format!("Ω = {} (unstable)", l.omega),
        Some(n) => format!("Ω = {} ({n})", l.omega),
    };
    for (area, (caption, x_desc, xs)) in areas.iter().zip([
        (
            "damper force against displacement",
            "x",
            loops.iter().map(|l| l.x.as_slice()).collect::<Vec<_>>(),
        ),
        (
            "damper force against velocity",
            "x'",
            loops.iter().map(|l| l.v.as_slice()).collect::<Vec<_>>(),
        ),
    ]) {
        let curves: Vec<Curve<'_>> = loops
            .iter()
            .zip(xs)
            .enumerate()
            .map(|(i, (l, xs))| {
                Curve::new(xs, &l.force)
                    .styled(palette[i % palette.len()], 2)
                    .labelled(label(l))
            })
            .collect();
        line_panel(area, caption, (x_desc, "damper force"), &curves).map_err(|x| e(&x.message))?;
    }
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(stable: bool) -> ResponsePoint {
        ResponsePoint {
            omega: 1.0,
            amplitude: 1.0,
            phase: 0.0,
            stuck_fraction: 0.0,
            peak_force: 0.0,
            periodic: true,
            stable,
            multipliers: Vec::new(),
            monodromy: None,
            monodromy_note: None,
            oham_error: None,
            oham_error_estimate: None,
            oham_periodicity: None,
            branch: 0,
            turning_point: false,
            note: None,
        }
    }

    /// Runs cover every point, change exactly where the stability does, and join.
    #[test]
    fn stability_runs_join_and_cover() {
        let pts: Vec<ResponsePoint> = [true, true, false, false, false, true]
            .into_iter()
            .map(pt)
            .collect();
        assert_eq!(
            stability_runs(&pts),
            vec![(true, 0, 1), (false, 1, 4), (true, 4, 5)]
        );
        assert!(stability_runs(&[]).is_empty());
        assert_eq!(stability_runs(&pts[..1]), vec![(true, 0, 0)]);
    }
}

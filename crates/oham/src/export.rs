//! `oham export`: a fit report's approximation as closed forms, one per piece, in the layout
//! of eq. (41) — text, LaTeX, a Python/NumPy function, or one Wolfram Language `Piecewise[…]`
//! (where OHAM authors check their formulas).
//!
//! Each ansatz piece is rebuilt from the report (`model.mu`, the piece's `start` and `params`)
//! and printed in absolute time: a piece on `[t_a, t_b]` is a function of `t − t_a`, written
//! `(t - t_a)`. A stuck piece is the constant `x_s`. Frequencies are printed as numbers (each
//! piece has its own `ω`). A periodic fit (a report with `period`: a conservative law, one
//! period fitted) is printed on `[0, T]` and evaluated at `t mod T`: the text and LaTeX say
//! so, the Python and Mathematica functions reduce `t` themselves.

use crate::error::Error;
use oham_ansatz::print::{Format, expression};
use oham_ansatz::{Eq40, InitialState};
use serde::Deserialize;
use std::fmt::Write as _;

/// The export languages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Language {
    /// Plain text, one `x(t) = …` per piece with its interval.
    Text,
    /// LaTeX, a `cases` environment.
    Latex,
    /// A Python function `x(t)` on NumPy arrays (`np.piecewise`).
    Python,
    /// One Wolfram Language definition `x[t_] := Piecewise[{…}]`.
    Mathematica,
}

#[derive(Deserialize)]
struct Report {
    model: Model,
    settings: Settings,
    segments: Vec<Segment>,
    #[serde(default)]
    period: Option<Period>,
}

#[derive(Deserialize)]
struct Period {
    period: f64,
    source: String,
}

#[derive(Deserialize)]
struct Model {
    mu: f64,
}

#[derive(Deserialize)]
struct Settings {
    ansatz: String,
    grid: Option<crate::run::GridOut>,
    shapes: Option<Vec<crate::run::ShapeOut>>,
    /// A harmonically forced fit's `{cos, sin}(kΩs)`, after the family's shapes.
    #[serde(default)]
    forcing_shapes: Option<Vec<crate::run::ShapeOut>>,
}

#[derive(Deserialize)]
struct Segment {
    interval: (f64, f64),
    kind: String,
    params: Vec<(String, f64)>,
    start: [f64; 2],
}

/// One piece: its interval and its expression in `format`.
fn pieces(
    report: &Report,
    format: Format,
    digits: usize,
) -> Result<Vec<(f64, f64, String)>, Error> {
    enum Family {
        Eq40(Eq40),
        Grid(oham_ansatz::BuiltAnsatz),
    }
    let settings = &report.settings;
    let add_shapes = |mut b: oham_ansatz::AnsatzBuilder,
                      list: &[crate::run::ShapeOut],
                      field: &str|
     -> Result<oham_ansatz::AnsatzBuilder, Error> {
        for (k, s) in list.iter().enumerate() {
            let Some(shape) = s.to_shape() else {
                return Err(Error::invalid(
                    format!("settings.{field}[{k}].trig"),
                    format!("{:?}", s.trig),
                    "must be \"cos\" or \"sin\"",
                ));
            };
            b = b.shape(shape);
        }
        Ok(b)
    };
    let forced = settings.forcing_shapes.as_deref().unwrap_or(&[]);
    let family = match (settings.ansatz.as_str(), &settings.grid, &settings.shapes) {
        ("eq40", _, _) => Family::Eq40(Eq40::new(report.model.mu)?),
        ("grid", Some(g), _) => {
            let b = oham_ansatz::AnsatzBuilder::new(report.model.mu).grid(
                g.degree,
                &g.rates,
                &g.harmonics,
            );
            Family::Grid(add_shapes(b, forced, "forcing_shapes")?.build()?)
        }
        ("law", _, Some(list)) => {
            let b = add_shapes(
                oham_ansatz::AnsatzBuilder::new(report.model.mu),
                list,
                "shapes",
            )?;
            Family::Grid(add_shapes(b, forced, "forcing_shapes")?.build()?)
        }
        (other, _, _) => {
            return Err(Error::invalid(
                "settings.ansatz",
                format!("{other:?}"),
                "must be \"eq40\", \"grid\" with settings.grid or \"law\" with settings.shapes",
            ));
        }
    };
    let mut out = Vec::with_capacity(report.segments.len());
    for (k, s) in report.segments.iter().enumerate() {
        let (a, b) = s.interval;
        if !(a.is_finite() && b.is_finite() && b > a) {
            return Err(Error::invalid(
                format!("segments[{k}].interval"),
                format!("[{a}, {b}]"),
                "must be finite with t_b > t_a",
            ));
        }
        let values: Vec<f64> = s.params.iter().map(|p| p.1).collect();
        let expr = match s.kind.as_str() {
            "stuck" => {
                let x = values.first().copied().ok_or_else(|| {
                    Error::invalid(
                        format!("segments[{k}].params"),
                        "[]",
                        "a stuck piece needs x_s",
                    )
                })?;
                format!("{x:.digits$}")
            }
            "ansatz" => {
                let start = InitialState {
                    x0: s.start[0],
                    v0: s.start[1],
                };
                let sum = match &family {
                    Family::Eq40(a) => a.closed_form(&start, &values)?,
                    Family::Grid(a) => a.closed_form(&start, &values)?,
                };
                let var = if a == 0.0 {
                    "t".to_string()
                } else if a > 0.0 {
                    format!("(t - {a:?})")
                } else {
                    format!("(t + {:?})", -a)
                };
                expression(&sum, None, format, digits, &var)
            }
            other => {
                return Err(Error::invalid(
                    format!("segments[{k}].kind"),
                    format!("{other:?}"),
                    "must be \"ansatz\" or \"stuck\"",
                ));
            }
        };
        out.push((a, b, expr));
    }
    if out.is_empty() {
        return Err(Error::invalid("segments", "[]", "the report has no piece"));
    }
    Ok(out)
}

/// The closed forms of a fit report (the JSON of `oham fit`) in `language`, `digits` decimals.
///
/// # Errors
/// [`Error::Parse`] if `json` is not a fit report; [`Error::Invalid`] for a report of another
/// ansatz, or a malformed piece; ansatz errors for parameters the ansatz rejects.
pub fn export(
    json: &str,
    origin: &str,
    language: Language,
    digits: usize,
) -> Result<String, Error> {
    let report: Report = serde_json::from_str(json).map_err(|e| Error::Parse {
        path: origin.to_string(),
        message: e.to_string(),
    })?;
    let format = match language {
        Language::Text => Format::Text,
        Language::Latex => Format::Latex,
        Language::Python => Format::Numpy,
        Language::Mathematica => Format::Mathematica,
    };
    let ps = pieces(&report, format, digits)?;
    let n = ps.len();
    let mut s = String::new();
    let period = match &report.period {
        Some(p) if p.period.is_finite() && p.period > 0.0 => Some(p),
        Some(p) => {
            return Err(Error::invalid(
                "period.period",
                p.period,
                "must be finite and > 0",
            ));
        }
        None => None,
    };
    let (first, last) = (ps[0].0, ps[n - 1].1);
    match language {
        Language::Text => {
            if let Some(p) = period {
                let _ = writeln!(
                    s,
                    "periodic with period T = {:?} ({}): x(t) = x(t0 + ((t - t0) mod T)), t0 = {first:?}\n",
                    p.period, p.source
                );
            }
            for (k, (a, b, e)) in ps.iter().enumerate() {
                let _ = writeln!(s, "piece {} on [{a}, {b}]:\nx(t) = {e}\n", k + 1);
            }
        }
        Language::Latex => {
            if let Some(p) = period {
                let _ = writeln!(
                    s,
                    "% periodic with period T = {:?} ({}): \\bar{{x}}(t) = \\bar{{x}}(t_0 + ((t - t_0) \\bmod T)), t_0 = {first:?}",
                    p.period, p.source
                );
            }
            let _ = writeln!(s, "\\bar{{x}}(t) = \\begin{{cases}}");
            for (k, (a, b, e)) in ps.iter().enumerate() {
                let close = if k + 1 == n { "\\le" } else { "<" };
                let sep = if k + 1 == n { "" } else { " \\\\" };
                let _ = writeln!(s, "  {e}, & {a} \\le t {close} {b}{sep}");
            }
            let _ = writeln!(s, "\\end{{cases}}");
        }
        Language::Python => {
            let _ = writeln!(s, "import numpy as np\n\n\ndef x(t):");
            match period {
                Some(p) => {
                    let _ = writeln!(
                        s,
                        "    \"\"\"The OHAM approximation, piece by piece on one period [{first}, {last}], periodic with T = {:?} ({}) for t >= {first} (before: nan).\"\"\"",
                        p.period, p.source
                    );
                    let _ = writeln!(
                        s,
                        "    t = np.asarray(t, dtype=float)\n    t = np.where(t >= {first:?}, {first:?} + np.mod(t - {first:?}, {:?}), t)",
                        p.period
                    );
                }
                None => {
                    let _ = writeln!(
                        s,
                        "    \"\"\"The OHAM approximation, piece by piece (outside [{first}, {last}]: nan).\"\"\""
                    );
                    let _ = writeln!(s, "    t = np.asarray(t, dtype=float)");
                }
            }
            let _ = writeln!(s, "    conditions = [");
            for (k, (a, b, _)) in ps.iter().enumerate() {
                let close = if k + 1 == n { "<=" } else { "<" };
                let _ = writeln!(s, "        (t >= {a:?}) & (t {close} {b:?}),");
            }
            let _ = writeln!(s, "    ]\n    pieces = [");
            for (_, _, e) in &ps {
                let _ = writeln!(s, "        lambda t: {e} + 0.0 * t,");
            }
            let _ = writeln!(
                s,
                "        np.nan,\n    ]\n    return np.piecewise(t, conditions, pieces)"
            );
        }
        Language::Mathematica => {
            let name = if period.is_some() { "xPeriod" } else { "x" };
            let _ = writeln!(s, "{name}[t_] := Piecewise[{{");
            for (k, (a, b, e)) in ps.iter().enumerate() {
                let close = if k + 1 == n { "<=" } else { "<" };
                let sep = if k + 1 == n { "" } else { "," };
                let _ = writeln!(s, "  {{{e}, {a:?} <= t {close} {b:?}}}{sep}");
            }
            let _ = writeln!(s, "}}, Indeterminate]");
            if let Some(p) = period {
                let _ = writeln!(
                    s,
                    "(* periodic with period T = {:?} ({}) *)\nx[t_] := If[t >= {first:?}, xPeriod[{first:?} + Mod[t - {first:?}, {:?}]], Indeterminate]",
                    p.period, p.source, p.period
                );
            }
        }
    }
    Ok(s)
}

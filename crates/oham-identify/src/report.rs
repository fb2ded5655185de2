//! The report: JSON for machines (keys as in issue 20's interface), Markdown for people.

use crate::data::{Measurement, Units};
use crate::field::FieldFit;
use crate::fit::LawFit;
use crate::laws::Dims;
use crate::scores::{Scores, Search};
use serde::Serialize;
use std::collections::BTreeMap;

/// The statement every report carries about its standard errors.
pub const ASSUMPTION: &str = "standard errors from the Jacobian at the optimum and the residual variance \
(cov = s² (JᵀJ)⁻¹, s² = SSR/(N − k)): they assume independent, equal-variance errors in F only; \
a large lag-1 autocorrelation of the residual means the law misses structure and the errors are too small; \
the robust standard errors (the sandwich (JᵀJ)⁻¹ Ω (JᵀJ)⁻¹, Ω by overlapping batch means with Andrews' \
AR(1) bandwidth) hold for autocorrelated and heteroscedastic errors in F, not for a law's systematic misfit, \
and are left out where the residual is correlated over more than a quarter of the record; \
errors in x and v (errors in variables) are covered by neither";

/// One parameter in the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamReport {
    /// Value in the data's units.
    pub value: f64,
    /// Standard error in the data's units (`null` at a bound).
    pub std_error: Option<f64>,
    /// The data unit.
    pub unit: String,
    /// Value in SI.
    pub value_si: f64,
    /// Standard error in SI.
    pub std_error_si: Option<f64>,
    /// The autocorrelation-robust standard error in the data's units (`null` where
    /// `std_error` is, and where the residual is correlated over more than a quarter of the
    /// record).
    pub robust_std_error: Option<f64>,
    /// The same in SI.
    pub robust_std_error_si: Option<f64>,
    /// The SI unit.
    pub unit_si: String,
    /// The curvature ratio κ of the check of the errors against the cost
    /// ([`crate::fit::Estimate::curvature`]: 1 where the cost is quadratic over one standard
    /// error; below [`crate::fit::CURVATURE_FLOOR`] the errors are `null`); `null` where
    /// not computed (a law linear in every parameter, where it is 1 exactly).
    pub curvature: Option<f64>,
}

impl ParamReport {
    /// An estimate (SI) of dimension `d`, in the data's units `u` and in SI.
    pub fn from_estimate(e: &crate::fit::Estimate, d: &Dims, u: &Units) -> Self {
        let k = data_factor(d, u);
        ParamReport {
            value: e.value / k,
            std_error: e.std_error.map(|s| s / k),
            unit: unit_string(d, &u.f.name, &u.x.name, &u.t.name),
            value_si: e.value,
            std_error_si: e.std_error,
            robust_std_error: e.robust_std_error.map(|s| s / k),
            robust_std_error_si: e.robust_std_error,
            unit_si: unit_string(d, "N", "m", "s"),
            curvature: e.curvature,
        }
    }
}

/// One law's fit in the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitReport {
    /// The law's label (`"bingham+memory"`).
    pub law: String,
    /// Parameters by name.
    pub parameters: BTreeMap<String, ParamReport>,
    /// The scores over the scored window (NRMSE, R², AIC, BIC, lag-1 autocorrelation).
    #[serde(flatten)]
    pub scores: Scores,
    /// How the search went (converged, iterations, starts, evaluations).
    #[serde(flatten)]
    pub search: Search,
    /// Parameters on their bound (no standard error).
    pub at_bound: Vec<String>,
    /// Whether `oham simulate` can run this law (no internal state).
    pub simulable: bool,
}

/// One file in the report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FileReport {
    /// The file as found by the glob.
    pub file: String,
    /// Conditions (current, frequency, …).
    pub conditions: BTreeMap<String, f64>,
    /// Samples read.
    pub samples: usize,
    /// The first scored sample (0-based).
    pub scored_from: usize,
    /// The steps taken on the data.
    pub notes: Vec<String>,
    /// One entry per law.
    pub fits: Vec<FitReport>,
    /// The best law by BIC.
    pub best: String,
}

/// The whole report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Per file.
    pub files: Vec<FileReport>,
    /// Eq. (4) fits.
    pub field: Vec<FieldFit>,
    /// What the standard errors assume.
    pub assumption: String,
}

/// The unit string of `dims` from base names, e.g. `N s/mm`, `N (s/mm)^0.5`.
pub fn unit_string(d: &Dims, f: &str, l: &str, t: &str) -> String {
    let mut num = Vec::new();
    let mut den = Vec::new();
    for (name, e) in [(f, d.f), (l, d.l), (t, d.t)] {
        if e == 0.0 {
            continue;
        }
        let a = e.abs();
        let s = if a == 1.0 {
            name.to_string()
        } else if a.fract() == 0.0 {
            format!("{name}^{a}")
        } else {
            format!("{name}^{a:.4}")
        };
        if e > 0.0 { num.push(s) } else { den.push(s) }
    }
    match (num.is_empty(), den.is_empty()) {
        (true, true) => "1".into(),
        (false, true) => num.join(" "),
        (true, false) if den.len() == 1 => format!("1/{}", den[0]),
        (true, false) => format!("1/({})", den.join(" ")),
        (false, false) => {
            if den.len() == 1 {
                format!("{}/{}", num.join(" "), den[0])
            } else {
                format!("{}/({})", num.join(" "), den.join(" "))
            }
        }
    }
}

/// SI per data unit of a parameter of dimension `d`.
pub fn data_factor(d: &Dims, u: &Units) -> f64 {
    u.f.si.powf(d.f) * u.x.si.powf(d.l) * u.t.si.powf(d.t)
}

/// A law fit in the report's terms.
pub fn fit_report(fit: &LawFit, units: &Units) -> FitReport {
    let mut parameters = BTreeMap::new();
    let mut at_bound = Vec::new();
    for e in &fit.estimates {
        let d = fit.spec.dims(e.name, &fit.theta);
        parameters.insert(e.name.to_string(), ParamReport::from_estimate(e, &d, units));
        if e.at_bound {
            at_bound.push(e.name.to_string());
        }
    }
    FitReport {
        law: fit.spec.label(),
        parameters,
        scores: fit.scores,
        search: fit.search,
        at_bound,
        simulable: !fit.spec.kind.has_internal_state(),
    }
}

/// A file's report from its fits (the best by BIC; ties to the first).
pub fn file_report(m: &Measurement, fits: &[LawFit]) -> FileReport {
    let reports: Vec<FitReport> = fits.iter().map(|f| fit_report(f, &m.units)).collect();
    let best = reports
        .iter()
        .enumerate()
        .filter(|(_, r)| r.scores.bic.is_finite())
        .min_by(|a, b| {
            a.1.scores
                .bic
                .total_cmp(&b.1.scores.bic)
                .then(a.0.cmp(&b.0))
        })
        .map(|(_, r)| r.law.clone())
        .unwrap_or_default();
    FileReport {
        file: m.path.display().to_string(),
        conditions: m.conditions.clone(),
        samples: m.t.len(),
        scored_from: m.scored_from,
        notes: m.notes.clone(),
        fits: reports,
        best,
    }
}

fn fmt_se(v: f64, se: Option<f64>) -> String {
    match se {
        Some(s) => format!("{v:.5} ± {s:.2e}"),
        None => format!("{v:.5} (at bound or no s.e.)"),
    }
}

/// The Markdown report.
pub fn markdown(r: &Report) -> String {
    let mut s = String::from("# Damper identification\n\n");
    s.push_str(&format!("_{}._\n\n", r.assumption));
    for f in &r.files {
        s.push_str(&format!("## {}\n\n", f.file));
        let cond: Vec<String> = f
            .conditions
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        s.push_str(&format!(
            "{} samples, scored from sample {}; conditions: {}.\n\n",
            f.samples,
            f.scored_from,
            if cond.is_empty() {
                "none".into()
            } else {
                cond.join(", ")
            }
        ));
        for n in &f.notes {
            s.push_str(&format!("- {n}\n"));
        }
        s.push_str(
            "\n| law | NRMSE | R² | AIC | BIC | ΔBIC | lag-1 | converged | parameters (data units) |\n",
        );
        s.push_str("|:--|--:|--:|--:|--:|--:|--:|:--|:--|\n");
        // ΔBIC against the best law of the file (0 for the best).
        let best_bic = f
            .fits
            .iter()
            .map(|r| r.scores.bic)
            .filter(|b| b.is_finite())
            .fold(f64::INFINITY, f64::min);
        for fit in &f.fits {
            let params: Vec<String> = fit
                .parameters
                .iter()
                .map(|(k, p)| {
                    let v = match (p.std_error, p.robust_std_error) {
                        (None, _) if fit.at_bound.contains(k) => {
                            format!("{:.5} (at bound)", p.value)
                        }
                        (None, _) => match p.curvature {
                            Some(c) if !crate::fit::curvature_holds(c) => format!(
                                "{:.5} (no s.e.: one claimed s.e. away the cost changes by κ = {c:.1e} of s², not s²)",
                                p.value
                            ),
                            _ => format!("{:.5} (not identifiable)", p.value),
                        },
                        (se, None) => format!("{} (no robust s.e.)", fmt_se(p.value, se)),
                        (se, Some(r)) => format!("{} (robust {r:.2e})", fmt_se(p.value, se)),
                    };
                    let note = match p.curvature {
                        Some(c) if c > crate::fit::CURVATURE_CEILING => {
                            format!(" (κ = {c:.1e}: not quadratic over one s.e.)")
                        }
                        _ => String::new(),
                    };
                    format!("{k} = {v} {}{note}", p.unit)
                })
                .collect();
            let name = if fit.law == f.best {
                format!("**{}** (best by BIC)", fit.law)
            } else {
                fit.law.clone()
            };
            s.push_str(&format!(
                "| {name} | {:.5} | {:.5} | {:.1} | {:.1} | {:.1} | {:.3} | {} | {} |\n",
                fit.scores.nrmse,
                fit.scores.r2,
                fit.scores.aic,
                fit.scores.bic,
                fit.scores.bic - best_bic,
                fit.scores.lag1,
                if fit.search.converged { "yes" } else { "no" },
                params.join("; ")
            ));
        }
        s.push('\n');
    }
    if !r.field.is_empty() {
        s.push_str("## Field dependence, eq. (4)\n\n| law | parameter | zero | saturated | rate | variable | weighted by | converged |\n|:--|:--|--:|--:|--:|:--|:--|:--|\n");
        for f in &r.field {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} errors | {} |\n",
                f.law,
                f.parameter,
                fmt_se(f.zero, f.zero_std_error),
                fmt_se(f.saturated, f.saturated_std_error),
                fmt_se(f.rate, f.rate_std_error),
                f.variable,
                f.errors,
                if f.converged { "yes" } else { "no" }
            ));
        }
    }
    s
}

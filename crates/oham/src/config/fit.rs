//! The `[fit]` table: refined mode or breakpoints, starts, criterion, method, ansatz.

use super::AnsatzChoice;
use crate::error::Error;
use oham_optim::{Criterion, Method, RefineSettings, Screen};
use serde::Deserialize;

/// The `[fit]` table, validated, with defaults filled in.
#[derive(Debug, Clone, PartialEq)]
pub struct FitConfig {
    /// Refined mode or given breakpoints.
    pub mode: FitMode,
    /// Generated starts per segment.
    pub starts: usize,
    /// The criterion of each segment fit.
    pub criterion: Criterion,
    /// The local solver of each start.
    pub method: Method,
    /// The ansatz family.
    pub ansatz: AnsatzChoice,
    /// Refined mode: run a trial segment's generated starts only where its warm starts miss
    /// `J ≤ warm_accept · tol · L` (`oham_optim::RefineSettings::warm_accept`; default 0, off).
    pub warm_accept: f64,
    /// Screen each segment's starts: after `iterations` trial steps only the `keep` best go on
    /// (`oham_optim::Screen`; default `None`, off).
    pub screen: Option<Screen>,
}

/// How the interval is divided.
#[derive(Debug, Clone, PartialEq)]
pub enum FitMode {
    /// Automatic segmentation, `J/L ≤ tol` (`refine = tol`).
    Refine {
        /// The tolerance on `J/L`.
        tol: f64,
    },
    /// The given breakpoints, `0 = b_0 < … < b_n = t_end`.
    Breakpoints(Vec<f64>),
}

/// The tool's default refined-mode tolerance on `J/L` (a `[fit]` table without `refine` or
/// `breakpoints`): `1e-11`, with [`AnsatzChoice::recommended`]. Chosen from the convergence
/// study (`docs/convergence.md`): the cheapest family and tolerance that bring the paper's case
/// below 1e-6 with margin (1.9e-7), and every study case below 3e-7; the robustness sweep at these
/// defaults is `docs/robustness-cli-default/`. (The library's `RefineSettings::default()` keeps
/// `1e-7`, which the paper's reproduction uses with eq. (40): a quicker, coarser setting.)
pub const DEFAULT_TOL: f64 = 1e-11;

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFit {
    refine: Option<f64>,
    breakpoints: Option<Vec<f64>>,
    starts: Option<i64>,
    criterion: Option<String>,
    method: Option<String>,
    ansatz: Option<toml::Value>,
    warm_accept: Option<f64>,
    screen: Option<RawScreen>,
}

/// `screen = { iterations = 10, keep = 8 }`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScreen {
    iterations: i64,
    keep: i64,
}

/// Most generated starts a configuration may ask for.
pub const MAX_STARTS: usize = 4096;

pub(super) fn fit_config(f: RawFit, t_end: f64) -> Result<FitConfig, Error> {
    let mode = match (f.refine, f.breakpoints) {
        (Some(_), Some(_)) => {
            return Err(Error::invalid(
                "fit.refine, fit.breakpoints",
                "both",
                "give at most one of them",
            ));
        }
        (Some(tol), None) => {
            if !(tol.is_finite() && tol > 0.0) {
                return Err(Error::invalid("fit.refine", tol, "must be finite and > 0"));
            }
            FitMode::Refine { tol }
        }
        (None, Some(b)) => {
            let shown = format!("{b:?}");
            if b.len() < 2 {
                return Err(Error::invalid(
                    "fit.breakpoints",
                    shown,
                    "needs at least two points",
                ));
            }
            if b.iter().any(|v| !v.is_finite()) {
                return Err(Error::invalid("fit.breakpoints", shown, "must be finite"));
            }
            if b.windows(2).any(|w| w[1] <= w[0]) {
                return Err(Error::invalid(
                    "fit.breakpoints",
                    shown,
                    "must be strictly increasing",
                ));
            }
            if b[0] != 0.0 || b[b.len() - 1] != t_end {
                return Err(Error::invalid(
                    "fit.breakpoints",
                    shown,
                    &format!("must run from 0 to time.t_end = {t_end}"),
                ));
            }
            FitMode::Breakpoints(b)
        }
        (None, None) => FitMode::Refine { tol: DEFAULT_TOL },
    };
    let starts = match f.starts {
        None => match mode {
            FitMode::Refine { .. } => RefineSettings::default().fit.multistart.count,
            FitMode::Breakpoints(_) => oham_optim::Multistart::default().count,
        },
        Some(n) => usize::try_from(n)
            .ok()
            .filter(|n| (1..=MAX_STARTS).contains(n))
            .ok_or_else(|| {
                Error::invalid("fit.starts", n, &format!("must be in 1..={MAX_STARTS}"))
            })?,
    };
    let criterion = named(
        f.criterion.as_deref(),
        "fit.criterion",
        "must be \"least-squares\", \"collocation\" or \"galerkin\"",
    )?;
    let method = named(
        f.method.as_deref(),
        "fit.method",
        "must be \"levenberg-marquardt\", \"gauss-newton\" or \"trust-region\"",
    )?;
    let ansatz = match f.ansatz {
        None => AnsatzChoice::recommended(),
        Some(v) => AnsatzChoice::from_toml(v, "fit.ansatz")?,
    };
    let warm_accept = match (f.warm_accept, &mode) {
        (None, _) => 0.0,
        (Some(w), FitMode::Refine { .. }) if w.is_finite() && w >= 0.0 => w,
        (Some(w), FitMode::Refine { .. }) => {
            return Err(Error::invalid(
                "fit.warm_accept",
                w,
                "must be finite and >= 0",
            ));
        }
        (Some(w), FitMode::Breakpoints(_)) => {
            return Err(Error::invalid(
                "fit.warm_accept",
                w,
                "belongs to refined mode, not to breakpoints",
            ));
        }
    };
    let screen = match f.screen {
        None => None,
        Some(RawScreen { iterations, keep }) => {
            let iterations = u64::try_from(iterations)
                .ok()
                .filter(|&n| n >= 1)
                .ok_or_else(|| {
                    Error::invalid("fit.screen.iterations", iterations, "must be >= 1")
                })?;
            let keep = usize::try_from(keep)
                .ok()
                .filter(|&n| n >= 1)
                .ok_or_else(|| Error::invalid("fit.screen.keep", keep, "must be >= 1"))?;
            Some(Screen { iterations, keep })
        }
    };
    Ok(FitConfig {
        mode,
        starts,
        criterion,
        method,
        ansatz,
        warm_accept,
        screen,
    })
}

/// A value given by its name (`Display`/`FromStr` of the optimiser's enums), its default if
/// unset.
fn named<T: Default + std::str::FromStr>(
    name: Option<&str>,
    field: &str,
    rule: &str,
) -> Result<T, Error> {
    match name {
        None => Ok(T::default()),
        Some(name) => name
            .parse()
            .map_err(|_| Error::invalid(field, format!("{name:?}"), rule)),
    }
}

//! J = ∫_a^b R² of a candidate — the optimiser's functional, with the optimiser's default
//! quadrature and `sgn` rule (the ones our fits use), so the printed formulas and our fits are
//! scored by the same number.

use oham_model::{Candidate, Params};
use oham_optim::{FitSettings, SgnRule, cost_of_candidate};

/// How J is computed, for the JSON and the report.
pub fn description() -> String {
    let s = FitSettings::default();
    format!(
        "J = ∫R² dt by oham_optim::cost_of_candidate, composite Gauss-Legendre {} panels x {} nodes per step, exact sgn",
        s.quadrature.panels(),
        s.quadrature.nodes()
    )
}

/// `J = ∫_a^b R(t)² dt` for a candidate whose memory includes its history.
pub fn cost(p: &Params, cand: &impl Candidate, a: f64, b: f64) -> f64 {
    let s = FitSettings::default();
    cost_of_candidate(p, cand, a, b, &s.quadrature, SgnRule::Exact)
}

/// The same with a fine rule (400 panels × 10 nodes): how much of J is quadrature error.
pub fn cost_fine(p: &Params, cand: &impl Candidate, a: f64, b: f64) -> Option<f64> {
    let q = oham_optim::Quadrature::new(400, 10).ok()?;
    Some(cost_of_candidate(p, cand, a, b, &q, SgnRule::Exact))
}

//! J = ∫_a^b R² of a candidate — the optimiser's functional.
//!
//! TEMPORARY: until `oham_optim::cost_of_candidate` lands this is a local composite
//! Gauss–Legendre rule with the exact `sgn`.

use oham_model::{Candidate, Params, residual};

/// How J is computed, for the JSON.
pub const DESCRIPTION: &str = "J = ∫ R² dt, composite Gauss-Legendre 400 panels x 10 nodes per step, exact sgn (xtask fallback)";

/// `J = ∫_a^b R(t)² dt` for a candidate whose memory includes its history.
pub fn cost(p: &Params, cand: &impl Candidate, a: f64, b: f64) -> f64 {
    let rule = crate::quad::gauss_legendre(10);
    crate::quad::composite(a, b, 400, &rule, |t| {
        let r = residual(p, &cand.jet(t));
        r * r
    })
}

//! Stage 3: our own OHAM fits by the optimiser crate (paper mode with ω free and with ω fixed on
//! step 1, refined mode, collocation, Galerkin).

use oham_model::Case;

/// A fitted segment, as the reproduction reports it.
pub struct FitSegment {
    /// `[a, b]`.
    pub interval: [f64; 2],
    /// J = ∫_a^b R².
    pub j: f64,
    /// Parameters by name, in the ansatz's order.
    pub params: Vec<(String, f64)>,
}

/// One fit: its name, how to evaluate it and its segments.
pub struct FitRun {
    /// Machine name (the `name` key of `fig5.json`).
    pub name: &'static str,
    /// In words.
    pub description: String,
    /// x̄(t).
    pub eval: Box<dyn Fn(f64) -> f64 + Sync>,
    /// Segments in order.
    pub segments: Vec<FitSegment>,
}

/// Run every fit on `case` over `[t0, t1]`.
pub fn run(_case: &Case, _t0: f64, _t1: f64) -> Result<Vec<FitRun>, String> {
    // oham-optim has not landed yet.
    Ok(Vec::new())
}

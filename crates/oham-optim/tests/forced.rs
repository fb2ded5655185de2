//! Refined OHAM under an external force: the residual of the forced eq. (29) + F, stuck pieces
//! that end when the forcing breaks the mass away (`oham_model::system::break_away`, the
//! reference's root finder), against the forced DOP853 reference; zero forcing is today's
//! fit bit for bit.

use oham_ansatz::{Ansatz, AnsatzBuilder, forcing_shapes};
use oham_model::{Case, EventKind, Forcing, Params, State};
use oham_optim::{PiecewiseSolution, RefineSettings, defect_error_estimate, refine_from};
use oham_reference::{Dop853, Problem, Solution, uniform_grid};
use std::sync::Arc;

/// The tool's default family (`oham::config::AnsatzChoice::recommended`: `s^n e^{−λs}
/// {cos, sin}(hωs)`, `n ≤ 2`, `h = 1, 2, 3`) and, for a harmonic forcing, what
/// `AnsatzChoice::build_forced` appends: `{cos, sin}(kΩs)`, `k = 1, 3`.
fn ansatz(mu: f64, forcing: &Forcing) -> Arc<dyn Ansatz> {
    let freqs: Vec<f64> = forcing
        .harmonic_terms()
        .iter()
        .map(|h| h.frequency)
        .collect();
    let mut b = AnsatzBuilder::new(mu).grid(2, &[1.0], &[1, 2, 3]);
    for s in forcing_shapes(&freqs, 2, 0, 0) {
        b = b.shape(s);
    }
    Arc::new(b.build().unwrap())
}

/// The tool's defaults (`oham fit` without a `[fit]` table): refined mode at
/// `J/L ≤ 1e-11` (`oham::config::DEFAULT_TOL`), 4 starts, under `forcing`.
fn settings(forcing: &Forcing) -> RefineSettings {
    let mut s = RefineSettings {
        tol_per_length: 1e-11,
        ..RefineSettings::default()
    };
    s.fit.forcing = forcing.clone();
    s
}

fn reference(case: &Case, forcing: &Forcing, t1: f64) -> Solution {
    Dop853::new(1e-12, 1e-12)
        .unwrap()
        .solve(
            &Problem::new(*case, 0.0, t1)
                .unwrap()
                .with_forcing(forcing.clone()),
        )
        .unwrap()
}

fn fit(case: &Case, forcing: &Forcing, t1: f64) -> PiecewiseSolution {
    let p = case.params();
    refine_from(
        p,
        0.0,
        State::new(case.a(), case.v0(), 0.0),
        t1,
        ansatz(p.mu(), forcing),
        &settings(forcing),
    )
    .unwrap()
}

fn max_error(sol: &PiecewiseSolution, r: &Solution, t1: f64) -> f64 {
    uniform_grid(0.0, t1, 20_000)
        .into_iter()
        .map(|t| (sol.eval(t).unwrap().x - r.state_at(t).unwrap().x).abs())
        .fold(0.0, f64::max)
}

/// `crates/oham/examples/forced_fit.toml`: the damper of `forced_stick_slip.toml`
/// (`c = 0.1, μ = 2, β = 0.3`) from rest under `0.4 cos 0.6t`, which sticks every cycle.
#[test]
fn forced_stick_slip_within_1e6_of_the_reference() {
    let p = Params::new(0.1, 2.0, 0.0, 0.3, 0.0).unwrap();
    let case = Case::new(p, 0.0, 0.0).unwrap();
    let forcing = Forcing::harmonic(0.4, 0.6, 0.0).unwrap();
    let t1 = 30.0;
    let t = std::time::Instant::now();
    let sol = fit(&case, &forcing, t1);
    let elapsed = t.elapsed().as_secs_f64();
    let r = reference(&case, &forcing, t1);
    let err = max_error(&sol, &r, t1);
    let est = defect_error_estimate(&sol, &p, 1000).unwrap().max_abs();
    let stuck = sol
        .pieces()
        .iter()
        .filter(|p| matches!(p, oham_optim::Piece::Stuck(_)))
        .count();
    let slips = |ev: &[oham_model::Event]| -> Vec<f64> {
        ev.iter()
            .filter(|e| e.kind == EventKind::Slip && e.t > 0.0)
            .map(|e| e.t)
            .collect()
    };
    let (fs, rs) = (slips(sol.events()), slips(r.events()));
    eprintln!(
        "max error {err:e}, estimate {est:e}, {} pieces ({stuck} stuck), {} fits, {elapsed:.1} s; slips fit {fs:?} ref {rs:?}",
        sol.pieces().len(),
        sol.fits()
    );
    assert!(err <= 1e-6, "max |x̄ − x_ref| = {err:e}");
    assert!(stuck >= 2, "{stuck} stuck pieces");
    assert_eq!(fs.len(), rs.len());
}

//! Refined OHAM under an external force: the residual of the forced eq. (29) + F, stuck pieces
//! that end when the forcing breaks the mass away (`oham_model::system::break_away`, the
//! reference's root finder), against the forced DOP853 reference; zero forcing is today's
//! fit bit for bit.

use oham_ansatz::InitialState;
use oham_ansatz::{Ansatz, AnsatzBuilder, forcing_shapes};
use oham_model::system::break_away;
use oham_model::{Case, DamperLaw, EventKind, Forcing, Harmonic, Params, State};
use oham_optim::{
    Criterion, FitSettings, Piece, PiecewiseSolution, Quadrature, RefineSettings, SegmentPlan,
    SegmentProblem, SegmentSetup, SgnRule, defect_error_estimate, fit_plan_from, refine_from,
};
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
    let sol = fit(&case, &forcing, t1);
    let r = reference(&case, &forcing, t1);
    let err = max_error(&sol, &r, t1);
    let est = defect_error_estimate(&sol, &p, 1000).unwrap().max_abs();
    let stuck = sol
        .pieces()
        .iter()
        .filter(|p| matches!(p, oham_optim::Piece::Stuck(_)))
        .count();
    let slips = |ev: &[oham_model::Event]| -> Vec<oham_model::Event> {
        ev.iter()
            .filter(|e| e.kind == EventKind::Slip && e.t > 0.0)
            .copied()
            .collect()
    };
    let (fs, rs) = (slips(sol.events()), slips(r.events()));
    // Measured: 3.3e-8, the estimate 9e-5 (it overstates through stick and slip), 29 pieces
    // (6 stuck), 69 fits.
    assert!(err <= 1e-6, "max |x̄ − x_ref| = {err:e}");
    assert!(est.is_finite(), "estimate {est:e}");
    assert!(stuck >= 2, "{stuck} stuck pieces");
    assert_eq!(fs.len(), rs.len());
    assert_stuck_pieces_end_at_break_away(&sol, &p, &forcing);
    // The break-away times: the fit's stuck state is off by δx ≤ err and δy (the memory, an
    // integral of the same error: |δy| ≤ err·(1 + μ·t1) bounds it crudely), so its net force
    // g(x) + 2c y − F(t) is off by at most δF = g'(x)δx + 2c δy, and the root moves by
    // δF / |F_net'| to first order, `F_net' = −2cμ y − F'(t)` at the reference's root.
    for (a, b) in fs.iter().zip(&rs) {
        let slope = (-2.0 * p.c() * p.mu() * b.state.y - forcing.derivative(b.t)).abs();
        let d_f = p.restoring_slope(b.state.x) * err + 2.0 * p.c() * err * (1.0 + p.mu() * t1);
        let bound = 2.0 * d_f / slope;
        assert!(
            (a.t - b.t).abs() <= bound,
            "slip at {} vs the reference's {} (bound {bound:e})",
            a.t,
            b.t
        );
    }
}

/// Every number a solution hands out, as bits: pieces (intervals, parameters, `J`), events,
/// and `x̄, x̄', x̄'', y` on a grid.
fn fingerprint(sol: &PiecewiseSolution) -> Vec<u64> {
    let mut out = Vec::new();
    for piece in sol.pieces() {
        let (a, b) = piece.interval();
        out.extend([a.to_bits(), b.to_bits(), piece.cost().to_bits()]);
        if let Piece::Ansatz(seg) = piece {
            out.extend(seg.params().iter().map(|v| v.to_bits()));
        }
    }
    for e in sol.events() {
        out.extend([e.t.to_bits(), e.state.x.to_bits(), e.state.y.to_bits()]);
    }
    let (a, b) = sol.interval();
    for t in uniform_grid(a, b, 997) {
        let j = sol.eval(t).unwrap();
        out.extend([j.x, j.dx, j.ddx, j.memory].map(f64::to_bits));
    }
    out.push(sol.fits() as u64);
    out
}

/// A forcing that is zero (`Forcing::is_zero`: no forcing, harmonics of amplitude 0, a
/// record of zeros) gives the unforced fit bit for bit, through stick and slip: the
/// residual's forcing term is not formed, the stick test and slip time are the closed forms.
#[test]
fn zero_forcing_is_the_unforced_fit_bit_for_bit() {
    // The stick–slip case of `crates/oham/examples/stick_slip.toml`'s kind: sticks for good.
    let p = Params::new(0.05, 3.0, 0.2, 0.25, 0.0).unwrap();
    let case = Case::new(p, 1.5, 0.0).unwrap();
    let t1 = 12.0;
    let free = ansatz(p.mu(), &Forcing::none());
    let run = |forcing: Forcing| {
        let mut s = settings(&forcing);
        if forcing == Forcing::none() {
            s = RefineSettings {
                tol_per_length: 1e-11,
                ..RefineSettings::default()
            };
        }
        refine_from(
            &p,
            0.0,
            State::new(case.a(), case.v0(), 0.0),
            t1,
            Arc::clone(&free),
            &s,
        )
        .unwrap()
    };
    let today = run(Forcing::none());
    assert!(
        today.pieces().iter().any(|p| matches!(p, Piece::Stuck(_))),
        "the case sticks"
    );
    let want = fingerprint(&today);
    for zero in [
        Forcing::harmonic(0.0, 0.6, 0.3).unwrap(),
        Forcing::harmonics(&[
            Harmonic {
                amplitude: 0.0,
                frequency: 1.0,
                phase: 0.0,
            },
            Harmonic {
                amplitude: 0.0,
                frequency: 2.5,
                phase: 1.0,
            },
        ])
        .unwrap(),
        Forcing::force_record(&[0.0, 5.0, 20.0], &[0.0, 0.0, 0.0]).unwrap(),
    ] {
        assert!(zero.is_zero());
        assert_eq!(fingerprint(&run(zero.clone())), want, "{zero:?}");
    }
}

/// The residual of the forced eq. (29) + F is the free one minus `F(t_k + s)`, bit for bit
/// (collocation: the residual vector is `R` at the Chebyshev points, no weights), and the
/// Jacobian is the free one (the forcing does not depend on the parameters).
#[test]
fn forced_residual_is_the_free_one_minus_the_force() {
    let p = Params::new(0.1, 2.0, 0.5, 0.3, 0.02).unwrap();
    let a = ansatz(p.mu(), &Forcing::harmonic(0.4, 0.6, 0.0).unwrap());
    let forcing = Forcing::harmonic(0.4, 0.6, 0.2).unwrap();
    let (t_k, l) = (3.25, 1.5);
    let setup = |forcing: Forcing| SegmentSetup {
        params: p,
        start: InitialState { x0: 0.4, v0: -0.3 },
        y0: 0.1,
        length: l,
        quadrature: Quadrature::new(8, 8).unwrap(),
        sgn: SgnRule::Exact,
        criterion: Criterion::Collocation,
        fourier_omega: None,
        forcing,
        t_start: t_k,
    };
    let free = SegmentProblem::new(setup(Forcing::none()), a.as_ref()).unwrap();
    let forced = SegmentProblem::new(setup(forcing.clone()), a.as_ref()).unwrap();
    let n = free.n_params();
    let mut pp: Vec<f64> = (0..n).map(|i| 0.01 * (i as f64 - 7.0)).collect();
    pp[n - 2] = 0.4; // λ
    pp[n - 1] = 1.1; // ω
    let u = free.to_internal(&pp);
    let (mut rf, mut rg) = (vec![0.0; n], vec![0.0; n]);
    assert!(free.residuals(&u, &mut rf) && forced.residuals(&u, &mut rg));
    for i in 1..=n {
        let th = (2 * i - 1) as f64 * std::f64::consts::PI / (2 * n) as f64;
        let s = 0.5 * l * (1.0 - th.cos());
        assert_eq!(rg[i - 1], rf[i - 1] - forcing.eval(t_k + s), "point {i}");
    }
    let (mut jf, mut jg) = (vec![0.0; n * n], vec![0.0; n * n]);
    assert!(free.jacobian(&u, &mut jf) && forced.jacobian(&u, &mut jg));
    assert_eq!(jf, jg);
    // A non-finite start time is refused under forcing (and ignored without it).
    let mut bad = setup(forcing);
    bad.t_start = f64::NAN;
    assert!(SegmentProblem::new(bad, a.as_ref()).is_err());
    let mut ignored = setup(Forcing::none());
    ignored.t_start = f64::NAN;
    assert!(SegmentProblem::new(ignored, a.as_ref()).is_ok());
}

/// A force record (the harmonic of the stick–slip case sampled every 0.25, linearly
/// interpolated): the free basis, no harmonics added (a record has no frequency), on refined
/// mode's short segments — the residual carries `−F(t)`, kinks at the samples included.
#[test]
fn force_record_with_the_free_basis() {
    let p = Params::new(0.1, 2.0, 0.0, 0.3, 0.0).unwrap();
    let case = Case::new(p, 0.0, 0.0).unwrap();
    let t1 = 10.0;
    let times: Vec<f64> = (0..=40).map(|k| 0.25 * k as f64).collect();
    let values: Vec<f64> = times.iter().map(|&t| 0.4 * (0.6 * t).cos()).collect();
    let forcing = Forcing::force_record(&times, &values).unwrap();
    let sol = fit(&case, &forcing, t1);
    let r = reference(&case, &forcing, t1);
    let err = max_error(&sol, &r, t1);
    assert!(err <= 1e-6, "max |x̄ − x_ref| = {err:e}");
}

/// Every stuck piece of `sol` ends where `oham_model::system::break_away` — the reference's
/// root finder — puts the end of a stick from the piece's own start `(t_s, x_s, y_s)`, bit
/// for bit (or the mass is still stuck at the end of the interval).
fn assert_stuck_pieces_end_at_break_away(sol: &PiecewiseSolution, p: &Params, f: &Forcing) {
    let end = sol.interval().1;
    let mut n = 0;
    for piece in sol.pieces() {
        if let Piece::Stuck(s) = piece {
            let (a, b) = s.interval();
            match break_away(p, f, a, s.x(), s.y0(), end, 0.0).unwrap() {
                Some((tb, _)) if tb < end => assert_eq!(b, tb, "stick from {a}"),
                _ => assert_eq!(b, end, "stick from {a} lasts to the end"),
            }
            n += 1;
        }
    }
    assert!(n > 0, "no stuck piece");
}

/// The plan driver (given breakpoints) under forcing: its sticks end at the break-away times
/// of `break_away` too, and with a zero forcing it is the unforced plan fit bit for bit.
#[test]
fn the_plan_driver_sticks_and_slips_under_forcing() {
    let p = Params::new(0.1, 2.0, 0.0, 0.3, 0.0).unwrap();
    let forcing = Forcing::harmonic(0.4, 0.6, 0.0).unwrap();
    let a = ansatz(p.mu(), &forcing);
    let plan: Vec<SegmentPlan> = (1..=10)
        .map(|k| SegmentPlan {
            t_end: k as f64,
            ansatz: Arc::clone(&a),
            extra_starts: Vec::new(),
            fourier_omega: None,
        })
        .collect();
    let run = |forcing: &Forcing| {
        let s = FitSettings {
            forcing: forcing.clone(),
            ..FitSettings::default()
        };
        fit_plan_from(&p, 0.0, State::new(0.0, 0.0, 0.0), &plan, &s).unwrap()
    };
    let sol = run(&forcing);
    assert_eq!(sol.interval(), (0.0, 10.0));
    assert_stuck_pieces_end_at_break_away(&sol, &p, &forcing);
    // Zero forcing: the start at rest inside the yield band holds for good, as without forcing.
    let zero = Forcing::harmonic(0.0, 0.6, 0.0).unwrap();
    assert_eq!(
        fingerprint(&run(&zero)),
        fingerprint(&run(&Forcing::none()))
    );
}

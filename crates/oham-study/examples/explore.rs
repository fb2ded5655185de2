//! Measurements on the paper's case, errors against DOP853 (rtol 1e-12) on 2001 points.
//!
//! `cargo run --release -p oham-study --example explore -- MODE [COUNT]`, MODE one of:
//! `paper`, `paperfixed` (paper mode, ω free / ω = 1.17 on step 1, COUNT generated starts),
//! `fourier` (paper mode, 5-term Fourier sgn), `lsb`, `collocb`, `galerkinb` (paper
//! breakpoints per criterion), `refine`, `colloc`, `galerkin` (refined mode per criterion),
//! `exp` (refined mode with `ExpBasis`), `printed` (J of the printed (41)), `local` (LM from the
//! printed parameters), `crit1`, `galfromls` (criteria on short segments). Environment: `TOL`,
//! `ITERS`, `DAMPING0`, `GEO` (0/1), `WARM` (warm_accept), `MAXLEN`, `GROWTH`, `PASSES`, `QUAD=PxN` override refined settings; `SEED` turns on
//! `seed_from_least_squares`.
#![allow(clippy::print_stdout)]
#![allow(missing_docs)]
use oham_ansatz::{Ansatz, Eq40};
use oham_model::{Candidate, Case};
use oham_optim::*;
use oham_study::paper::{PaperVariant, paper_mode};

/// The paper's published data and its printed step-1 parameters, from `oham_study::published`.
static PUBLISHED: std::sync::LazyLock<oham_study::published::Published> =
    std::sync::LazyLock::new(|| oham_study::published::Published::paper().unwrap());
static PRINTED_STEP1: std::sync::LazyLock<Vec<f64>> =
    std::sync::LazyLock::new(|| PUBLISHED.printed_step1(true).unwrap());
use std::sync::Arc;
use std::time::Instant;

fn max_err(
    sol: &PiecewiseSolution,
    refsol: &oham_reference::Solution,
    a: f64,
    b: f64,
    n: usize,
) -> f64 {
    (0..n)
        .map(|i| {
            let t = a + (b - a) * i as f64 / (n - 1) as f64;
            (sol.jet(t).x - refsol.state_at(t).unwrap().x).abs()
        })
        .fold(0.0, f64::max)
}

fn main() {
    let case = Case::PAPER;
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map(String::as_str).unwrap_or("refine");
    let count: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(16);
    let prob = oham_reference::Problem::new(case, 0.0, 10.0).unwrap();
    let refsol = oham_reference::Dop853::new(1e-12, 1e-14)
        .unwrap()
        .solve(&prob)
        .unwrap();
    let mu = case.params().mu();
    if mode == "printed" {
        struct Printed {
            a: Eq40,
            st: oham_ansatz::InitialState,
        }
        impl Candidate for Printed {
            fn jet(&self, t: f64) -> oham_model::Jet {
                self.a.eval(&self.st, &PRINTED_STEP1, t).unwrap()
            }
        }
        let a = Eq40::new(mu).unwrap();
        for v in [0.0, 0.1] {
            let c = Printed {
                a,
                st: oham_ansatz::InitialState { x0: 5.0, v0: v },
            };
            for (pn, nn) in [(16, 8), (64, 16), (256, 16)] {
                let q = Quadrature::new(pn, nn).unwrap();
                println!(
                    "v0={v} quad {pn}x{nn}: J = {:.6e}",
                    cost_of_candidate(case.params(), &c, 0.0, 3.5, &q, SgnRule::Exact)
                );
            }
            let mut e: f64 = 0.0;
            for i in 0..2001 {
                let t = 3.5 * i as f64 / 2000.0;
                e = e.max((c.jet(t).x - refsol.state_at(t).unwrap().x).abs());
            }
            println!(
                "v0={v}: max err on [0,3.5] = {e:.4e}, x(3.5) = {:.10}",
                c.jet(3.5).x
            );
        }
        return;
    }
    if mode == "local" {
        // LM from the printed step-1 parameters only (no multistart), exact and Fourier sgn.
        let a = Eq40::new(mu).unwrap();
        for sgn in [SgnRule::Exact, SgnRule::Fourier(5), SgnRule::Fourier(20)] {
            let su = SegmentSetup {
                params: *case.params(),
                start: oham_ansatz::InitialState { x0: 5.0, v0: 0.1 },
                y0: 0.0,
                length: 3.5,
                quadrature: Quadrature::default(),
                sgn,
                criterion: Criterion::LeastSquares,
                fourier_omega: None,
                forcing: oham_model::Forcing::none(),
                t_start: 0.0,
            };
            let pr = SegmentProblem::new(su, &a).unwrap();
            let f = fit_local(
                &pr,
                &PRINTED_STEP1,
                &LocalSettings {
                    max_iters: 2000,
                    ..LocalSettings::default()
                },
            )
            .unwrap();
            let st = oham_ansatz::InitialState { x0: 5.0, v0: 0.1 };
            let mut e: f64 = 0.0;
            for i in 0..2001 {
                let t = 3.5 * i as f64 / 2000.0;
                e = e.max(
                    (a.eval(&st, &f.params, t).unwrap().x - refsol.state_at(t).unwrap().x).abs(),
                );
            }
            println!(
                "{sgn:?}: start crit J {:.4e} -> {:.4e} (exact-sgn J {:.4e}) {:?} it={} err={e:.3e} params={:?}",
                f.start_cost,
                f.criterion_cost,
                pr.cost_at_params(&f.params),
                f.termination,
                f.stats.iterations,
                f.params
            );
        }
        return;
    }
    let t = Instant::now();
    let sol = match mode {
        "lsb" | "collocb" | "galerkinb" => {
            let mut s = FitSettings::default();
            s.multistart.count = count;
            s.criterion = match mode {
                "collocb" => Criterion::Collocation,
                "galerkinb" => Criterion::Galerkin,
                _ => Criterion::LeastSquares,
            };
            paper_mode(&case, &PUBLISHED, PaperVariant::OmegaFree, &s).unwrap()
        }
        "galfromls" => {
            let a = Eq40::new(mu).unwrap();
            let mut s = FitSettings::default();
            s.multistart.count = count;
            let aa: Arc<dyn Ansatz> = Arc::new(a);
            let sol = fit_breakpoints(&case, &[0.0, 0.00077, 0.2], aa, &s).unwrap();
            let seg = &sol.segments()[1];
            for crit in [Criterion::Galerkin, Criterion::Collocation] {
                let su = SegmentSetup {
                    params: *case.params(),
                    start: seg.initial_state(),
                    y0: seg.y0(),
                    length: 0.2 - 0.00077,
                    quadrature: Quadrature::default(),
                    sgn: SgnRule::Exact,
                    criterion: crit,
                    fourier_omega: None,
                    forcing: oham_model::Forcing::none(),
                    t_start: 0.0,
                };
                let pr = SegmentProblem::new(su, &a).unwrap();
                let f = fit_local(&pr, seg.params(), &LocalSettings::default()).unwrap();
                println!(
                    "{crit:?} from LS (J {:.3e}): crit {:.3e} -> {:.3e}, J -> {:.3e}, {:?}",
                    seg.cost(),
                    f.start_cost,
                    f.criterion_cost,
                    pr.cost_at_params(&f.params),
                    f.termination
                );
            }
            return;
        }
        "crit1" => {
            for crit in [
                Criterion::LeastSquares,
                Criterion::Collocation,
                Criterion::Galerkin,
            ] {
                let mut s = FitSettings::default();
                s.multistart.count = count;
                s.criterion = crit;
                s.seed_from_least_squares = std::env::var("SEED").is_ok();
                let a: Arc<dyn Ansatz> = Arc::new(Eq40::new(mu).unwrap());
                let sol = fit_breakpoints(&case, &[0.0, 0.00077, 0.2, 0.4, 0.7353], a, &s).unwrap();
                for seg in sol.segments() {
                    println!(
                        "{crit:?} {:?} J={:.3e} crit={:.3e} {:?} err={:.2e}",
                        seg.interval(),
                        seg.cost(),
                        seg.criterion_cost(),
                        seg.termination(),
                        max_err(&sol, &refsol, seg.interval().0, seg.interval().1, 201)
                    );
                }
            }
            return;
        }
        "fourier" => {
            let mut s = FitSettings::default();
            s.multistart.count = count;
            s.sgn = SgnRule::Fourier(5);
            paper_mode(&case, &PUBLISHED, PaperVariant::OmegaFree, &s).unwrap()
        }
        "paper" | "paperfixed" => {
            let mut s = FitSettings::default();
            s.multistart.count = count;
            if let Ok(v) = std::env::var("DAMPING0") {
                s.local.damping0 = v.parse().unwrap();
            }
            if let Ok(v) = std::env::var("GEO") {
                s.local.geodesic = v == "1";
            }
            let v = if mode == "paper" {
                PaperVariant::OmegaFree
            } else {
                PaperVariant::OmegaFixedFirst(1.17)
            };
            paper_mode(&case, &PUBLISHED, v, &s).unwrap()
        }
        "exp" => {
            let mut s = RefineSettings::default();
            s.fit.multistart.count = count;
            refine(
                &case,
                0.0,
                10.0,
                Arc::new(ExpBasis::new(3, mu).unwrap()),
                &s,
            )
            .unwrap()
        }
        crit => {
            let mut s = RefineSettings::default();
            s.fit.multistart.count = count;
            if let Ok(v) = std::env::var("TOL") {
                s.tol_per_length = v.parse().unwrap();
            }
            if let Ok(v) = std::env::var("DAMPING0") {
                s.fit.local.damping0 = v.parse().unwrap();
            }
            if let Ok(v) = std::env::var("GEO") {
                s.fit.local.geodesic = v == "1";
            }
            if let Ok(v) = std::env::var("ITERS") {
                s.fit.local.max_iters = v.parse().unwrap();
            }
            if let Ok(v) = std::env::var("MAXLEN") {
                s.max_length = v.parse().unwrap();
            }
            if let Ok(v) = std::env::var("WARM") {
                s.warm_accept = v.parse().unwrap();
            }
            if let Ok(v) = std::env::var("GROWTH") {
                s.growth = v.parse().unwrap();
            }
            if let Ok(v) = std::env::var("PASSES") {
                s.snap_passes = v.parse().unwrap();
            }
            if let Ok(v) = std::env::var("QUAD") {
                let (a, b) = v.split_once('x').unwrap();
                s.fit.quadrature = Quadrature::new(a.parse().unwrap(), b.parse().unwrap()).unwrap();
            }
            s.fit.seed_from_least_squares = std::env::var("SEED").is_ok();
            s.fit.criterion = match crit {
                "colloc" => Criterion::Collocation,
                "galerkin" => Criterion::Galerkin,
                _ => Criterion::LeastSquares,
            };
            let a: Arc<dyn Ansatz> = Arc::new(Eq40::new(mu).unwrap());
            refine(&case, 0.0, 10.0, a, &s).unwrap()
        }
    };
    let el = t.elapsed().as_secs_f64();
    for seg in sol.segments() {
        let (a, b) = seg.interval();
        println!(
            "[{a:.5}, {b:.5}] J={:.3e} J/L={:.2e} {:?} start#{} it={} err={:.2e} params={:?}",
            seg.cost(),
            seg.cost() / (b - a),
            seg.termination(),
            seg.best_start(),
            seg.stats().iterations,
            max_err(&sol, &refsol, a, b, 201),
            seg.params()
                .iter()
                .map(|v| format!("{v:.6}"))
                .collect::<Vec<_>>()
        );
    }
    let per: Vec<String> = (0..10)
        .map(|k| {
            format!(
                "{:.1e}",
                max_err(&sol, &refsol, k as f64, k as f64 + 1.0, 201)
            )
        })
        .collect();
    println!("max err per unit interval: {}", per.join(" "));
    if let Ok(v) = std::env::var("GROWTHINFO") {
        println!("{v}");
    }
    println!(
        "segments={} fits={} total J={:.3e} max err={:.3e} time={el:.2}s",
        sol.segments().len(),
        sol.fits(),
        sol.total_cost(),
        max_err(&sol, &refsol, 0.0, 10.0, 2001)
    );
}

#[allow(dead_code)]
pub fn printed_cost() {}

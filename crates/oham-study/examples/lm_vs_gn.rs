//! The project's Levenberg–Marquardt solver against argmin's plain `GaussNewton` on the paper's
//! step-1 least-squares problem (`[0, 3.5]`, eq. (40), ω free, default quadrature), from the
//! printed parameters and from a generic start (C's 0, λ = 0.3, ω = 2); then the step-1
//! multistart with default settings.
//!
//! `cargo run --release -p oham-study --example lm_vs_gn`
#![allow(clippy::print_stdout)]
#![allow(missing_docs)]
use argmin::core::{Error, Executor, Jacobian, Operator};
use argmin::solver::gaussnewton::GaussNewton;
use nalgebra::{DMatrix, DVector};
use oham_ansatz::Ansatz;
use oham_model::Case;
use oham_optim::*;

struct Gn<'p, 'a>(&'p SegmentProblem<'a>);

impl Operator for Gn<'_, '_> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, u: &DVector<f64>) -> Result<DVector<f64>, Error> {
        let mut r = DVector::zeros(self.0.n_residuals());
        if self.0.residuals(u.as_slice(), r.as_mut_slice()) {
            Ok(r)
        } else {
            Err(Error::msg("refused"))
        }
    }
}

impl Jacobian for Gn<'_, '_> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, u: &DVector<f64>) -> Result<DMatrix<f64>, Error> {
        let (m, n) = (self.0.n_residuals(), self.0.n_params());
        let mut j = vec![0.0; m * n];
        if self.0.jacobian(u.as_slice(), &mut j) {
            Ok(DMatrix::from_column_slice(m, n, &j))
        } else {
            Err(Error::msg("refused"))
        }
    }
}

fn main() {
    let case = Case::PAPER;
    // The paper's data, from the project's one copy of it.
    let paper = oham_study::published::Published::paper().unwrap();
    let printed: [f64; 9] = paper.printed_step1(true).unwrap().try_into().unwrap();
    let (ansatz, setup) =
        oham_study::paper::step1_setup(&case, &paper, FitSettings::default().quadrature).unwrap();
    let problem = SegmentProblem::new(setup, &ansatz).unwrap();
    let mut lm = LocalSettings::default();
    if let Ok(v) = std::env::var("ITERS") {
        lm.max_iters = v.parse().unwrap();
    }
    if let Ok(v) = std::env::var("DAMPING0") {
        lm.damping0 = v.parse().unwrap();
    }
    if let Ok(v) = std::env::var("GEO") {
        lm.geodesic = v == "1";
    }
    let generic = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.3, 2.0];
    for (label, p0) in [("paper", printed), ("generic", generic)] {
        let t = std::time::Instant::now();
        let f = fit_local(&problem, &p0, &lm).unwrap();
        println!(
            "{label}: LM J {:.4e} -> {:.6e}, it={} acc={} {:?} ({:.1} ms) p={:?}",
            f.start_cost,
            f.criterion_cost,
            f.stats.iterations,
            f.stats.accepted,
            f.termination,
            t.elapsed().as_secs_f64() * 1e3,
            f.params
                .iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
        );
        // Scaled gradient (MINPACK's measure) at the LM's end point: is it stationary?
        let g = Gn(&problem);
        let uf = DVector::from_vec(problem.to_internal(&f.params));
        if let (Ok(r), Ok(j)) = (g.apply(&uf), g.jacobian(&uf)) {
            let gm = (0..j.ncols())
                .map(|k| (j.column(k).dot(&r) / (j.column(k).norm() * r.norm())).abs())
                .fold(0.0, f64::max);
            println!(
                "{label}: LM end point: scaled gradient {gm:.2e}, |J^T r| {:.2e}",
                (j.transpose() * &r).norm()
            );
        }
        let u0 = DVector::from_vec(problem.to_internal(&p0));
        if std::env::var("GNTRACE").is_ok() {
            let g = Gn(&problem);
            let mut u = u0.clone();
            for it in 0..60 {
                let Ok(r) = g.apply(&u) else {
                    println!("gn {it}: refused");
                    break;
                };
                let j = g.jacobian(&u).unwrap();
                let d = j.clone().svd(true, true).solve(&(-&r), 1e-14).unwrap();
                println!(
                    "gn {it}: J {:.6e} |d| {:.3e} lam {:.4} om {:.4}",
                    r.norm_squared(),
                    d.norm(),
                    u[7].exp(),
                    u[8].exp()
                );
                u += d;
            }
        }
        let t = std::time::Instant::now();
        match Executor::new(Gn(&problem), GaussNewton::<f64>::new())
            .configure(|s| s.param(u0).max_iters(lm.max_iters))
            .run()
        {
            Ok(r) => println!(
                "{label}: GN J -> {:.6e}, it={} {} ({:.1} ms) p={:?}",
                r.state.best_cost * r.state.best_cost,
                r.state.iter,
                r.state.termination_status,
                t.elapsed().as_secs_f64() * 1e3,
                problem
                    .to_params(r.state.best_param.as_ref().unwrap().as_slice())
                    .iter()
                    .map(|v| format!("{v:.4}"))
                    .collect::<Vec<_>>()
            ),
            Err(e) => println!("{label}: GN failed: {e}"),
        }
    }
    if std::env::args().any(|a| a == "multi") {
        let kinds: Vec<_> = (0..9).map(|i| ansatz.param_kind(i)).collect();
        let starts = Multistart::default().starts(&kinds, &printed, 5.0);
        let t = std::time::Instant::now();
        let m = multistart(&problem, &starts, &lm).unwrap();
        let mut costs = m.costs.clone();
        costs.sort_by(f64::total_cmp);
        println!(
            "multistart {} starts: best J {:.6e} (start #{}), {} iterations in all ({:.2} s); sorted J: {}",
            starts.len(),
            m.best.criterion_cost,
            m.best_index,
            m.stats.iterations,
            t.elapsed().as_secs_f64(),
            costs
                .iter()
                .map(|c| format!("{c:.4e}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
}

//! Exploration: paper mode and refined mode on the paper's case, errors vs DOP853.
#![allow(clippy::print_stdout)]
#![allow(missing_docs)]
use oham_ansatz::{Ansatz, Eq40};
use oham_model::{Candidate, Case};
use oham_optim::*;
use std::sync::Arc;
use std::time::Instant;

fn max_err(sol: &PiecewiseSolution, refsol: &oham_reference::Solution, a: f64, b: f64, n: usize) -> f64 {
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
    let refsol = oham_reference::Dop853::new(1e-12, 1e-14).unwrap().solve(&prob).unwrap();
    let mu = case.params().mu();
    let t = Instant::now();
    let sol = match mode {
        "paper" | "paperfixed" => {
            let mut s = FitSettings::default();
            s.multistart.count = count;
            let v = if mode == "paper" { PaperVariant::OmegaFree } else { PaperVariant::OmegaFixedFirst(1.17) };
            paper_mode(&case, v, &s).unwrap()
        }
        "exp" => {
            let mut s = RefineSettings::default();
            s.fit.multistart.count = count;
            refine(&case, 0.0, 10.0, Arc::new(ExpBasis::new(3, mu).unwrap()), &s).unwrap()
        }
        crit => {
            let mut s = RefineSettings::default();
            s.fit.multistart.count = count;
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
            seg.params().iter().map(|v| format!("{v:.6}")).collect::<Vec<_>>()
        );
    }
    println!(
        "segments={} fits={} total J={:.3e} max err={:.3e} time={el:.2}s",
        sol.segments().len(),
        sol.fits(),
        sol.total_cost(),
        max_err(&sol, &refsol, 0.0, 10.0, 2001)
    );
}

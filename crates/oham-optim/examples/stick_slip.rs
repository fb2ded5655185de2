//! Refined OHAM through stick and slip on any damper: `cargo run --release -p oham-optim --example stick_slip -- c mu alpha beta f0 A v0 T` (optional `TOL=1e-8`); prints the pieces and the approximation's events.
#![allow(missing_docs, clippy::print_stdout)]
use oham_ansatz::Eq40;
use oham_model::{Params, State};
use oham_optim::*;
use std::ops::ControlFlow;
use std::sync::Arc;
fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().unwrap())
        .collect();
    let p = Params::new(args[0], args[1], args[2], args[3], args[4]).unwrap();
    let a = Arc::new(Eq40::new(p.mu()).unwrap());
    let tol = std::env::var("TOL")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1e-5);
    let out = refine_observed(
        &p,
        0.0,
        State::new(args[5], args[6], 0.0),
        args[7],
        a,
        &RefineSettings {
            tol_per_length: tol,
            ..RefineSettings::default()
        },
        &mut |_| ControlFlow::Continue(()),
    );
    println!("{:?}", out.error);
    if let Some(sol) = out.solution {
        for pc in sol.pieces() {
            match pc {
                Piece::Ansatz(s) => {
                    let (a, b) = s.interval();
                    let st = s.start();
                    println!(
                        "A [{a:.6}, {b:.6}] J/L {:.2e} start ({:.4e}, {:.4e}) end v {:.3e}",
                        s.cost() / (b - a),
                        st.x0,
                        st.v0,
                        sol.eval(b).unwrap().dx
                    )
                }
                Piece::Stuck(s) => println!("S {:?}", s.interval()),
            }
        }
        println!("{:?}", sol.events());
    }
}

//! Refined OHAM through stick and slip on any damper: `cargo run --release -p oham-optim --example stick_slip -- c mu alpha beta f0 A v0 T` (optional `TOL=1e-8`); prints the pieces, the approximation's events, the reference's (DOP853 at 1e-12) and the max error on 4001 points.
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
                    let st = s.initial_state();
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
        let problem =
            oham_reference::Problem::from_state(p, State::new(args[5], args[6], 0.0), 0.0, args[7])
                .unwrap();
        let r = oham_reference::Dop853::new(1e-12, 1e-12)
            .unwrap()
            .solve(&problem)
            .unwrap();
        // A stop's time is as uncertain as the velocity divided by the deceleration there:
        // δt ≈ δv / |x''(t⁻)|, with δv the approximation's velocity error before the stop.
        println!(
            "event (OHAM/reference)  OHAM t  reference t  difference  |x''| before  max|δv| before  δv/|x''|"
        );
        for (a, b) in sol.events().iter().zip(r.events()) {
            let before = (b.t - 1e-6).max(0.0);
            let sb = r.state_at(before).unwrap();
            let f = sb.x + p.alpha() * sb.x.powi(3) + p.f0() + 2.0 * p.c() * sb.y;
            let acc = (-f - p.beta() * sb.v.signum()).abs();
            let dv = (0..=200)
                .map(|i| {
                    let t = (b.t - 0.5 + 0.5 * f64::from(i) / 200.0).clamp(0.0, sol.interval().1);
                    (sol.eval(t).unwrap().dx - r.state_at(t).unwrap().v).abs()
                })
                .fold(0.0, f64::max);
            println!(
                "{:?}/{:?} {:.6} {:.6} {:.2e} {:.2e} {:.2e} {:.2e}",
                a.kind,
                b.kind,
                a.t,
                b.t,
                a.t - b.t,
                acc,
                dv,
                dv / acc
            );
        }
        println!("{} vs {} events", sol.events().len(), r.events().len());
        let err = (0..=4000)
            .map(|i| {
                let t = sol.interval().1 * f64::from(i) / 4000.0;
                (sol.eval(t).unwrap().x - r.state_at(t).unwrap().x).abs()
            })
            .fold(0.0, f64::max);
        println!(
            "max error {err:.3e}, {} pieces, {} fits",
            sol.pieces().len(),
            sol.fits()
        );
    }
}

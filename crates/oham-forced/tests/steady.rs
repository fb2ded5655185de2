//! Steady states (the linear oscillator's closed-form monodromy matrix `exp(A T)` is in
//! `tests/variational.rs`): Liouville's `det M = e^{−μT}` for the nonlinear smooth case, the transient's
//! period-to-period steady state against shooting, a stick–slip orbit, and a fold passed by
//! continuation.

#![allow(clippy::needless_range_loop, reason = "3 × 3 matrices read as M[i][j]")]

use std::f64::consts::PI;

use oham_forced::{
    ContinuationSettings, ForcedSystem, Response, ShootSettings, continue_response, settle, shoot,
};
use oham_model::{Params, State};

#[test]
fn nonlinear_multipliers_obey_liouville() {
    // Duffing spring with memory, no friction: the flow's divergence is −μ everywhere, so
    // det M = Π λ_i = e^{−μT} (Liouville), and the orbit is a fixed point of the map.
    let mu = 0.8;
    let params = Params::new(0.1, mu, 1.0, 0.0, 0.0).unwrap();
    let sys = ForcedSystem::new(params, 0.3, 0.0, 1e-12).unwrap();
    let omega = 1.1;
    let tr = settle(&sys, omega, State::default(), 400, 1e-6).unwrap();
    assert_eq!(tr.response, Response::Periodic);
    let sh = shoot(&sys, omega, tr.state, &ShootSettings::default()).unwrap();
    assert!(sh.residual <= 1e-10, "{}", sh.residual);
    let prod: f64 = {
        let m = &sh.monodromy;
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let want = (-mu * 2.0 * PI / omega).exp();
    assert!(
        (prod - want).abs() <= 1e-5 * want.max(1e-3),
        "{prod} vs {want}"
    );
    // The transient's steady state agrees with the shooting's to its stated test.
    let d = (tr.state.x - sh.state.x)
        .abs()
        .max((tr.state.v - sh.state.v).abs());
    assert!(d <= 1e-4, "{d}");
}

#[test]
fn stick_slip_orbit_by_shooting() {
    // Friction strong enough to stick every cycle at low frequency.
    let params = Params::new(0.2, 0.5, 0.0, 0.5, 0.0).unwrap();
    let sys = ForcedSystem::new(params, 0.8, 0.0, 1e-12).unwrap();
    let omega = 0.5;
    let tr = settle(&sys, omega, State::default(), 200, 1e-9).unwrap();
    assert_eq!(tr.response, Response::Periodic);
    let sh = shoot(&sys, omega, tr.state, &ShootSettings::default()).unwrap();
    assert!(sh.residual <= 1e-10);
    assert!(sh.stable);
    let m = sys.measures(omega, sh.state).unwrap();
    assert!(m.stuck_fraction > 0.05 && m.stuck_fraction < 0.95, "{m:?}");
    assert!((0.0..2.0 * PI).contains(&m.phase));
}

#[test]
fn continuation_passes_the_fold_of_a_stiff_cubic() {
    // Hardening Duffing with memory damping: the response bends right and folds.
    let params = Params::new(0.1, 5.0, 1.0, 0.0, 0.0).unwrap();
    let sys = ForcedSystem::new(params, 1.0, 0.0, 1e-10).unwrap();
    let mut set = ContinuationSettings::new(0.6, 3.6, 20).unwrap();
    set.shoot.tol = 1e-9;
    let start = settle(&sys, 0.6, State::default(), 400, 1e-8).unwrap();
    let curve = continue_response(&sys, &set, start.state, &mut |_, _| {}).unwrap();
    assert!(curve.complete);
    let pts = &curve.points;
    let turns: Vec<usize> = (0..pts.len()).filter(|&i| pts[i].turning_point).collect();
    assert_eq!(turns.len(), 2, "two folds");
    // Arclength order, both stable branches and the unstable one between the folds.
    assert!(pts.windows(2).all(|w| w[1].arclength > w[0].arclength));
    assert!(pts.iter().any(|p| p.branch == 0 && p.stable));
    assert!(pts.iter().any(|p| p.branch == 2 && p.stable));
    let middle: Vec<_> = pts.iter().filter(|p| p.branch == 1).collect();
    assert!(!middle.is_empty() && middle.iter().filter(|p| !p.stable).count() >= middle.len() / 2);
    assert!(pts.iter().all(|p| p.residual <= 1e-9));
    assert!(pts.last().unwrap().omega >= 3.4);
}

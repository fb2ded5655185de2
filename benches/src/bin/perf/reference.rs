//! Targets 3–5: the reference against `ode_solvers`, the ansatz's evaluation cost, refined
//! mode's variants.

use super::*;

/// `ode_solvers`' view of the system (x, v, y), sgn inline.
pub(crate) struct Peer(Params);

impl ode_solvers::System<f64, ode_solvers::Vector3<f64>> for Peer {
    fn system(&self, _t: f64, y: &ode_solvers::Vector3<f64>, dy: &mut ode_solvers::Vector3<f64>) {
        let p = &self.0;
        let (x, v, m) = (y[0], y[1], y[2]);
        dy[0] = v;
        dy[1] =
            -2.0 * p.c() * m - x - p.alpha() * x * x * x - p.beta() * oham_model::sgn(v) - p.f0();
        dy[2] = p.mu() * (v - m);
    }
}

pub(crate) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

pub(crate) fn reference_rows(reps: usize) -> Result<Vec<Value>, String> {
    let paper = Case::PAPER;
    let p = *paper.params();
    let smooth = Case::new(
        Params::new(p.c(), p.mu(), p.alpha(), 0.0, p.f0()).map_err(|e| e.to_string())?,
        paper.a(),
        paper.v0(),
    )
    .map_err(|e| e.to_string())?;
    let t_end = 10.0;
    let mut rows = Vec::new();
    for (label, case) in [("paper's case", paper), ("smooth, β = 0", smooth)] {
        let problem = Problem::new(case, 0.0, t_end).map_err(|e| e.to_string())?;
        let truth = Dop853::new(1e-14, 1e-14)
            .and_then(|d| d.solve(&problem))
            .map_err(|e| e.to_string())?
            .final_state()
            .x;
        for tol in [1e-6, 1e-9, 1e-12] {
            // Ours with dense output (the default) and without (like the peer's sparse output).
            let mut ours_runs = Vec::new();
            for dense in [true, false] {
                let ours = Dop853::new(tol, tol)
                    .map_err(|e| e.to_string())?
                    .dense_output(dense);
                let mut times = Vec::new();
                let mut x = f64::NAN;
                let mut stats = None;
                for _ in 0..reps {
                    let t = Instant::now();
                    let s = ours.solve(black_box(&problem)).map_err(|e| e.to_string())?;
                    times.push(t.elapsed().as_secs_f64());
                    x = s.final_state().x;
                    stats = Some(*s.stats());
                }
                ours_runs.push((median(times), x, stats.ok_or("no repetition")?));
            }
            let (a, x_ours, st_ours) = ours_runs[0];
            let (a_sparse, x_sparse, st_sparse) = ours_runs[1];
            let mut t_peer = Vec::new();
            let mut x_peer = f64::NAN;
            let mut steps_peer = 0;
            let (mut rejected_peer, mut rhs_peer) = (0, 0);
            for _ in 0..reps {
                let y0 = ode_solvers::Vector3::new(case.a(), case.v0(), 0.0);
                let mut s = ode_solvers::Dop853::from_param(
                    Peer(*case.params()),
                    0.0,
                    t_end,
                    t_end,
                    y0,
                    tol,
                    tol,
                    0.9,
                    0.0,
                    0.333,
                    6.0,
                    t_end,
                    0.0,
                    100_000,
                    1000,
                    ode_solvers::OutputType::Sparse,
                );
                let t = Instant::now();
                let st = s.integrate().map_err(|e| e.to_string())?;
                t_peer.push(t.elapsed().as_secs_f64());
                steps_peer = st.accepted_steps;
                rejected_peer = st.rejected_steps;
                rhs_peer = st.num_eval;
                x_peer = s.y_out().last().map_or(f64::NAN, |y| y[0]);
            }
            let b = median(t_peer);
            rows.push(json!({
                "case": label, "tol": tol,
                "ours_ms": a * 1e3, "ours_err": (x_ours - truth).abs(),
                "ours_sparse_ms": a_sparse * 1e3, "ours_sparse_err": (x_sparse - truth).abs(),
                "ours_sparse_rhs": st_sparse.rhs_evals, "sparse_speed_ratio": b / a_sparse,
                "peer_ms": b * 1e3, "peer_err": (x_peer - truth).abs(),
                "peer_steps": steps_peer, "peer_rejected": rejected_peer, "peer_rhs": rhs_peer,
                "ours_steps": st_ours.accepted, "ours_rejected": st_ours.rejected,
                "ours_rhs": st_ours.rhs_evals, "ours_restarts": st_ours.event_restarts,
                "speed_ratio": b / a,
            }));
        }
    }
    Ok(rows)
}

pub(crate) fn ansatz_ns() -> Result<(f64, f64), String> {
    let (a, _) = paper_step1();
    let st = InitialState { x0: 5.0, v0: 0.1 };
    let p = oham_benches::paper_step1_params();
    let n = 200_000;
    let mut g = vec![oham_model::Jet::default(); a.n_params()];
    let mut acc = 0.0;
    let mut out = [0.0; 2];
    for (k, grad) in [false, true].into_iter().enumerate() {
        let t = Instant::now();
        for i in 0..n {
            let s = 3.5 * (i % 1000) as f64 / 1000.0;
            let j = if grad {
                a.eval_grad(&st, black_box(&p), black_box(s), &mut g)
            } else {
                a.eval(&st, black_box(&p), black_box(s))
            }
            .map_err(|e| e.to_string())?;
            acc += j.memory;
        }
        out[k] = t.elapsed().as_secs_f64() * 1e9 / f64::from(n);
    }
    black_box(acc);
    Ok((out[0], out[1]))
}

pub(crate) fn refine_rows() -> Result<Vec<Value>, String> {
    let case = Case::PAPER;
    let t1 = 10.0;
    let reference = Dop853::new(1e-12, 1e-12)
        .and_then(|d| d.solve(&Problem::new(case, 0.0, t1)?))
        .map_err(|e| e.to_string())?;
    let mu = case.params().mu();
    let eq40: Arc<dyn Ansatz> = Arc::new(Eq40::new(mu).map_err(|e| e.to_string())?);
    let grid: Arc<dyn Ansatz> = Arc::new(
        oham_ansatz::AnsatzBuilder::new(mu)
            .grid(2, &[1.0], &[1, 2, 3])
            .build()
            .map_err(|e| e.to_string())?,
    );
    let mut rows = Vec::new();
    for (label, ansatz, tol) in [
        ("eq. (40), J/L ≤ 1e-7 (the reproduction's)", eq40, 1e-7),
        (
            "grid d2 h1,2,3, J/L ≤ 1e-11 (the tool's defaults)",
            grid,
            1e-11,
        ),
    ] {
        for (warm, margin, method) in [
            (0.0, 0.0, Method::LevenbergMarquardt),
            (1.0, 0.0, Method::LevenbergMarquardt),
            (0.0, 0.5, Method::LevenbergMarquardt),
            (0.0, 0.0, Method::TrustRegion),
            (0.0, 0.5, Method::TrustRegion),
        ] {
            let mut s = RefineSettings {
                tol_per_length: tol,
                warm_accept: warm,
                target_margin: margin,
                ..RefineSettings::default()
            };
            s.fit.local.method = method;
            let t = Instant::now();
            let state = oham_model::State::new(case.a(), case.v0(), 0.0);
            let sol = refine_from(case.params(), 0.0, state, t1, Arc::clone(&ansatz), &s)
                .map_err(|e| e.to_string())?;
            let secs = t.elapsed().as_secs_f64();
            let err = oham::reference::Score::against(
                |t| Ok::<_, oham::Error>(sol.eval(t)?.x),
                &reference,
                oham::reference::uniform_grid(0.0, t1, 4000),
            )
            .map_err(|e| e.to_string())?
            .max_abs;
            rows.push(json!({
                "setting": label, "warm_accept": warm, "target_margin": margin,
                "method": method.name(), "seconds": secs,
                "pieces": sol.pieces().len(), "fits": sol.fits(), "max_error": err,
            }));
        }
    }
    Ok(rows)
}

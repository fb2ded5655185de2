//! The variational monodromy matrix (system (29)'s variational equations with saltation
//! matrices at the events) against the finite-difference matrix of the period map, the
//! linear oscillator's closed form `exp(A T)`, and Liouville's formula with saltations.
//!
//! **The finite-difference matrix's error** (`oham_forced::monodromy`, central differences
//! with `h_j = fd_step (1 + |s_j|)`): `M_fd = M + C h² + N/h`, where `N/h` is the reference's
//! solve-to-solve noise divided by the step — at most `tol_ref (1 + ‖P‖∞)` per solve, so
//! `|N/h| ≤ tol_ref (1 + ‖P‖∞) / h_j` — and the truncation `C h²` is estimated by Richardson:
//! `M_fd(2h) − M_fd(h) = 3 C h² + O(N/h)`. The tolerance of an entry is
//! `2 tol_ref (1 + ‖P‖∞) / h_j` plus the workspace's central-difference error
//! (`oham_testkit::central_difference_error`: `|M_fd(2h) − M_fd(h)|` and the rounding
//! `8ε ‖P‖∞ / h`) — ≈ 2e-6 at `tol_ref = 1e-12`, `h = 1e-6`. The variational matrix's own error is far below (the Gauss–Legendre
//! integration is at rounding level: the crate's unit test halves its step; the state it is
//! evaluated on is the dense output, accurate to the reference tolerance), so the bound is
//! the finite differences' — and a wrong saltation (an `O(φ(0)/|v'|)` change of a column)
//! or a missing end-time term in `∂P/∂Ω` is `O(10⁻²)` or more, far outside it.
//!
//! **Multipliers.** For matrices `A`, `B` of order `n` the eigenvalues can be matched with
//! `|λ_i − μ_π(i)| ≤ 4·2^{−1/n} (‖A‖₂ + ‖B‖₂)^{1−1/n} ‖A − B‖₂^{1/n}` (Bhatia, Elsner &
//! Krause 1990; no condition numbers), and sorting moduli is 1-Lipschitz, so the moduli by
//! size differ by at most that, with `‖·‖₂ ≤ ‖·‖_F` and the measured `‖M_var − M_fd‖_F`.

use std::f64::consts::PI;

use oham_forced::{
    ContinuationSettings, ForcedError, ForcedSystem, MonodromyMethod, ShootSettings,
    continue_response, floquet, monodromy, settle, shoot, variational_monodromy,
};
use oham_model::{EventKind, Params, State, system::rhs_forced};

type Mat = [[f64; 3]; 3];

const TOL_REF: f64 = 1e-12;
const FD_STEP: f64 = 1e-6;

/// `exp(A t)` by scaling and squaring with a 30-term Taylor series (error ≪ 1e-14 here).
fn expm(a: Mat, t: f64) -> Mat {
    let norm = a.iter().flatten().fold(0.0_f64, |m, v| m.max(v.abs())) * t;
    let k = (norm.max(1.0).log2().ceil() as i32 + 4).max(0);
    let h = t / 2f64.powi(k);
    let ah = a.map(|r| r.map(|v| v * h));
    let mut term: Mat =
        std::array::from_fn(|i| std::array::from_fn(|j| f64::from(u8::from(i == j))));
    let mut sum = term;
    for n in 1..30 {
        term = mul(&term, &ah).map(|r| r.map(|v| v / f64::from(n)));
        sum = std::array::from_fn(|i| std::array::from_fn(|j| sum[i][j] + term[i][j]));
    }
    for _ in 0..k {
        sum = mul(&sum, &sum);
    }
    sum
}

fn mul(x: &Mat, y: &Mat) -> Mat {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|l| x[i][l] * y[l][j]).sum()))
}

fn det(m: &Mat) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

fn frobenius(m: &Mat) -> f64 {
    m.iter().flatten().map(|v| v * v).sum::<f64>().sqrt()
}

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

/// The variational matrix against the finite differences at `s`, every entry within the
/// bound of the module docs, the multipliers within the matching bound; the variational
/// matrix. (Measured: `max |M_var − M_fd|` 2e-10 to 6.5e-10, `∂P/∂Ω` 1e-10 to 7e-10, the
/// moduli 3e-10 to 3e-9, on every case here.)
fn compare(sys: &ForcedSystem, omega: f64, s: State) -> Mat {
    let var = variational_monodromy(sys, omega, s).unwrap();
    let (fd, fd_w) = monodromy(sys, omega, s, FD_STEP, true).unwrap();
    let (fd2, fd2_w) = monodromy(sys, omega, s, 2.0 * FD_STEP, true).unwrap();
    let p_norm = max_abs(var.end.to_array());
    let base = s.to_array();
    let noise = |h: f64| 2.0 * sys.tol() * (1.0 + p_norm) / h;
    for i in 0..3 {
        for (j, sj) in base.iter().enumerate() {
            let h = FD_STEP * (1.0 + sj.abs());
            let bound =
                noise(h) + oham_testkit::central_difference_error(fd[i][j], fd2[i][j], p_norm, h);
            let d = (var.matrix[i][j] - fd[i][j]).abs();
            assert!(
                d <= bound,
                "M[{i}][{j}]: variational {} vs FD {} (|d| = {d:e} > {bound:e})",
                var.matrix[i][j],
                fd[i][j]
            );
        }
        let h = FD_STEP * (1.0 + omega);
        let bound = noise(h) + oham_testkit::central_difference_error(fd_w[i], fd2_w[i], p_norm, h);
        let d = (var.d_omega[i] - fd_w[i]).abs();
        assert!(
            d <= bound,
            "∂P/∂Ω[{i}]: variational {} vs FD {} (|d| = {d:e} > {bound:e})",
            var.d_omega[i],
            fd_w[i]
        );
    }
    let diff: Mat = std::array::from_fn(|i| std::array::from_fn(|j| var.matrix[i][j] - fd[i][j]));
    let (lv, _) = floquet(&var.matrix);
    let (lf, _) = floquet(&fd);
    let dist = 4.0
        * 2f64.powf(-1.0 / 3.0)
        * (frobenius(&var.matrix) + frobenius(&fd)).powf(2.0 / 3.0)
        * frobenius(&diff).powf(1.0 / 3.0);
    let moduli = max_abs(lv.iter().zip(&lf).map(|(a, b)| a.modulus() - b.modulus()));
    assert!(
        moduli <= dist,
        "multiplier moduli differ by {moduli:e} > {dist:e}"
    );
    var.matrix
}

/// The multipliers' moduli (by size) of `a` and `b` differ by at most the matching bound
/// `4·2^{−1/3} (‖a‖ + ‖b‖)^{2/3} ‖a − b‖^{1/3}` (module docs).
fn assert_moduli_match(a: &Mat, b: &Mat) {
    let diff: Mat = std::array::from_fn(|i| std::array::from_fn(|j| a[i][j] - b[i][j]));
    let dist = 4.0
        * 2f64.powf(-1.0 / 3.0)
        * (frobenius(a) + frobenius(b)).powf(2.0 / 3.0)
        * frobenius(&diff).powf(1.0 / 3.0);
    let (la, _) = floquet(a);
    let (lb, _) = floquet(b);
    let moduli = max_abs(la.iter().zip(&lb).map(|(x, y)| x.modulus() - y.modulus()));
    assert!(
        moduli <= dist,
        "multiplier moduli differ by {moduli:e} > {dist:e}"
    );
}

/// The periodic state at `Ω` by the transient and shooting.
fn periodic(sys: &ForcedSystem, omega: f64) -> State {
    let tr = settle(sys, omega, State::default(), 400, 1e-8).unwrap();
    let sh = shoot(sys, omega, tr.state, &ShootSettings::default()).unwrap();
    assert!(sh.residual <= 1e-10, "{}", sh.residual);
    sh.state
}

fn kinds(sys: &ForcedSystem, omega: f64, s: State) -> Vec<EventKind> {
    let sol = sys.solve_periods(omega, s, 1).unwrap();
    sol.events().iter().map(|e| e.kind).collect()
}

#[test]
fn linear_oscillator_matrix_exponential_and_finite_differences() {
    // β = α = 0: the velocity zeros are reversals without a jump of the field (S = I), so
    // M = exp(A T) with x' = v, v' = −x − 2c y + F, y' = μ (v − y).
    let (c, mu) = (0.3, 0.5);
    let params = Params::new(c, mu, 0.0, 0.0, 0.0).unwrap();
    let sys = ForcedSystem::new(params, 0.4, 0.1, TOL_REF).unwrap();
    let omega = 1.3;
    let sh = shoot(&sys, omega, State::default(), &ShootSettings::default()).unwrap();
    assert!(sh.residual <= 1e-10);
    assert_eq!(sh.method, MonodromyMethod::Variational);
    assert!(sh.fallback.is_none());
    let a = [[0.0, 1.0, 0.0], [-1.0, 0.0, -2.0 * c], [0.0, mu, -mu]];
    let exact = expm(a, 2.0 * PI / omega);
    // J is the constant A: a Gauss–Legendre step of length h is the (4, 4) Padé approximant
    // of e^{hA}, local error ≤ 4e-8 ‖hA‖⁹ (the constant (4!)²/(8! 9!); the next term is
    // below ‖hA‖/20 of it), with n = ⌈‖hA‖∞⌉ such steps per reference step. Propagated to T,
    // the error is Σ_k ‖e^{A(T − t_{k+1})}‖ · err_k · ‖e^{A t_k}‖ (first order), plus
    // rounding, 10 ε per step.
    let err = max_abs((0..9).map(|k| sh.monodromy[k / 3][k % 3] - exact[k / 3][k % 3]));
    let sol = sys.solve_periods(omega, sh.state, 1).unwrap();
    let inf_norm = |m: &Mat| max_abs(m.iter().map(|r| r.iter().map(|v| v.abs()).sum::<f64>()));
    let l = inf_norm(&a);
    let period = 2.0 * PI / omega;
    let bp = sol.breakpoints();
    let bound: f64 = bp
        .windows(2)
        .map(|w| {
            let z = (w[1] - w[0]) * l;
            let n = z.ceil().max(1.0);
            let local = n * 4e-8 * (z / n).powi(9) + n * 10.0 * f64::EPSILON;
            inf_norm(&expm(a, period - w[1])) * local * inf_norm(&expm(a, w[0]))
        })
        .sum();
    assert!(err <= bound, "variational vs exp(AT): {err:e} > {bound:e}");
    let (_, stable) = floquet(&exact);
    assert!(stable && sh.stable);
    assert_moduli_match(&sh.monodromy, &exact);
    compare(&sys, omega, sh.state);
}

#[test]
fn stick_slip_every_cycle_variational_against_finite_differences() {
    // crates/oham/examples/forced_stick_slip.toml (c = 0.1, μ = 2, β = 0.3, F = 0.4 at
    // Ω = 0.6) and the shooting test's case (c = 0.2, μ = 0.5, β = 0.5, F = 0.8 at Ω = 0.5):
    // the periodic orbits stick twice a period (slip → stick: S = I − e_v e_vᵀ; stick piece
    // diag(1, 0, e^{−μΔ}); break-away: S = I).
    for (params, f, omega) in [
        (Params::new(0.1, 2.0, 0.0, 0.3, 0.0).unwrap(), 0.4, 0.6),
        (Params::new(0.2, 0.5, 0.0, 0.5, 0.0).unwrap(), 0.8, 0.5),
    ] {
        let sys = ForcedSystem::new(params, f, 0.0, TOL_REF).unwrap();
        let s = periodic(&sys, omega);
        let k = kinds(&sys, omega, s);
        let sticks = k.iter().filter(|&&e| e == EventKind::Stick).count();
        let slips = k.iter().filter(|&&e| e == EventKind::Slip).count();
        assert!(sticks >= 1 && slips >= 1, "{k:?}");
        let m_var = compare(&sys, omega, s);
        // A stick kills the velocity perturbation: the v row is 0 when T falls in a stick,
        // the matrix is singular (a multiplier 0) whenever the period contains one.
        assert!(det(&m_var).abs() <= 1e-14, "{}", det(&m_var));
    }
}

#[test]
fn reversals_without_stick_and_liouville_with_saltations() {
    // Coulomb friction under a forcing that never lets the mass stop (β = 0.05, F = 0.5,
    // Ω = 0.9): every velocity zero is a reversal, S = diag(1, a⁺/a⁻, 1). The slip field's
    // divergence is −μ − (c0 + φ')/m_e = −μ, so Liouville with saltations gives
    // det M = e^{−μT} Π a⁺/a⁻ over the reversals — the integration's accuracy, independent
    // of the finite differences. An error δM moves det M by tr(adj(M) δM) ≤ ‖M‖_F² ‖δM‖_F,
    // and the matrix is accurate to 1e-12 ‖M‖_F (the Gauss error is at rounding level, the
    // unit test halving its step): the tolerance is 1e-12 ‖M‖_F³ (det M is small beside
    // ‖M‖³: the stiff cubic's 7e-7 against 40).
    let mu = 2.0;
    let params = Params::new(0.1, mu, 0.0, 0.05, 0.0).unwrap();
    let sys = ForcedSystem::new(params, 0.5, 0.0, TOL_REF).unwrap();
    let omega = 0.9;
    let s = periodic(&sys, omega);
    let sol = sys.solve_periods(omega, s, 1).unwrap();
    let forcing = sys.forcing(omega).unwrap();
    let mut jumps = 1.0;
    for e in sol.events() {
        assert_eq!(e.kind, EventKind::Reversal, "{:?}", sol.events());
        let before = sol.mode_at(e.t).unwrap();
        let after = sol.mode_at(e.t.next_up()).unwrap();
        let a = |m| rhs_forced(&params, &forcing, m, e.t, &e.state).v;
        jumps *= a(after) / a(before);
    }
    assert!(sol.events().len() >= 2);
    let want = (-mu * 2.0 * PI / omega).exp() * jumps;
    let m_var = compare(&sys, omega, s);
    let got = det(&m_var);
    let tol = 1e-12 * frobenius(&m_var).powi(3);
    assert!((got - want).abs() <= tol, "det M = {got} vs {want}");
    assert!(
        (jumps - 1.0).abs() > 1e-2,
        "the saltations matter here: {jumps}"
    );

    // The stiff cubic (crates/oham/examples/forced_stiff_cubic.toml at Ω = 1.5): no friction,
    // det M = e^{−μT}.
    let mu = 5.0;
    let params = Params::new(0.1, mu, 1.0, 0.0, 0.0).unwrap();
    let sys = ForcedSystem::new(params, 1.0, 0.0, TOL_REF).unwrap();
    let omega = 1.5;
    let s = periodic(&sys, omega);
    let m_var = compare(&sys, omega, s);
    let want = (-mu * 2.0 * PI / omega).exp();
    let got = det(&m_var);
    let tol = 1e-12 * frobenius(&m_var).powi(3);
    assert!((got - want).abs() <= tol, "det M = {got} vs {want}");
}

#[test]
fn viscous_herschel_bulkley_and_added_mass() {
    // c0, a bounded friction slope (index m = 1/2: φ = β + k v², φ' = 2k|v|) and m_e ≠ 1
    // all enter J; compared at a state after a transient (periodic or not: the matrix is
    // defined at any state).
    let params = Params::new(0.1, 2.0, 0.5, 0.1, 0.0)
        .unwrap()
        .with_viscous(0.05)
        .unwrap()
        .with_herschel_bulkley(0.2, 0.5)
        .unwrap()
        .with_added_mass(0.3)
        .unwrap();
    let sys = ForcedSystem::new(params, 0.6, 0.3, TOL_REF).unwrap();
    let omega = 0.8;
    let tr = settle(&sys, omega, State::default(), 60, 1e-8).unwrap();
    compare(&sys, omega, tr.state);
}

#[test]
fn shooting_with_either_matrix_finds_the_same_orbit() {
    // The Newton matrix changes, the fixed point does not: both converge to ‖P(s) − s‖ ≤ 1e-10,
    // so the states differ by at most ‖(M − I)⁻¹‖ (2·1e-10); the reported matrices agree
    // within the finite differences' bound.
    let params = Params::new(0.1, 2.0, 0.0, 0.3, 0.0).unwrap();
    let sys = ForcedSystem::new(params, 0.4, 0.0, TOL_REF).unwrap();
    let omega = 0.6;
    let tr = settle(&sys, omega, State::default(), 400, 1e-6).unwrap();
    let var = shoot(&sys, omega, tr.state, &ShootSettings::default()).unwrap();
    let fd_set = ShootSettings {
        method: MonodromyMethod::FiniteDifference,
        ..ShootSettings::default()
    };
    let fd = shoot(&sys, omega, tr.state, &fd_set).unwrap();
    assert_eq!(var.method, MonodromyMethod::Variational);
    assert_eq!(fd.method, MonodromyMethod::FiniteDifference);
    let a: Mat = std::array::from_fn(|i| {
        std::array::from_fn(|j| var.monodromy[i][j] - f64::from(u8::from(i == j)))
    });
    // ‖(M − I)⁻¹‖∞ by the adjugate.
    let adj_norm = {
        let cof = |i: usize, j: usize| {
            let r: Vec<usize> = (0..3).filter(|&k| k != i).collect();
            let c: Vec<usize> = (0..3).filter(|&k| k != j).collect();
            a[r[0]][c[0]] * a[r[1]][c[1]] - a[r[0]][c[1]] * a[r[1]][c[0]]
        };
        (0..3)
            .map(|i| (0..3).map(|j| cof(j, i).abs()).sum::<f64>())
            .fold(0.0, f64::max)
            / det(&a).abs()
    };
    let ds = max_abs((0..3).map(|i| var.state.to_array()[i] - fd.state.to_array()[i]));
    assert!(
        ds <= adj_norm * (var.residual + fd.residual),
        "{ds:e}, {adj_norm}"
    );
    let dm = max_abs((0..9).map(|k| var.monodromy[k / 3][k % 3] - fd.monodromy[k / 3][k % 3]));
    assert!(dm <= 2e-6, "{dm:e}");
}

#[test]
fn an_unbounded_friction_slope_falls_back_to_finite_differences() {
    // Herschel–Bulkley with index m = 2: φ' = (k/2)|v|^{−1/2} is unbounded at every velocity
    // zero; the variational matrix is refused with the reason, shooting uses the FD one.
    let params = Params::new(0.1, 2.0, 0.0, 0.3, 0.0)
        .unwrap()
        .with_herschel_bulkley(0.1, 2.0)
        .unwrap();
    let sys = ForcedSystem::new(params, 0.4, 0.0, 1e-10).unwrap();
    let omega = 0.6;
    let err = variational_monodromy(&sys, omega, State::default()).unwrap_err();
    assert!(
        matches!(err, ForcedError::NotDifferentiable { field: "flow_index", value, .. } if value == 2.0),
        "{err:?}"
    );
    let tr = settle(&sys, omega, State::default(), 400, 1e-6).unwrap();
    let sh = shoot(&sys, omega, tr.state, &ShootSettings::default()).unwrap();
    assert_eq!(sh.method, MonodromyMethod::FiniteDifference);
    assert_eq!(sh.fallback, Some(err));
    assert!(sh.residual <= 1e-10);
}

#[test]
fn continuation_records_the_matrix_it_used() {
    // The stick–slip example over [0.5, 0.7]: every point's matrix variational; the same
    // curve with the finite differences has as many points with the same stability. A
    // Herschel–Bulkley law with m > 1 continues on the finite differences, each point
    // saying why.
    let params = Params::new(0.1, 2.0, 0.0, 0.3, 0.0).unwrap();
    let hb = params.with_herschel_bulkley(0.1, 2.0).unwrap();
    for (law, method) in [
        (params, MonodromyMethod::Variational),
        (hb, MonodromyMethod::FiniteDifference),
    ] {
        let sys = ForcedSystem::new(law, 0.4, 0.0, 1e-10).unwrap();
        let mut set = ContinuationSettings::new(0.5, 0.7, 4).unwrap();
        set.shoot.tol = 1e-9;
        let start = settle(&sys, 0.5, State::default(), 400, 1e-8)
            .unwrap()
            .state;
        let curve = continue_response(&sys, &set, start, &mut |_, _| {}).unwrap();
        assert!(curve.complete && curve.points.len() >= 4);
        for p in &curve.points {
            assert_eq!(p.method, method);
            let refused = matches!(
                p.fallback,
                Some(ForcedError::NotDifferentiable {
                    field: "flow_index",
                    ..
                })
            );
            assert_eq!(refused, method == MonodromyMethod::FiniteDifference);
        }
        if method == MonodromyMethod::Variational {
            set.shoot.method = MonodromyMethod::FiniteDifference;
            let fd = continue_response(&sys, &set, start, &mut |_, _| {}).unwrap();
            assert_eq!(fd.points.len(), curve.points.len());
            for (a, b) in fd.points.iter().zip(&curve.points) {
                assert_eq!(a.method, MonodromyMethod::FiniteDifference);
                assert_eq!(a.stable, b.stable);
            }
        }
    }
}

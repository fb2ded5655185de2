//! The forced reference against closed forms: the linear oscillator with memory (its transfer
//! function), Den Hartog's (1931) harmonically forced Coulomb + viscous oscillator without
//! stops, a constant force record (an offset `f0`), break-away times against an independent
//! event search, and zero forcing (today's free vibration, bit for bit).

use std::f64::consts::PI;

use oham_model::{Case, DamperLaw, Forcing, Params, State};
use oham_reference::{Dop853, EventKind, Problem, ReferenceError, Rk4, Solution};

const TOL: f64 = 1e-12;

fn dop(problem: &Problem) -> Solution {
    Dop853::new(TOL, TOL).unwrap().solve(problem).unwrap()
}

/// `(re, im)` complex arithmetic, enough for a transfer function.
#[derive(Clone, Copy)]
struct C(f64, f64);
impl C {
    fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    fn div(self, o: C) -> C {
        let d = o.0 * o.0 + o.1 * o.1;
        C(
            (self.0 * o.0 + self.1 * o.1) / d,
            (self.1 * o.0 - self.0 * o.1) / d,
        )
    }
    fn abs(self) -> f64 {
        self.0.hypot(self.1)
    }
    fn arg(self) -> f64 {
        self.1.atan2(self.0)
    }
}

/// The first harmonic `C = (2/T) ∫_{t0}^{t0+T} x(t) e^{−iΩ(t − t0)} dt` by the periodic
/// trapezoidal rule on `n` nodes.
fn first_harmonic(x: impl Fn(f64) -> f64, t0: f64, omega: f64, n: usize) -> C {
    let period = 2.0 * PI / omega;
    let (mut re, mut im) = (0.0, 0.0);
    for k in 0..n {
        let s = period * k as f64 / n as f64;
        let v = x(t0 + s);
        re += v * (omega * s).cos();
        im -= v * (omega * s).sin();
    }
    C(2.0 * re / n as f64, 2.0 * im / n as f64)
}

fn wrap(a: f64) -> f64 {
    a.rem_euclid(2.0 * PI)
}

/// Linear forced oscillator with memory (β = 0, α = 0): `x'' + 2c y + x = F cos(Ωt + φ)`,
/// `y' = μ(x' − y)`. With `y = μ/(μ + iΩ) · x'` in the steady state, the transfer function is
///
/// ```text
/// H(iΩ) = 1 / (1 − Ω² + 2c μ iΩ / (μ + iΩ))
/// ```
///
/// and the steady state `x = Re(F e^{iφ} H e^{iΩt})`. Started on it, the reference must stay
/// on it: pointwise to 1e-9 over 8 periods, and amplitude and phase within 1e-8.
#[test]
fn linear_memory_oscillator_follows_its_transfer_function() {
    let (c, mu) = (0.3, 0.5);
    let params = Params::new(c, mu, 0.0, 0.0, 0.0).unwrap();
    for (amp, omega, phi) in [(0.5, 1.3, 0.2), (1.0, 0.7, 0.0), (0.2, 2.5, -1.0_f64)] {
        let iw = C(0.0, omega);
        let mem = C(2.0 * c * mu, 0.0).mul(iw).div(C(mu, omega));
        let h = C(1.0, 0.0).div(C(1.0 - omega * omega + mem.0, mem.1));
        let x_c = C(amp * phi.cos(), amp * phi.sin()).mul(h);
        let v_c = iw.mul(x_c);
        let y_c = C(mu, 0.0).mul(v_c).div(C(mu, omega));
        let at = |z: C, t: f64| z.mul(C((omega * t).cos(), (omega * t).sin())).0;
        let period = 2.0 * PI / omega;
        let t_end = 8.0 * period;
        let problem = Problem::from_state(params, State::new(x_c.0, v_c.0, y_c.0), 0.0, t_end)
            .unwrap()
            .with_forcing(Forcing::harmonic(amp, omega, phi).unwrap());
        let sol = dop(&problem);
        for k in 0..=400 {
            let t = t_end * k as f64 / 400.0;
            let s = sol.state_at(t).unwrap();
            assert!((s.x - at(x_c, t)).abs() <= 1e-9, "x at {t}");
            assert!((s.y - at(y_c, t)).abs() <= 1e-9, "y at {t}");
        }
        // Amplitude and phase of the last period against |F H| and arg.
        let t0 = t_end - period;
        let got = first_harmonic(|t| sol.state_at(t).unwrap().x, t0, omega, 512);
        let got = got.mul(C((omega * t0).cos(), (omega * t0).sin()));
        assert!((got.abs() - amp * h.abs()).abs() <= 1e-8);
        let phase_got = wrap(phi - got.arg());
        let phase_exact = wrap(-h.arg());
        assert!(
            (phase_got - phase_exact).abs() <= 1e-8,
            "{phase_got} vs {phase_exact}"
        );
    }
}

/// Solve a small dense linear system (Gaussian elimination with partial pivoting).
fn solve4(mut a: [[f64; 4]; 4], mut b: [f64; 4]) -> [f64; 4] {
    for col in 0..4 {
        let piv = (col..4)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap();
        a.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..4 {
            let m = a[r][col] / a[col][col];
            let pivot_row = a[col];
            for (ark, ack) in a[r].iter_mut().zip(pivot_row).skip(col) {
                *ark -= m * ack;
            }
            b[r] -= m * b[col];
        }
    }
    let mut x = [0.0; 4];
    for r in (0..4).rev() {
        let s: f64 = (r + 1..4).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x
}

/// Den Hartog (1931), "Forced vibrations with combined Coulomb and viscous friction": the
/// steady state without stops of `x'' + c0 x' + x + β sgn x' = F cos(Ωt + ψ)`. On a half
/// period `[0, π/Ω]` from the velocity zero at `x = −X0` (moving up), `x` solves the linear
/// equation with forcing `F cos(Ωt + ψ) − β`:
///
/// ```text
/// x(t) = e^{−ζt}(A cos ω_d t + B sin ω_d t) + F|H| cos(Ωt + ψ − θ) − β,
/// H = |H| e^{−iθ} = 1/(1 − Ω² + i c0 Ω),  ζ = c0/2,  ω_d = √(1 − ζ²),
/// ```
///
/// and the half-wave symmetry `x(t + π/Ω) = −x(t)` gives `x(0) = −X0`, `x'(0) = 0`,
/// `x(π/Ω) = X0`, `x'(π/Ω) = 0`: four equations linear in `(A, B, X0, cos ψ, sin ψ)`, closed
/// by `cos²ψ + sin²ψ = 1` (a quadratic). Returns `(X0, ψ, x(t) on [0, 2π/Ω))`.
fn den_hartog(c0: f64, beta: f64, f: f64, omega: f64) -> (f64, f64, impl Fn(f64) -> f64) {
    let zeta = 0.5 * c0;
    let wd = (1.0 - zeta * zeta).sqrt();
    let h = C(1.0, 0.0).div(C(1.0 - omega * omega, c0 * omega));
    let (hm, theta) = (h.abs(), -h.arg());
    let tau = PI / omega;
    // Rows: coefficients of (A, B, X0, P = cos ψ, Q = sin ψ) in x(t) and x'(t).
    let xrow = |t: f64, x0: f64| {
        let e = (-zeta * t).exp();
        [
            e * (wd * t).cos(),
            e * (wd * t).sin(),
            x0,
            f * hm * (omega * t - theta).cos(),
            -f * hm * (omega * t - theta).sin(),
        ]
    };
    let vrow = |t: f64| {
        let e = (-zeta * t).exp();
        [
            e * (-zeta * (wd * t).cos() - wd * (wd * t).sin()),
            e * (-zeta * (wd * t).sin() + wd * (wd * t).cos()),
            0.0,
            -f * hm * omega * (omega * t - theta).sin(),
            -f * hm * omega * (omega * t - theta).cos(),
        ]
    };
    // x(0) + X0 = β, x'(0) = 0, x(τ) − X0 = β, x'(τ) = 0 (x(t) = row·u − β).
    let rows = [xrow(0.0, 1.0), vrow(0.0), xrow(tau, -1.0), vrow(tau)];
    let rhs = [beta, 0.0, beta, 0.0];
    let m4: [[f64; 4]; 4] = std::array::from_fn(|i| std::array::from_fn(|j| rows[i][j]));
    let w0 = solve4(m4, rhs);
    let w1 = solve4(m4, std::array::from_fn(|i| -rows[i][4]));
    // (w0_P + Q w1_P)² + Q² = 1.
    let (a, b, cc) = (
        w1[3] * w1[3] + 1.0,
        2.0 * w0[3] * w1[3],
        w0[3] * w0[3] - 1.0,
    );
    let disc = (b * b - 4.0 * a * cc).sqrt();
    let roots = [(-b + disc) / (2.0 * a), (-b - disc) / (2.0 * a)];
    let pick = roots
        .iter()
        .map(|&q| (q, std::array::from_fn::<f64, 4, _>(|i| w0[i] + q * w1[i])))
        .find(|(_, u)| u[2] > 0.0)
        .expect("a positive amplitude");
    let (q, u) = pick;
    let psi = q.atan2(u[3]);
    let coef = [u[0], u[1], u[2], u[3], q];
    let x0 = u[2];
    let half = move |t: f64| {
        let e = (-zeta * t).exp();
        e * (coef[0] * (wd * t).cos() + coef[1] * (wd * t).sin())
            + f * hm * (coef[3] * (omega * t - theta).cos() - coef[4] * (omega * t - theta).sin())
            - beta
    };
    // Without stops: x' > 0 on the open half period.
    let dhalf = |t: f64| (half(t + 1e-7) - half(t - 1e-7)) / 2e-7;
    for k in 1..200 {
        assert!(dhalf(tau * k as f64 / 200.0) > 0.0, "the motion stops");
    }
    let x = move |t: f64| {
        let s = t.rem_euclid(2.0 * tau);
        if s < tau { half(s) } else { -half(s - tau) }
    };
    (x0, psi, x)
}

#[test]
fn den_hartog_steady_state_amplitude_and_phase() {
    for (c0, beta, f, omega) in [
        (0.2, 0.1, 1.0, 0.8),
        (0.1, 0.2, 1.0, 1.2),
        (0.3, 0.05, 0.5, 1.0),
    ] {
        let (x0, psi, exact) = den_hartog(c0, beta, f, omega);
        let params = Params::new(0.0, 1.0, 0.0, beta, 0.0)
            .unwrap()
            .with_viscous(c0)
            .unwrap();
        let period = 2.0 * PI / omega;
        let t_end = 10.0 * period;
        let problem = Problem::from_state(params, State::new(-x0, 0.0, 0.0), 0.0, t_end)
            .unwrap()
            .with_forcing(Forcing::harmonic(f, omega, psi).unwrap());
        let sol = dop(&problem);
        let t0 = t_end - period;
        // Amplitude: half the peak-to-peak, from the reversal states (v = 0 exactly).
        let xs: Vec<f64> = sol
            .events()
            .iter()
            .filter(|e| e.t >= t0 - 1e-9)
            .map(|e| {
                assert_eq!(e.kind, EventKind::Reversal, "no stops");
                e.state.x
            })
            .collect();
        let amp = 0.5
            * (xs.iter().copied().fold(f64::MIN, f64::max)
                - xs.iter().copied().fold(f64::MAX, f64::min));
        assert!((amp - x0).abs() <= 1e-8, "amplitude {amp} vs {x0}");
        // Phase of the first harmonic behind the forcing, x ≈ X1 cos(Ωt + ψ − phase).
        let rot = |z: C| z.mul(C((omega * t0).cos(), (omega * t0).sin()));
        let got = rot(first_harmonic(
            |t| sol.state_at(t).unwrap().x,
            t0,
            omega,
            2048,
        ));
        let want = rot(first_harmonic(&exact, t0, omega, 2048));
        assert!((got.abs() - want.abs()).abs() <= 1e-8);
        let (pg, pw) = (wrap(psi - got.arg()), wrap(psi - want.arg()));
        assert!((pg - pw).abs() <= 1e-8, "phase {pg} vs {pw}");
        for k in 0..100 {
            let t = t0 + period * k as f64 / 100.0;
            assert!((sol.state_at(t).unwrap().x - exact(t)).abs() <= 1e-8);
        }
    }
}

/// An independent event search for the end of a stick at `(t_s, x_s, y_s)`: march with a
/// step of 1e-4 and bisect the first sign change of `|F_net| − β` (no derivative bounds).
fn brute_force_break(p: &Params, f: &Forcing, t_s: f64, x_s: f64, y_s: f64) -> f64 {
    let u = |t: f64| {
        (p.holding_force(x_s, y_s * (-p.mu() * (t - t_s)).exp()) - f.eval(t)).abs()
            - p.yield_force()
    };
    let mut t = t_s;
    loop {
        let t1 = t + 1e-4;
        if u(t1) >= 0.0 {
            let (mut a, mut b) = (t, t1);
            for _ in 0..200 {
                let m = 0.5 * (a + b);
                if u(m) >= 0.0 {
                    b = m;
                } else {
                    a = m;
                }
            }
            return b;
        }
        t = t1;
        assert!(t < t_s + 1e3, "no break-away");
    }
}

#[test]
fn forced_sticks_end_at_the_independent_break_away_times() {
    let params = Params::new(0.2, 0.5, 0.3, 0.5, 0.0).unwrap();
    let forcing = Forcing::harmonic(0.8, 0.5, 0.0).unwrap();
    let problem = Problem::new(Case::new(params, 0.2, 0.0).unwrap(), 0.0, 80.0)
        .unwrap()
        .with_forcing(forcing.clone());
    let sol = dop(&problem);
    let ev = sol.events();
    let mut breaks = 0;
    for w in ev.windows(2) {
        let (a, b) = (w[0], w[1]);
        if a.kind == EventKind::Stick {
            let net = params.holding_force(a.state.x, a.state.y) - forcing.eval(a.t);
            assert!(net.abs() <= params.yield_force());
            assert_eq!(b.kind, EventKind::Slip);
            let want = brute_force_break(&params, &forcing, a.t, a.state.x, a.state.y);
            assert!((b.t - want).abs() <= 1e-10, "{} vs {want}", b.t);
            breaks += 1;
        }
    }
    assert!(breaks >= 4, "sticks every cycle: {breaks} break-aways");
}

/// A constant force record `F ≡ q` is the offset `f0 = −q` of the free system: the forced
/// driver (steps ending on every sample) against the unforced one, through stick and slip.
#[test]
fn constant_record_is_an_offset() {
    let q = 0.15;
    let times: Vec<f64> = (0..=40).map(|i| 0.5 * i as f64).collect();
    let values = vec![q; times.len()];
    let params = Params::new(0.3, 0.4, 0.2, 0.25, 0.0).unwrap();
    let shifted = Params::new(0.3, 0.4, 0.2, 0.25, -q).unwrap();
    let case = Case::new(params, 1.5, 0.0).unwrap();
    let forced = Problem::new(case, 0.0, 20.0)
        .unwrap()
        .with_forcing(Forcing::force_record(&times, &values).unwrap());
    let free = Problem::new(Case::new(shifted, 1.5, 0.0).unwrap(), 0.0, 20.0).unwrap();
    let (a, b) = (dop(&forced), dop(&free));
    let bp = a.breakpoints();
    // Steps end on every sample time the mass slips through (none are taken in stick).
    let mut slipping = 0;
    for t in &times {
        if a.mode_at(*t).unwrap() != oham_model::Mode::Stick {
            assert!(bp.contains(t), "a step ends at the sample time {t}");
            slipping += 1;
        }
    }
    assert!(slipping >= 5);
    for k in 0..=500 {
        let t = 20.0 * k as f64 / 500.0;
        let (sa, sb) = (a.state_at(t).unwrap(), b.state_at(t).unwrap());
        assert!(
            (sa.x - sb.x).abs() <= 1e-9 && (sa.v - sb.v).abs() <= 1e-9,
            "at {t}"
        );
    }
    let kinds = |s: &Solution| s.events().iter().map(|e| e.kind).collect::<Vec<_>>();
    assert_eq!(kinds(&a), kinds(&b));
    assert!(kinds(&a).contains(&EventKind::Stick));
}

#[test]
fn zero_forcing_is_the_free_vibration_bit_for_bit() {
    let stick_slip = Case::new(Params::new(0.5, 0.2, 0.1, 0.3, 0.0).unwrap(), 1.2, 0.0).unwrap();
    for case in [Case::PAPER, stick_slip] {
        let free = Problem::new(case, 0.0, 15.0).unwrap();
        let want = dop(&free);
        for zero in [
            Forcing::none(),
            Forcing::harmonic(0.0, 1.3, 0.2).unwrap(),
            Forcing::force_record(&[0.0, 5.0], &[0.0, 0.0]).unwrap(),
        ] {
            let got = dop(&free.clone().with_forcing(zero));
            assert_eq!(got, want);
        }
    }
}

#[test]
fn rk4_refuses_forcing() {
    let problem = Problem::new(Case::PAPER, 0.0, 1.0)
        .unwrap()
        .with_forcing(Forcing::harmonic(1.0, 1.0, 0.0).unwrap());
    assert!(matches!(
        Rk4::new(0.01).unwrap().solve(&problem),
        Err(ReferenceError::Unsupported { method: "rk4", .. })
    ));
}

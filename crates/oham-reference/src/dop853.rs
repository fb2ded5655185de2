//! DOP853: Dormand–Prince 8(5,3) with Hairer's step-size control and 7th-order dense output.

use oham_model::{DamperLaw, Mode};

use crate::dop853_coefficients::{A, BHH, D, E5};
use crate::error::{ReferenceError, finite};
use crate::events::{Adaptive, Control, StepOut, Stepper, f_of, integrate};
use crate::problem::Problem;
use crate::solution::{Dense, Solution, Stats};

/// The adaptive reference method: Dormand–Prince 8(5,3) (Hairer's `DOP853`) with event
/// location and exact stick–slip handling.
///
/// # Error control
/// With `sk_i = atol + rtol · max(|y_i|, |ŷ_i|)` (`y` the state at the start of the step, `ŷ`
/// the 8th-order result) and the 5th- and 3rd-order estimators `err5`, `err3`, the step's
/// error is Hairer's scaled RMS norm with his "stretched" combination
///
/// ```text
/// e5 = Σ_i (err5_i / sk_i)²,   e3 = Σ_i (err3_i / sk_i)²,
/// err = |h| e5 / √(n (e5 + 0.01 e3)),     n = 3
/// ```
///
/// and the step is accepted when `err ≤ 1`.
///
/// # Step-size control (Hairer's defaults)
/// `h_new = h / fac`, `fac = clamp(err^{1/8} / safe, 1/fac_max, 1/fac_min)`, with
/// `safe = 0.9`, `fac_min = 0.333`, `fac_max = 6` (Hairer's `FAC1`, `FAC2`; `β = 0`: no PI
/// stabilisation). After a rejection the step may not grow. `h_max = t_end − t0`. The initial
/// step is Hairer's `HINIT` estimate unless set with [`Dop853::h0`].
/// At most [`Dop853::DEFAULT_MAX_STEPS`] steps (accepted + rejected, plus one per stick phase).
///
/// Not implemented from Hairer's code: the stiffness detection (`NSTIFF`) and dense output
/// restricted to selected components; per-component tolerances.
///
/// # Events
/// See the [crate documentation](crate) and [`crate::EventKind`]: zeros of `v` are located on
/// the dense output to machine precision and the step is retaken to end there. Without forcing, a
/// law without friction (`φ ≡ 0`) has no switch at `v = 0`: there the steps are not
/// retaken, and its reversals are located on the interpolant and recorded (the forced
/// driver retakes at every zero of `v`, as the saltation matrices of `oham-forced` expect a
/// piece to end at each event).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dop853 {
    rtol: f64,
    atol: f64,
    max_steps: usize,
    h0: Option<f64>,
    dense_output: bool,
}

impl Dop853 {
    /// Default step budget (Hairer's `NMAX`): 100 000.
    pub const DEFAULT_MAX_STEPS: usize = 100_000;
    /// Hairer's safety factor `SAFE`.
    pub const SAFE: f64 = 0.9;
    /// Hairer's `FAC1`: the step never shrinks below `FAC1 · h`.
    pub const FAC_MIN: f64 = 0.333;
    /// Hairer's `FAC2`: the step never grows beyond `FAC2 · h`.
    pub const FAC_MAX: f64 = 6.0;

    /// A solver with scalar relative and absolute tolerances.
    ///
    /// # Errors
    /// [`ReferenceError::NotFinite`] or [`ReferenceError::NonPositiveTolerance`] if a
    /// tolerance is not finite and `> 0`.
    pub fn new(rtol: f64, atol: f64) -> Result<Self, ReferenceError> {
        for (field, value) in [("rtol", rtol), ("atol", atol)] {
            finite(field, value)?;
            if value <= 0.0 {
                return Err(ReferenceError::NonPositiveTolerance { field, value });
            }
        }
        Ok(Self {
            rtol,
            atol,
            max_steps: Self::DEFAULT_MAX_STEPS,
            h0: None,
            dense_output: true,
        })
    }

    /// Whether every step forms DOP853's 7th-order interpolant (default `true`: the
    /// [`Solution::state_at`] accuracy of the crate docs everywhere).
    ///
    /// With `false` the interpolant (3 more right-hand sides a step) is formed only on the
    /// steps that may hold a zero of `v` — a stage velocity or the end velocity with
    /// `s·v ≤ 0` (`s` the slip direction) — where events are located and retaken exactly as
    /// with it; every other step keeps the cubic Hermite interpolant of its end values and
    /// slopes, which costs nothing: step ends (and so [`Solution::final_state`]) and events
    /// are those of a solve that searches the same steps, `state_at` between step ends is
    /// 4th-order there. For a final state or a period map, like a sparse-output solver.
    /// Zeros of `v` between the stages of a step whose stages all keep `s·v > 0` (a double
    /// zero inside one step) are not searched for, where the dense interpolant's 16 samples
    /// would be.
    pub const fn dense_output(mut self, on: bool) -> Self {
        self.dense_output = on;
        self
    }

    /// Set the step budget (default [`Dop853::DEFAULT_MAX_STEPS`]).
    pub const fn max_steps(mut self, n: usize) -> Self {
        self.max_steps = n;
        self
    }

    /// Set the initial step size (default: Hairer's automatic `HINIT` estimate).
    ///
    /// # Errors
    /// [`ReferenceError::NonPositiveStep`] if `h` is not finite and `> 0`.
    pub fn h0(mut self, h: f64) -> Result<Self, ReferenceError> {
        finite("h0", h)?;
        if h <= 0.0 {
            return Err(ReferenceError::NonPositiveStep {
                field: "h0",
                value: h,
            });
        }
        self.h0 = Some(h);
        Ok(self)
    }

    /// Relative tolerance.
    pub const fn rtol(&self) -> f64 {
        self.rtol
    }
    /// Absolute tolerance.
    pub const fn atol(&self) -> f64 {
        self.atol
    }

    /// Solve `problem` on `[t0, t_end]`.
    ///
    /// # Errors
    /// [`ReferenceError::MaxStepsExceeded`] when the step budget runs out,
    /// [`ReferenceError::StepSizeTooSmall`] when the step collapses,
    /// [`ReferenceError::Diverged`] if the solution becomes non-finite.
    pub fn solve(&self, problem: &Problem) -> Result<Solution, ReferenceError> {
        self.solve_with_law(problem, problem.params())
    }

    /// As [`Dop853::solve`], for any damper law — the built-in ones of [`oham_model::Params`]
    /// or a user's own [`DamperLaw`] — instead of `problem.params()` (whose initial state and
    /// interval are used).
    ///
    /// # Errors
    /// As [`Dop853::solve`].
    pub fn solve_with_law<L: DamperLaw + ?Sized>(
        &self,
        problem: &Problem,
        law: &L,
    ) -> Result<Solution, ReferenceError> {
        if !problem.forcing().is_zero() {
            return crate::forced::integrate(
                problem,
                law,
                crate::forced::Settings {
                    rtol: self.rtol,
                    atol: self.atol,
                    max_steps: self.max_steps,
                    h0: self.h0,
                    dense_output: self.dense_output,
                },
            );
        }
        let control = Control::Adaptive(Adaptive {
            h0: self.h0,
            h_max: problem.t_end() - problem.t0(),
            factors: Factors::HAIRER,
            rtol: self.rtol,
            atol: self.atol,
            dense_output: self.dense_output,
        });
        integrate(
            problem,
            law,
            &RawDop853::new(self.rtol, self.atol),
            control,
            self.max_steps,
        )
    }
}

/// The bare DOP853 step (no events), also used by the order tests.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RawDop853 {
    rtol: f64,
    atol: f64,
}

impl RawDop853 {
    pub(crate) const fn new(rtol: f64, atol: f64) -> Self {
        Self { rtol, atol }
    }
}

/// One DOP853 step for a generic autonomous right-hand side; returns `(y_new, f_new, k)` with
/// the 13 stage derivatives `k` (`k[12] = f(y_new)`).
pub(crate) fn dop853_step<const N: usize>(
    rhs: &mut impl FnMut(&[f64; N]) -> [f64; N],
    y: &[f64; N],
    f: &[f64; N],
    h: f64,
) -> ([f64; N], [[f64; N]; 13]) {
    let mut k = [[0.0; N]; 13];
    k[0] = *f;
    // Stage by stage with the stage's index a constant (`stage_arg::<S>`), so that each
    // sum has a fixed length and its coefficients are constants.
    macro_rules! stages {
        ($($s:literal)*) => {$(
            k[$s] = rhs(&stage_arg::<N, 13, $s>(y, &k, h));
        )*};
    }
    stages!(1 2 3 4 5 6 7 8 9 10 11);
    // Row 12 of A is b, so the 13th stage argument *is* y_new (the same sum, in the same
    // order: formed once).
    let y_new = stage_arg::<N, 13, 12>(y, &k, h);
    k[12] = rhs(&y_new);
    (y_new, k)
}

/// The argument `y + h Σ_{j<S} a_Sj k_j` of stage `S`: the sum component-wise, `j` ascending
/// in every component (the order of the sums fixes the bits, not that of the loops).
#[inline(always)]
fn stage_arg<const N: usize, const K: usize, const S: usize>(
    y: &[f64; N],
    k: &[[f64; N]; K],
    h: f64,
) -> [f64; N] {
    let mut acc = [0.0; N];
    for j in 0..S {
        let a = A[S][j];
        // (A constant: the test folds away with the zero terms. Skipping `0 · k` changes no
        // bit of a finite sum — `acc` starts at +0 and never becomes −0 — and a non-finite
        // `k` makes the step's error non-finite either way.)
        if a == 0.0 {
            continue;
        }
        for i in 0..N {
            acc[i] += a * k[j][i];
        }
    }
    let mut ys = *y;
    for i in 0..N {
        ys[i] += h * acc[i];
    }
    ys
}

/// The 7th-order dense output of a step: Hairer's `CONTD8` coefficients in the nested form
/// used by [`Dense::Dop853`]. Costs three extra right-hand-side evaluations.
pub(crate) fn dop853_dense<const N: usize>(
    rhs: &mut impl FnMut(&[f64; N]) -> [f64; N],
    y: &[f64; N],
    y_new: &[f64; N],
    k13: &[[f64; N]; 13],
    h: f64,
) -> [[f64; N]; 7] {
    let mut k = [[0.0; N]; 16];
    k[..13].copy_from_slice(k13);
    k[13] = rhs(&stage_arg::<N, 16, 13>(y, &k, h));
    k[14] = rhs(&stage_arg::<N, 16, 14>(y, &k, h));
    k[15] = rhs(&stage_arg::<N, 16, 15>(y, &k, h));
    let mut fo = [[0.0; N]; 7];
    for i in 0..N {
        let dy = y_new[i] - y[i];
        fo[0][i] = dy;
        fo[1][i] = h * k[0][i] - dy;
        fo[2][i] = 2.0 * dy - h * (k[12][i] + k[0][i]);
        for r in 0..4 {
            let mut acc = 0.0;
            for (j, kj) in k.iter().enumerate() {
                if D[r][j] != 0.0 {
                    acc += D[r][j] * kj[i];
                }
            }
            fo[3 + r][i] = h * acc;
        }
    }
    fo
}

/// Hairer's error norm of a step (see [`Dop853`]).
pub(crate) fn dop853_error<const N: usize>(
    y: &[f64; N],
    y_new: &[f64; N],
    k: &[[f64; N]; 13],
    h: f64,
    rtol: f64,
    atol: f64,
) -> f64 {
    // The sums component-wise in the order of j (the loops over the components inside).
    let (mut err5, mut err3) = ([0.0; N], [0.0; N]);
    // (Zero weights skipped, as in `stage_arg`.)
    for (j, kj) in k.iter().enumerate() {
        let (a, b) = (E5[j], A[12][j]);
        if a != 0.0 {
            for i in 0..N {
                err5[i] += a * kj[i];
            }
        }
        if b != 0.0 {
            for i in 0..N {
                err3[i] += b * kj[i];
            }
        }
    }
    for &(j, bhh) in &BHH {
        for i in 0..N {
            err3[i] -= bhh * k[j][i];
        }
    }
    let mut e5 = 0.0;
    let mut e3 = 0.0;
    for i in 0..N {
        let sk = atol + rtol * y[i].abs().max(y_new[i].abs());
        e5 += (err5[i] / sk).powi(2);
        e3 += (err3[i] / sk).powi(2);
    }
    if e5 == 0.0 && e3 == 0.0 {
        return 0.0;
    }
    h.abs() * e5 / (N as f64 * (e5 + 0.01 * e3)).sqrt()
}

/// What Hairer's `dop853` step-size controller (with `β = 0`) makes of a step of size `h_try`
/// with scaled error `err`: `fac = err^{1/8} / safe`, clamped to `[1/fac_max, 1/fac_min]`.
/// A rejected step (`err > 1`, or not finite) is retried at the returned size; after an
/// accepted one the next step is the returned size, at most `h_max`, and no larger than
/// `h_try` right after a rejection. (`err^{1/8}` by `powf`: three square roots are the same
/// number to an ulp and about 10 % off a whole solve, but they move every reference solution
/// in its last bits, and the committed sweep and convergence lines are checked bit for bit —
/// `oham-study/tests/studies.rs` — so that change waits for a regeneration of those studies.)
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Verdict {
    /// Retry at this size.
    Reject(f64),
    /// Go on; the next step's size.
    Accept(f64),
}

/// The controller's factors: `safe`, `fac_min`, `fac_max` (Hairer's `SAFE`, `FAC1`, `FAC2`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Factors {
    pub(crate) safe: f64,
    pub(crate) fac_min: f64,
    pub(crate) fac_max: f64,
}

impl Factors {
    /// Hairer's defaults ([`Dop853::SAFE`], [`Dop853::FAC_MIN`], [`Dop853::FAC_MAX`]).
    pub(crate) const HAIRER: Factors = Factors {
        safe: Dop853::SAFE,
        fac_min: Dop853::FAC_MIN,
        fac_max: Dop853::FAC_MAX,
    };

    /// The [`Verdict`] on a step (see its docs).
    pub(crate) fn verdict(self, err: f64, h_try: f64, h_max: f64, last_rejected: bool) -> Verdict {
        let Factors {
            safe,
            fac_min,
            fac_max,
        } = self;
        if !err.is_finite() {
            return Verdict::Reject(h_try * fac_min);
        }
        let fac11 = err.powf(1.0 / 8.0);
        if err > 1.0 {
            return Verdict::Reject(h_try / (1.0 / fac_min).min(fac11 / safe));
        }
        let fac = (1.0 / fac_max).max((1.0 / fac_min).min(fac11 / safe));
        let h_next = (h_try / fac).min(h_max);
        Verdict::Accept(if last_rejected {
            h_next.min(h_try)
        } else {
            h_next
        })
    }
}

impl Stepper for RawDop853 {
    fn step<L: DamperLaw + ?Sized>(
        &self,
        p: &L,
        mode: Mode,
        y: &[f64; 3],
        f: &[f64; 3],
        h: f64,
        stats: &mut Stats,
    ) -> StepOut {
        let mut rhs = |s: &[f64; 3]| f_of(p, mode, s);
        let (y_new, k) = dop853_step(&mut rhs, y, f, h);
        stats.rhs_evals += 12;
        let err = dop853_error(y, &y_new, &k, h, self.rtol, self.atol);
        StepOut {
            y: y_new,
            f: k[12],
            dense: None,
            k,
            err,
        }
    }

    fn dense<L: DamperLaw + ?Sized>(
        &self,
        p: &L,
        mode: Mode,
        y: &[f64; 3],
        out: &StepOut,
        h: f64,
        stats: &mut Stats,
    ) -> Dense {
        let mut rhs = |s: &[f64; 3]| f_of(p, mode, s);
        stats.rhs_evals += 3;
        Dense::Dop853 {
            y0: *y,
            f: dop853_dense(&mut rhs, y, &out.y, &out.k, h),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Logistic equation y' = y(1 − y) paired with the harmonic oscillator u'' = −u:
    /// a smooth, nonlinear test problem with a known solution.
    fn rhs(z: &[f64; 3]) -> [f64; 3] {
        [z[0] * (1.0 - z[0]), z[2], -z[1]]
    }
    fn exact(t: f64) -> [f64; 3] {
        let y0: f64 = 0.2;
        [
            1.0 / (1.0 + (-t).exp() * (1.0 / y0 - 1.0)),
            t.cos(),
            -t.sin(),
        ]
    }

    fn global_error(n: usize, t_end: f64) -> f64 {
        let h = t_end / n as f64;
        let mut z = exact(0.0);
        let mut f = rhs(&z);
        for _ in 0..n {
            let (z_new, k) = dop853_step(&mut |s: &[f64; 3]| rhs(s), &z, &f, h);
            z = z_new;
            f = k[12];
        }
        let e = exact(t_end);
        (0..3).map(|i| (z[i] - e[i]).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn raw_method_has_order_eight() {
        let e: Vec<f64> = [5, 10, 20].iter().map(|&n| global_error(n, 5.0)).collect();
        for w in e.windows(2) {
            let q = (w[0] / w[1]).log2();
            assert!((7.5..=8.7).contains(&q), "observed order {q}, errors {e:?}");
        }
    }

    /// Local error of the continuous extension at θ = 0.3 and 0.7 from an exact start:
    /// O(h^8) for a 7th-order dense output.
    #[test]
    fn dense_output_has_order_seven() {
        let local = |h: f64| {
            let z = exact(1.0);
            let f = rhs(&z);
            let mut r = |s: &[f64; 3]| rhs(s);
            let (z_new, k) = dop853_step(&mut r, &z, &f, h);
            let fo = dop853_dense(&mut r, &z, &z_new, &k, h);
            let seg = crate::solution::Segment {
                ta: 1.0,
                tb: 1.0 + h,
                mode: Mode::SlipPositive,
                dense: Dense::Dop853 { y0: z, f: fo },
            };
            [0.3, 0.7]
                .iter()
                .map(|th| {
                    let got = seg.eval(1.0 + th * h);
                    let e = exact(1.0 + th * h);
                    (0..3).map(|i| (got[i] - e[i]).abs()).fold(0.0, f64::max)
                })
                .fold(0.0, f64::max)
        };
        let e = [local(0.8), local(0.4), local(0.2)];
        for w in e.windows(2) {
            let q = (w[0] / w[1]).log2();
            assert!(
                (7.5..=8.7).contains(&q),
                "observed local order {q}, errors {e:?}"
            );
        }
        // The end point of the interpolant is the step's own result.
        let z = exact(0.0);
        let f = rhs(&z);
        let mut r = |s: &[f64; 3]| rhs(s);
        let (z_new, k) = dop853_step(&mut r, &z, &f, 0.5);
        let fo = dop853_dense(&mut r, &z, &z_new, &k, 0.5);
        let seg = crate::solution::Segment {
            ta: 0.0,
            tb: 0.5,
            mode: Mode::SlipPositive,
            dense: Dense::Dop853 { y0: z, f: fo },
        };
        let end = seg.eval(0.5);
        for i in 0..3 {
            assert!((end[i] - z_new[i]).abs() <= 1e-15);
        }
    }
}

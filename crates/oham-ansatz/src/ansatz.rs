//! The contract between an ansatz and the optimiser.
//!
//! An ansatz is a family of closed-form functions `x̄(s; p)` of *local* time `s = t − t_k` on a
//! segment that starts at `t_k` in the state `(x_k, v_k)` (an [`InitialState`]). For every parameter
//! vector `p` it satisfies the initial conditions `x̄(0) = x_k`, `x̄'(0) = v_k` exactly.
//!
//! Evaluation returns an [`oham_model::Jet`] whose `memory` field is the **in-segment** memory
//! `∫0^s μ e^{−μ(s−σ)} x̄'(σ) dσ` only; the history from earlier segments, `y_k e^{−μ s}`, is
//! added by the caller.

use crate::AnsatzError;
use oham_model::Jet;

/// The state a segment starts from: `x̄(0) = x0`, `x̄'(0) = v0` in local time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InitialState {
    /// Displacement at the segment start.
    pub x0: f64,
    /// Velocity at the segment start.
    pub v0: f64,
}

/// What kind of quantity a parameter is: it tells the optimiser which parameters must stay
/// positive (and so may be optimised in logarithmic form).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ParamKind {
    /// A linear coefficient `C_j`: any real value.
    Coefficient,
    /// A decay rate `λ > 0`.
    Rate,
    /// A frequency `ω > 0`.
    Frequency,
}

/// A family of approximations parametrised by a vector `p` of free parameters.
///
/// Implementations must be allocation-free in [`Ansatz::eval`] and [`Ansatz::eval_grad`]: the
/// optimiser calls them at every quadrature node of every iteration.
pub trait Ansatz: Send + Sync {
    /// Number of free parameters.
    fn n_params(&self) -> usize;

    /// Name of parameter `i` (`"C1"`, …, `"lambda"`, `"omega"`).
    fn param_name(&self, i: usize) -> String;

    /// Kind of parameter `i`.
    fn param_kind(&self, i: usize) -> ParamKind;

    /// Check that `p` has the right length and lies in the domain.
    ///
    /// # Errors
    /// [`AnsatzError::WrongLength`], [`AnsatzError::OutOfDomain`], [`AnsatzError::NotFinite`].
    fn validate(&self, p: &[f64]) -> Result<(), AnsatzError>;

    /// `x̄, x̄', x̄''` and the in-segment memory at local time `s` for parameters `p`, starting
    /// from `start`.
    ///
    /// # Errors
    /// As [`Ansatz::validate`].
    fn eval(&self, start: &InitialState, p: &[f64], s: f64) -> Result<Jet, AnsatzError>;

    /// As [`Ansatz::eval`], and also writes `∂Jet/∂p_i` into `grad[i]` for every parameter
    /// (`grad.len()` must equal [`Ansatz::n_params`]).
    ///
    /// # Errors
    /// As [`Ansatz::validate`], or [`AnsatzError::WrongLength`] for a `grad` of the wrong length.
    fn eval_grad(
        &self,
        start: &InitialState,
        p: &[f64],
        s: f64,
        grad: &mut [Jet],
    ) -> Result<Jet, AnsatzError>;

    /// [`Ansatz::eval`] at every point of `s`: `out[i]` is the jet at `s[i]`, bit for bit what
    /// `eval(start, p, s[i])` returns. The optimiser evaluates a whole quadrature at one
    /// parameter vector, so an implementation may validate and resolve `p` once for the batch
    /// (the default loops over [`Ansatz::eval`]).
    ///
    /// # Errors
    /// As [`Ansatz::eval`] at the first point it fails at; [`AnsatzError::WrongLength`] if
    /// `out.len() != s.len()`.
    fn eval_many(
        &self,
        start: &InitialState,
        p: &[f64],
        s: &[f64],
        out: &mut [Jet],
    ) -> Result<(), AnsatzError> {
        batch(s, out, None, || Ok(()), |(), si, _| self.eval(start, p, si))
    }

    /// [`Ansatz::eval_grad`] at every point of `s`: `out[i]` as in [`Ansatz::eval_many`], and
    /// `grads[i·n..(i+1)·n]` (`n` = [`Ansatz::n_params`]) the gradient at `s[i]`, bit for bit
    /// what `eval_grad` writes (the default loops over it).
    ///
    /// # Errors
    /// As [`Ansatz::eval_grad`] at the first point it fails at; [`AnsatzError::WrongLength`]
    /// if `out.len() != s.len()` or `grads.len() != s.len() · n`.
    fn eval_grad_many(
        &self,
        start: &InitialState,
        p: &[f64],
        s: &[f64],
        out: &mut [Jet],
        grads: &mut [Jet],
    ) -> Result<(), AnsatzError> {
        batch(
            s,
            out,
            Some((grads, self.n_params())),
            || Ok(()),
            |(), si, g| match g {
                Some(g) => self.eval_grad(start, p, si, g),
                None => self.eval(start, p, si),
            },
        )
    }
}

/// The one loop of every batch evaluation ([`Ansatz::eval_many`] with `grads = None`,
/// [`Ansatz::eval_grad_many`] with `Some((grads, n))`): the length checks, then — unless
/// there are no points — `prepare` once (an ansatz resolves its parameters there) and
/// `compute` per point, with that point's gradient slice (`None` when there are no
/// gradients, or `n = 0`). Stops at the first error.
pub(crate) fn batch<R>(
    s: &[f64],
    out: &mut [Jet],
    grads: Option<(&mut [Jet], usize)>,
    prepare: impl FnOnce() -> Result<R, AnsatzError>,
    compute: impl Fn(&R, f64, Option<&mut [Jet]>) -> Result<Jet, AnsatzError>,
) -> Result<(), AnsatzError> {
    let (g, n) = match grads {
        Some((g, n)) => (g, n),
        None => (&mut [][..], 0),
    };
    check_batch(s.len(), n, out.len(), g.len())?;
    if s.is_empty() {
        return Ok(());
    }
    let r = prepare()?;
    if n == 0 {
        for (o, &si) in out.iter_mut().zip(s) {
            *o = compute(&r, si, None)?;
        }
    } else {
        for ((o, &si), gi) in out.iter_mut().zip(s).zip(g.chunks_exact_mut(n)) {
            *o = compute(&r, si, Some(gi))?;
        }
    }
    Ok(())
}

/// The length checks of [`Ansatz::eval_grad_many`]: `out` has one jet per point, `grads`
/// `n` per point.
pub(crate) fn check_batch(
    points: usize,
    n: usize,
    out: usize,
    grads: usize,
) -> Result<(), AnsatzError> {
    if out != points {
        return Err(AnsatzError::WrongLength {
            expected: points,
            got: out,
        });
    }
    let want = points.saturating_mul(n);
    if grads != want {
        return Err(AnsatzError::WrongLength {
            expected: want,
            got: grads,
        });
    }
    Ok(())
}

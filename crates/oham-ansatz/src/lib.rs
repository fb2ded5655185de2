//! # oham-ansatz — the functions OHAM approximations are made of
//!
//! The paper (Marinca, Ene & Bereteu, §2–§3) writes `x = A e^{−λt} z` (31), splits the z-form of
//! the damper equation into `L(z) = z'' + ω²z` (34) and a nonlinear part `N(z)` (35), takes the
//! zeroth-order solution `z0 = cos ωt − (ω/λ) sin ωt` (37), and builds the first-order
//! approximation (40) from functions "of the same shape" as the terms of `N(z0)` (38), (39), with
//! free constants `C1..C7, λ, ω` fixed by least squares. Everything here is exact algebra plus
//! careful evaluation.
//!
//! ## Public API
//! - The contract with the optimiser: the [`Ansatz`] trait (pointwise and batch evaluation of
//!   `x̄, x̄', x̄''`, the in-segment memory and their parameter gradients), [`InitialState`]
//!   (the segment's `(x_k, v_k)`), [`ParamKind`].
//! - Families: [`Eq40`] (the paper's (40)); [`AnsatzBuilder`] → [`BuiltAnsatz`] from
//!   [`Shape`]s (`s^n e^{−(rλ+f)s} {cos, sin}(hωs)`, [`Trig`]; limits [`MAX_SHAPES`],
//!   [`MAX_GROUPS`], [`MAX_POWER`]).
//! - Closed forms: [`Term`], [`TermSum`] (exact derivative, product, memory convolution),
//!   [`C64`]; the modules [`nz0`] (`N(z0)` derived), [`phi`] (the memory kernel) and
//!   [`mod@print`] (text, LaTeX, NumPy).
//! - Errors: [`AnsatzError`].
//!
//! Every item has one path: the crate root, or one of the three public modules.
//!
//! ```
//! use oham_ansatz::{Ansatz, Eq40, InitialState};
//!
//! let ansatz = Eq40::new(20.0)?; // memory rate μ = 20
//! let start = InitialState { x0: 5.0, v0: 0.1 };
//! let p = [0.1, -0.2, 0.3, 0.0, 0.05, -0.01, 0.02, 0.3, 1.2]; // C1..C7, λ, ω
//! let j = ansatz.eval(&start, &p, 0.0)?;
//! // The initial conditions hold for every parameter vector (eq. (40) eliminates them).
//! assert!((j.x - 5.0).abs() <= 1e-12 && (j.dx - 0.1).abs() <= 1e-12);
//! assert_eq!(j.memory, 0.0); // no memory accumulated at s = 0
//! # Ok::<(), oham_ansatz::AnsatzError>(())
//! ```
//!
//! ## A short tour
//!
//! - **Terms** ([`Term`], [`TermSum`]): finite sums `Re Σ c_j t^{n_j} e^{s_j t}` with complex
//!   `c`, `s` — every function in the paper is one. Exact derivative, product (for `x³`),
//!   multiplication by `e^{kt}`, re-expansion `f(t0 + s)` ([`TermSum::shifted`]; with `t0 = −t_k`
//!   it turns a local-time form into absolute time), exact convolution, and the **memory**
//!
//!   ```text
//!   y(t) = ∫_{t_a}^t μ e^{−μ(t−τ)} f'(τ) dτ,      ∫0^h e^{−μ(h−τ)} τ^n e^{sτ} dτ = h^{n+1} e^{sh} φ_n((s+μ)h),
//!   φ_n(z) = ∫0^1 u^n e^{−z(1−u)} du,
//!   ```
//!
//!   evaluated in the [`phi`] module by a recurrence run in its stable direction (upwards for
//!   `n ≤ |z|`, downwards from a power series above), so it stays accurate when `s + μ ≈ 0`, for
//!   long times and fast decay (tested against adaptive quadrature to 1e-11 relative to
//!   `∫|integrand|`). [`TermSum::d_exponent`] gives `∂/∂λ`, `∂/∂ω` of a sum whose exponents
//!   depend on them.
//! - **`N(z0)`, derived** ([`nz0`]): (35) applied to (37) by the term algebra, with
//!   `sgn(z0' − λz0) = −sgn(cos ωt)` (λ > 0) expanded by [`oham_model::SgnSeries`], checked
//!   against direct evaluation of [`oham_model::ZForm`] (quadrature kernel) and compared term by
//!   term with (38) as printed ([`nz0::compare_with_eq38`]; the disagreements are listed in
//!   `docs/errata.md`). Its shapes are all of polynomial degree 0: `e^{0}{cos, sin} ωt`,
//!   `e^{(λ−μ)t}`, `e^{λt}` times `1` and `cos (2k+1)ωt`, `e^{−2λt}{cos, sin}{ω, 3ω}t`.
//! - **Eq. (40)** ([`Eq40`]): in the local time `s` of a segment starting in `(x_k, v_k)`
//!   ([`InitialState`]),
//!
//!   ```text
//!   x̄(s) = [(C1 s² + A) cos ωs + (C2 s² + C3 s − (ω/λ)A) sin ωs] e^{−λs}
//!         + {[C4 s² + K s] cos 3ωs + (C5 s² + C6 s) sin 3ωs + C7} e^{−3λs} − C7 cos ωs,
//!   A = x_k,   K = v_k + ((ω² + λ²)/λ) A + 3λ C7,                                   (40)
//!   ```
//!
//!   so `x̄(0) = x_k`, `x̄'(0) = v_k` for every parameter value. It implements the optimiser's
//!   contract [`Ansatz`]: value, `x̄'`, `x̄''`, in-segment memory and their analytic derivatives
//!   with respect to all parameters, allocation-free (≈ 0.3 µs per `eval_grad` on the
//!   development machine). `λ ≤ 0`, `ω ≤ 0` or non-finite input give a typed [`AnsatzError`].
//! - **The builder** ([`AnsatzBuilder`] → [`BuiltAnsatz`]): any set of shapes
//!   `s^n e^{−(rλ+f)s} {cos, sin}(hωs)` — harmonics, polynomial degree, decay multiples, the
//!   shapes of `N(z0)`, fixed coefficients, fixed `λ` or `ω` — plus `x0 = A e^{−λs} z0(s)`; the two
//!   initial conditions are imposed exactly by eliminating two coefficients (a 2×2 linear
//!   system). [`AnsatzBuilder::eq40`] reproduces [`Eq40`] to 1e-12. Under a harmonic forcing
//!   `F cos(Ωt + φ)` (the forced eq. (29) + F) [`forcing_shapes`] adds the undamped
//!   `s^n {cos, sin}(kΩs)` with `kΩ` fixed, the odd `k` first ([`Shape::with_fixed_frequency`]).
//! - **Closed forms out** ([`print`](mod@print)): a term sum printed in the layout of (41) as plain text,
//!   LaTeX or a NumPy function, coefficients to 10 decimals.
//!
//! ## Invariants
//! This crate depends on `oham-model` only; it knows nothing of optimisers or solvers, never
//! prints and never touches files (the examples do, as binaries). Evaluation is deterministic:
//! the same input gives bit-identical output, and `eval` and `eval_grad` return the same value.
#![warn(missing_docs)]

mod ansatz;
mod builder;
mod built;
mod complex;
mod eq40;
mod error;
mod mono;
pub mod nz0;
pub mod phi;
pub mod print;
mod shape;
mod terms;

pub use ansatz::{Ansatz, InitialState, ParamKind};
pub use builder::{AnsatzBuilder, forcing_shapes};
pub use built::BuiltAnsatz;
pub use complex::C64;
pub use eq40::Eq40;
pub use error::AnsatzError;
pub use shape::{MAX_GROUPS, MAX_POWER, MAX_SHAPES, Shape, Trig};
pub use terms::{Term, TermSum};

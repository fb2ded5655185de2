//! # oham-forced — the damper under harmonic forcing: steady states and frequency response
//!
//! The forced damper (29) with `F(t) = F cos(Ωt + φ)` on the right-hand side
//! (`oham_model::Forcing`, solved by `oham_reference::Dop853` with break-away events):
//!
//! ```text
//! m_e x'' + 2c y + c0 x' + g(x) + φ(|x'|) sgn x' = F cos(Ωt + φ),   y' = μ(x' − y)
//! ```
//!
//! A periodic steady state is a fixed point of the **period map** `P_Ω`, the reference's
//! flow over one period `T = 2π/Ω` ([`ForcedSystem::period_map`]); stuck intervals are part
//! of the flow (the reference solves them exactly), so nothing here treats them apart.
//!
//! ## Public API
//! - [`ForcedSystem`]: the law, `F`, `φ`, the reference tolerance; the period map, one
//!   period's [`Measures`] (amplitude = half the peak-to-peak, phase of the first harmonic
//!   behind the forcing in `[0, 2π)`, stuck fraction, peak damper force).
//! - [`settle`]: the steady state after the transient by the period-to-period test,
//!   reporting [`Response::Periodic`], [`Response::Subharmonic`] or [`Response::NotPeriodic`].
//! - [`shoot`]: Newton on `P_Ω(s) − s = 0` over `s = (x(0), v(0), y(0))` with the
//!   monodromy matrix of [`ShootSettings::method`] and the Floquet multipliers
//!   ([`floquet`], [`Multiplier`]); [`ShootSettings`], [`Shooting`].
//! - [`variational_monodromy`]: `M = ∂P_Ω/∂s` and `∂P_Ω/∂Ω` ([`Monodromy`]) from the
//!   variational equations of system (29) with saltation matrices at the stick, slip and
//!   reversal events, along one period solve (the default, [`MonodromyMethod::Variational`]);
//!   [`monodromy`]: the same by central differences of the period map
//!   ([`MonodromyMethod::FiniteDifference`], and the fallback where the variational matrix
//!   is not defined, [`ForcedError::NotDifferentiable`]).
//! - [`continue_response`]: pseudo-arclength continuation in `(Ω, s)` through folds, with
//!   turning points, branches and stability marked; [`ContinuationSettings`],
//!   [`ResponseCurve`], [`CurvePoint`].
//! - Errors: [`ForcedError`].
//!
//! This crate depends on `oham-model` and `oham-reference` only; it never prints and never
//! touches files.
#![warn(missing_docs)]

mod continuation;
mod error;
mod linalg;
mod shooting;
mod system;
mod transient;
mod variational;

pub use continuation::{ContinuationSettings, CurvePoint, ResponseCurve, continue_response};
pub use error::ForcedError;
pub use shooting::{Multiplier, ShootSettings, Shooting, floquet, monodromy, shoot};
pub use system::{ForcedSystem, Measures};
pub use transient::{Response, Transient, settle};
pub use variational::{Monodromy, MonodromyMethod, variational_monodromy};

//! The harmonically forced damper over one period: the period map and what one period shows.

use std::f64::consts::PI;

use oham_model::{Forcing, Mode, Params, State, system};
use oham_reference::{Dop853, Problem, Solution};

use crate::error::ForcedError;

/// The damper (29) under the harmonic forcing `F cos(Ω t + φ)` with a free frequency `Ω`, and
/// the reference tolerance its periods are solved with.
///
/// The **period map** `P_Ω(s)` takes the state `s = (x, v, y)` at `t = 0` to the state at
/// `t = T = 2π/Ω` (the forcing is `T`-periodic, so a state at `t = kT` is a state at `0`); a
/// periodic steady state is a fixed point `P_Ω(s) = s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForcedSystem {
    params: Params,
    amplitude: f64,
    phase: f64,
    tol: f64,
}

/// What one steady period shows ([`ForcedSystem::measures`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measures {
    /// Half the peak-to-peak displacement over the period.
    pub amplitude: f64,
    /// The phase of the first harmonic of `x` behind the forcing, in `[0, 2π)`:
    /// `x ≈ X₁ cos(Ωt + φ_F − phase)`.
    pub phase: f64,
    /// `|X₁|`, the first harmonic's amplitude.
    pub first_harmonic: f64,
    /// The fraction of the period spent stuck.
    pub stuck_fraction: f64,
    /// The largest magnitude of the damper force over the period: `2c y + c0 v + φ(|v|) sgn v`
    /// in slip, and in stick the force friction holds, `F(t) − g(x)` (the damper's total
    /// force balancing spring and forcing).
    pub peak_force: f64,
}

impl ForcedSystem {
    /// A forced system: the law, the forcing's amplitude `F` and phase `φ`, and the
    /// reference's tolerance (rtol = atol).
    ///
    /// # Errors
    /// [`ForcedError::InvalidSetting`] for a non-finite amplitude or phase, or a tolerance not
    /// in `(0, 1e-3]`.
    pub fn new(params: Params, amplitude: f64, phase: f64, tol: f64) -> Result<Self, ForcedError> {
        for (field, value) in [("amplitude", amplitude), ("phase", phase)] {
            if !value.is_finite() {
                return Err(ForcedError::InvalidSetting {
                    field,
                    rule: "must be finite",
                    value,
                });
            }
        }
        if !(tol > 0.0 && tol <= 1e-3) {
            return Err(ForcedError::InvalidSetting {
                field: "tol",
                rule: "must be in (0, 1e-3]",
                value: tol,
            });
        }
        Ok(Self {
            params,
            amplitude,
            phase,
            tol,
        })
    }

    /// The damper law.
    pub const fn params(&self) -> &Params {
        &self.params
    }
    /// The forcing amplitude `F`.
    pub const fn amplitude(&self) -> f64 {
        self.amplitude
    }
    /// The forcing phase `φ`.
    pub const fn phase(&self) -> f64 {
        self.phase
    }
    /// The reference tolerance.
    pub const fn tol(&self) -> f64 {
        self.tol
    }

    /// The forcing at frequency `Ω`.
    ///
    /// # Errors
    /// [`ForcedError::Model`] for `Ω` not finite and `> 0`.
    pub fn forcing(&self, omega: f64) -> Result<Forcing, ForcedError> {
        Ok(Forcing::harmonic(self.amplitude, omega, self.phase)?)
    }

    /// The reference solution over `[0, n·T]` from `s`.
    ///
    /// # Errors
    /// [`ForcedError::Reference`] if the solve fails (or `s` is not finite).
    pub fn solve_periods(&self, omega: f64, s: State, n: usize) -> Result<Solution, ForcedError> {
        let period = 2.0 * PI / omega;
        let wrap = |source| ForcedError::Reference {
            stage: "period",
            omega,
            source,
        };
        let problem = Problem::from_state(self.params, s, 0.0, n.max(1) as f64 * period)
            .map_err(wrap)?
            .with_forcing(self.forcing(omega)?);
        Dop853::new(self.tol, self.tol)
            .map_err(wrap)?
            .solve(&problem)
            .map_err(wrap)
    }

    /// The period map `P_Ω(s)`.
    ///
    /// # Errors
    /// As [`ForcedSystem::solve_periods`].
    pub fn period_map(&self, omega: f64, s: State) -> Result<State, ForcedError> {
        Ok(self.solve_periods(omega, s, 1)?.final_state())
    }

    /// Amplitude, phase, stuck fraction and peak damper force of the period from `s` (a
    /// periodic state), from the reference's dense output: the extremes of `x` from the
    /// events (where `v = 0` exactly) and 1024 samples, the first harmonic by the periodic
    /// trapezoidal rule on 1024 nodes, the stuck time from the solution's stick pieces.
    ///
    /// # Errors
    /// As [`ForcedSystem::solve_periods`].
    pub fn measures(&self, omega: f64, s: State) -> Result<Measures, ForcedError> {
        let sol = self.solve_periods(omega, s, 1)?;
        let period = 2.0 * PI / omega;
        let forcing = self.forcing(omega)?;
        let p = &self.params;
        const N: usize = 1024;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut re, mut im, mut peak) = (0.0, 0.0, 0.0_f64);
        let at = |t: f64| sol.state_at(t.min(period)).unwrap_or(s);
        for k in 0..N {
            let t = period * k as f64 / N as f64;
            let st = at(t);
            lo = lo.min(st.x);
            hi = hi.max(st.x);
            re += st.x * (omega * t).cos();
            im -= st.x * (omega * t).sin();
            let force = system::resisting_force(p, &forcing, t, &st);
            peak = peak.max(force.abs());
        }
        for e in sol.events() {
            lo = lo.min(e.state.x);
            hi = hi.max(e.state.x);
        }
        let c1 = (2.0 * re / N as f64, 2.0 * im / N as f64);
        let bp = sol.breakpoints();
        let stuck: f64 = bp
            .windows(2)
            .filter(|w| w[1] > w[0] && sol.mode_at(0.5 * (w[0] + w[1])) == Ok(Mode::Stick))
            .fold(0.0, |acc, w| acc + (w[1] - w[0]));
        Ok(Measures {
            amplitude: 0.5 * (hi - lo),
            phase: (self.phase - c1.1.atan2(c1.0)).rem_euclid(2.0 * PI),
            first_harmonic: c1.0.hypot(c1.1),
            stuck_fraction: stuck / period,
            peak_force: peak,
        })
    }
}

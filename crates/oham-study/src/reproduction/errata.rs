//! Evidence for the errata, computed by the run (see `docs/reproduction.md`).
//!
//! - (28): the reference solution of (29), mapped to dimensional time with the corrected
//!   `t = t̄ √(k/m)` and with the printed `t = t̄ √(m/k)`, put into the dimensional equation (10)
//!   for a mass/stiffness pair with `m ≠ k`: only the corrected scaling makes (10) vanish.
//! - (41) vs (40): the printed (41) equals (40) with `v0` dropped (the paper's C1..C7, λ, ω put
//!   into (40) with `x̄'(0) = 0`), not (40) with `x̄'(0) = v0`.
//! - (42), (43) read in local time `t − t_k` instead of the printed absolute time.

use crate::StudyError;
use crate::published::{PrintedPiecewise, PrintedStep};
use oham::reference::Score;
use oham_ansatz::{Eq40, InitialState, TermSum};
use oham_model::{Candidate, Case, Jet};
use oham_reference::Solution;
use serde::Serialize;

/// The scaling check.
#[derive(Debug, Clone, Serialize)]
pub struct ScalingCheck {
    /// Mass used (dimensional).
    pub m: f64,
    /// Stiffness used.
    pub k: f64,
    /// max |residual of (10)| / k with `t = t̄ √(k/m)` (corrected).
    pub residual_corrected: f64,
    /// The same with the printed `t = t̄ √(m/k)`.
    pub residual_printed: f64,
    /// Points checked.
    pub points: usize,
}

/// (41) against (40).
#[derive(Debug, Clone, Serialize)]
pub struct Eq41Check {
    /// max |(41) − (40) with v = 0| on the step's fine-grid points.
    pub max_diff_vs_eq40_without_v0: f64,
    /// max |(41) − (40) with v = v0|.
    pub max_diff_vs_eq40_with_v0: f64,
    /// J on the step of (40) with the paper's parameters and v = v0 (x̄'(0) = v0 restored).
    #[serde(rename = "J_eq40_with_v0")]
    pub j_with_v0: f64,
    /// max |x̄ − x_ref| on the step of (40) with v0 restored.
    pub max_abs_error_with_v0: f64,
}

/// A step read in local time.
#[derive(Debug, Clone, Serialize)]
pub struct LocalReading {
    /// The paper's equation number.
    pub equation: u32,
    /// max |x̄(t − t_k) − x_ref(t)| on the step's fine-grid points.
    pub max_abs_error: f64,
    /// x̄ at the step start in this reading, minus the previous step's printed value there.
    pub jump_x: f64,
}

/// All evidence.
#[derive(Debug, Clone, Serialize)]
pub struct Evidence {
    /// (28).
    pub scaling_28: ScalingCheck,
    /// (41) vs (40).
    pub eq41_vs_eq40: Option<Eq41Check>,
    /// (42), (43) in local time.
    pub local_time_reading: Vec<LocalReading>,
}

/// A [`TermSum`] in absolute time from `t0` (memory from `t0`, no history) as a candidate.
struct SumCandidate<'a> {
    sum: &'a TermSum,
    mu: f64,
    t0: f64,
}

impl Candidate for SumCandidate<'_> {
    fn jet(&self, t: f64) -> Jet {
        let (x, dx, ddx) = self.sum.eval(t - self.t0);
        Jet {
            x,
            dx,
            ddx,
            memory: self.sum.memory(self.mu, 0.0, t - self.t0),
        }
    }
}

/// Compute the evidence. `fine`/`ref_x` are the fine grid and the reference on it.
pub fn compute(
    case: &Case,
    sol: &Solution,
    pw: &PrintedPiecewise,
    fine: &[f64],
    ref_x: &[f64],
) -> Result<Evidence, StudyError> {
    let p = case.params();
    // ---- (28)
    let (m, k) = (4.0, 1.0);
    let dim = case
        .to_dimensional(m, k)
        .map_err(StudyError::model("(28) check"))?;
    let t_end = sol.t_end();
    let residual_for = |s: f64| -> Result<f64, StudyError> {
        // x̄(t̄) = x(s t̄): ẋ = s v, ẍ = s² x'', memory ∫ μ̄ e^{−μ̄(t̄−τ̄)} ẋ(τ̄) dτ̄ by quadrature.
        let mut worst: f64 = 0.0;
        let n = 20;
        for i in 1..=n {
            let t = t_end * f64::from(i) / f64::from(n) * 0.999;
            let tb = t / s;
            let st = sol
                .state_at(t)
                .map_err(StudyError::reference("(28) check"))?;
            let mode = sol
                .mode_at(t)
                .map_err(StudyError::reference("(28) check"))?;
            let ddx = oham_model::system::rhs(p, mode, &st).v;
            let mu_bar = dim.mu_bar();
            let mut bad = None;
            // Split at the reference's event times (v has kinks there), ~0.01 per panel.
            let mut cuts = vec![0.0];
            cuts.extend(
                sol.events()
                    .iter()
                    .map(|e| e.t / s)
                    .filter(|&c| c > 0.0 && c < tb),
            );
            cuts.push(tb);
            let mut memory = 0.0;
            for w in cuts.windows(2) {
                let panels = ((w[1] - w[0]) / 0.01).ceil().max(1.0) as usize;
                let rule = oham_optim::Quadrature::new(panels, 10)
                    .map_err(StudyError::fit("(28) check: quadrature"))?;
                memory += rule.integrate(w[0], w[1], |tau| match sol.state_at(s * tau) {
                    Ok(z) => mu_bar * (-mu_bar * (tb - tau)).exp() * s * z.v,
                    Err(e) => {
                        bad.get_or_insert(e);
                        f64::NAN
                    }
                });
            }
            if let Some(e) = bad {
                return Err(StudyError::reference("(28) check")(e));
            }
            let r = dim.residual(st.x, s * s * ddx, memory, oham_model::sgn(st.v)) / dim.k();
            worst = worst.max(r.abs());
        }
        Ok(worst)
    };
    let scaling_28 = ScalingCheck {
        m,
        k,
        residual_corrected: residual_for((k / m).sqrt())?,
        residual_printed: residual_for((m / k).sqrt())?,
        points: 20,
    };

    // ---- (41) vs (40)
    let s1 = &pw.steps()[0];
    let eq41_vs_eq40 = match s1.printed_params(true) {
        Some(params) => {
            let eq = Eq40::new(p.mu()).map_err(StudyError::ansatz("Eq40"))?;
            let t0 = s1.interval[0];
            let without = eq
                .closed_form(
                    &InitialState {
                        x0: case.a(),
                        v0: 0.0,
                    },
                    &params,
                )
                .map_err(StudyError::ansatz("Eq40"))?;
            let with = eq
                .closed_form(
                    &InitialState {
                        x0: case.a(),
                        v0: case.v0(),
                    },
                    &params,
                )
                .map_err(StudyError::ansatz("Eq40"))?;
            let idx: Vec<usize> = (0..fine.len())
                .filter(|&i| fine[i] >= s1.interval[0] && fine[i] <= s1.interval[1])
                .collect();
            let md = |ts: &TermSum| {
                idx.iter()
                    .map(|&i| (ts.eval(fine[i] - t0).0 - s1.eval(fine[i])[0]).abs())
                    .fold(0.0, f64::max)
            };
            let err_with =
                Score::of_pairs(idx.iter().map(|&i| (with.eval(fine[i] - t0).0, ref_x[i]))).max_abs;
            let cand = SumCandidate {
                sum: &with,
                mu: p.mu(),
                t0,
            };
            Some(Eq41Check {
                max_diff_vs_eq40_without_v0: md(&without),
                max_diff_vs_eq40_with_v0: md(&with),
                j_with_v0: super::functional::cost(p, &cand, s1.interval[0], s1.interval[1]),
                max_abs_error_with_v0: err_with,
            })
        }
        None => None,
    };

    // ---- local-time reading
    let steps: &[PrintedStep] = pw.steps();
    let local_time_reading = (1..steps.len())
        .map(|k| {
            let s = &steps[k];
            let [a, b] = s.interval;
            let last = k + 1 == steps.len();
            let max = Score::of_pairs(
                super::in_interval(fine, a, b, last).map(|i| (s.eval(fine[i] - a)[0], ref_x[i])),
            )
            .max_abs;
            LocalReading {
                equation: s.equation,
                max_abs_error: max,
                jump_x: s.eval(0.0)[0] - steps[k - 1].eval(a)[0],
            }
        })
        .collect();
    Ok(Evidence {
        scaling_28,
        eq41_vs_eq40,
        local_time_reading,
    })
}

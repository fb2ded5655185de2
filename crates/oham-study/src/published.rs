//! The paper's published data — the §4 parameters and the printed approximations (41), (42),
//! (43), evaluated exactly as printed — from the project's one copy of them,
//! `crates/oham-study/data/published.json`, embedded in the crate ([`Published::paper`]).
//!
//! The file holds, per step, the coefficients of the form
//!
//! ```text
//! x̄(t) = [(p2 t² + p0) cos ωt + (q2 t² + q1 t + q0) sin ωt] e^{−λt}
//!      + [(r2 t² + r1 t) cos 3ωt + (s2 t² + s1 t) sin 3ωt + k] e^{−l3 t} + m cos ωt
//! ```
//!
//! with `t` the **absolute** time on every step (that is how (42) and (43) are printed: their
//! constant terms equal the previous formula's value at the step start only if read that way).
//! Nothing is corrected: the exponent `l3` is used as printed, not recomputed as 3λ.

use crate::StudyError;
use oham_ansatz::{Term, TermSum};
use oham_model::{Candidate, Jet};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The §4 parameters as listed in the JSON file.
pub type ParamsJson = oham::config::CaseValues;

/// The text of `data/published.json` (inside this package, so that `cargo package` ships it).
pub const PUBLISHED_JSON: &str = include_str!("../data/published.json");

/// How [`Published::paper`] names its origin in messages and reports.
pub const PUBLISHED_ORIGIN: &str = "data/published.json";

/// One printed step: its interval, equation number and the coefficients of the form above.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct PrintedStep {
    /// `[t_k, t_{k+1}]`.
    pub interval: [f64; 2],
    /// The paper's equation number.
    pub equation: u32,
    /// `ω`.
    pub omega: f64,
    /// `λ`.
    pub lambda: f64,
    /// The printed exponent of the second bracket (≈ 3λ).
    pub l3: f64,
    #[allow(missing_docs)]
    pub p2: f64,
    #[allow(missing_docs)]
    pub p0: f64,
    #[allow(missing_docs)]
    pub q2: f64,
    #[allow(missing_docs)]
    pub q1: f64,
    #[allow(missing_docs)]
    pub q0: f64,
    #[allow(missing_docs)]
    pub r2: f64,
    #[allow(missing_docs)]
    pub r1: f64,
    #[allow(missing_docs)]
    pub s2: f64,
    #[allow(missing_docs)]
    pub s1: f64,
    #[allow(missing_docs)]
    pub k: f64,
    #[allow(missing_docs)]
    pub m: f64,
    /// The printed C1..C7 (step 1 only).
    #[serde(rename = "C", default)]
    pub c_list: Option<BTreeMap<String, f64>>,
}

/// The whole file.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Published {
    /// Where the numbers come from.
    pub source: String,
    /// The §4 parameters.
    pub parameters: ParamsJson,
    /// The printed form, in words.
    pub form: String,
    /// The printed steps, in order.
    pub steps: Vec<PrintedStep>,
}

impl Published {
    /// The paper's data as the crate embeds it ([`PUBLISHED_JSON`]).
    ///
    /// # Errors
    /// As [`Published::parse`] (the embedded copy is valid: a test holds it).
    pub fn paper() -> Result<Self, StudyError> {
        Self::parse(PUBLISHED_JSON, PUBLISHED_ORIGIN)
    }

    /// Read and validate a file of the same form.
    ///
    /// # Errors
    /// [`StudyError::Read`] naming the file; otherwise as [`Published::parse`].
    pub fn load(path: &Path) -> Result<Self, StudyError> {
        let text = std::fs::read_to_string(path).map_err(StudyError::read(path))?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Parse and check the published data; `origin` names it in messages.
    ///
    /// # Errors
    /// [`StudyError::Json`] for text that is not of the form; [`StudyError::Invalid`] for no
    /// steps, steps that do not join, or an empty interval.
    pub fn parse(text: &str, origin: &str) -> Result<Self, StudyError> {
        let p: Published = serde_json::from_str(text).map_err(|source| StudyError::Json {
            origin: origin.to_string(),
            source,
        })?;
        let invalid = |field: String, value: String, rule| StudyError::Invalid {
            origin: origin.to_string(),
            field,
            value,
            rule,
        };
        if p.steps.is_empty() {
            return Err(invalid("steps".into(), "[]".into(), "must not be empty"));
        }
        for (i, w) in p.steps.windows(2).enumerate() {
            if w[0].interval[1] != w[1].interval[0] {
                return Err(invalid(
                    format!("steps[{}].interval", i + 1),
                    format!("{:?}", w[1].interval),
                    "must start where the previous step ends",
                ));
            }
        }
        if let Some((i, s)) = p
            .steps
            .iter()
            .enumerate()
            .find(|(_, s)| s.interval[1] <= s.interval[0])
        {
            return Err(invalid(
                format!("steps[{i}].interval"),
                format!("{:?}", s.interval),
                "must not be empty",
            ));
        }
        Ok(p)
    }

    /// The breakpoints: the first step's start, then every step's end.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut b = vec![self.steps[0].interval[0]];
        b.extend(self.steps.iter().map(|s| s.interval[1]));
        b
    }

    /// The printed step-1 parameters `[C1..C7, λ, ω]` (without `ω` if `!with_omega`), if the
    /// file lists C1..C7 (§4, above eq. (41)).
    pub fn printed_step1(&self, with_omega: bool) -> Option<Vec<f64>> {
        self.steps[0].printed_params(with_omega)
    }
}

impl PrintedStep {
    /// The eq. (40) parameters `[C1..C7, λ, ω]` as printed (without `ω` if `!with_omega`), if
    /// the step lists C1..C7 (the paper does for step 1 only).
    pub fn printed_params(&self, with_omega: bool) -> Option<Vec<f64>> {
        let c = self.c_list.as_ref()?;
        let mut p: Vec<f64> = (1..=7)
            .map(|i| c.get(&format!("C{i}")).copied())
            .collect::<Option<Vec<f64>>>()?;
        p.push(self.lambda);
        if with_omega {
            p.push(self.omega);
        }
        Some(p)
    }
}

/// `[(pc0 + pc1 t + pc2 t²) cos bt + (ps0 + ps1 t + ps2 t²) sin bt] e^{−at}` and its first two
/// derivatives.
pub fn damped_trig(pc: [f64; 3], ps: [f64; 3], a: f64, b: f64, t: f64) -> [f64; 3] {
    let poly = |c: [f64; 3]| {
        [
            c[0] + t * (c[1] + t * c[2]),
            c[1] + 2.0 * c[2] * t,
            2.0 * c[2],
        ]
    };
    let (pc, ps) = (poly(pc), poly(ps));
    let (s, c) = (b * t).sin_cos();
    let u = pc[0] * c + ps[0] * s;
    let du = (pc[1] + b * ps[0]) * c + (ps[1] - b * pc[0]) * s;
    let ddu = (pc[2] + 2.0 * b * ps[1] - b * b * pc[0]) * c
        + (ps[2] - 2.0 * b * pc[1] - b * b * ps[0]) * s;
    let e = (-a * t).exp();
    [
        u * e,
        (du - a * u) * e,
        (ddu - 2.0 * a * du + a * a * u) * e,
    ]
}

impl PrintedStep {
    /// `x̄, x̄', x̄''` of the printed formula at absolute time `t` (any `t`, not only inside the
    /// step: the jumps at the breakpoints compare neighbouring formulas there).
    pub fn eval(&self, t: f64) -> [f64; 3] {
        let w = self.omega;
        let g1 = damped_trig(
            [self.p0, 0.0, self.p2],
            [self.q0, self.q1, self.q2],
            self.lambda,
            w,
            t,
        );
        let g2 = damped_trig(
            [0.0, self.r1, self.r2],
            [0.0, self.s1, self.s2],
            self.l3,
            3.0 * w,
            t,
        );
        let g3 = damped_trig([self.k, 0.0, 0.0], [0.0; 3], self.l3, 0.0, t);
        let g4 = damped_trig([self.m, 0.0, 0.0], [0.0; 3], 0.0, w, t);
        [0, 1, 2].map(|i| g1[i] + g2[i] + g3[i] + g4[i])
    }
}

impl PrintedStep {
    /// The printed formula as an exact [`TermSum`] in absolute time (the ansatz crate's term
    /// algebra: it gives the memory integral in closed form).
    pub fn term_sum(&self) -> TermSum {
        let (w, l, l3) = (self.omega, self.lambda, self.l3);
        TermSum::from_terms(vec![
            Term::cos(self.p2, 2, -l, w),
            Term::cos(self.p0, 0, -l, w),
            Term::sin(self.q2, 2, -l, w),
            Term::sin(self.q1, 1, -l, w),
            Term::sin(self.q0, 0, -l, w),
            Term::cos(self.r2, 2, -l3, 3.0 * w),
            Term::cos(self.r1, 1, -l3, 3.0 * w),
            Term::sin(self.s2, 2, -l3, 3.0 * w),
            Term::sin(self.s1, 1, -l3, 3.0 * w),
            Term::cos(self.k, 0, -l3, 0.0),
            Term::cos(self.m, 0, 0.0, w),
        ])
    }
}

/// The printed piecewise approximation with its memory
/// `y(t) = ∫_0^t μ e^{−μ(t−τ)} x̄'(τ) dτ`, `x̄'` being each step's printed derivative on its
/// step (a jump of x̄ at a breakpoint is *not* counted as an impulse of x̄').
///
/// The memory is exact: [`TermSum::memory`] of the ansatz crate on each step, the history
/// carried as `y(t_k) e^{−μ(t − t_k)}`.
pub struct PrintedPiecewise {
    steps: Vec<PrintedStep>,
    sums: Vec<TermSum>,
    mu: f64,
    /// `y(t_k)` at each step start.
    y_start: Vec<f64>,
}

impl PrintedPiecewise {
    /// Build from the printed steps and the kernel rate `μ`.
    pub fn new(steps: &[PrintedStep], mu: f64) -> Self {
        let mut pw = Self {
            steps: steps.to_vec(),
            sums: steps.iter().map(PrintedStep::term_sum).collect(),
            mu,
            y_start: vec![0.0; steps.len()],
        };
        for k in 1..steps.len() {
            let [a, b] = steps[k - 1].interval;
            pw.y_start[k] = pw.memory_in_step(k - 1, b) + (-mu * (b - a)).exp() * pw.y_start[k - 1];
        }
        pw
    }

    /// The steps.
    pub fn steps(&self) -> &[PrintedStep] {
        &self.steps
    }

    /// `∫_{t_k}^t μ e^{−μ(t−τ)} x̄_k'(τ) dτ` (in-step memory of step `k`), exact.
    fn memory_in_step(&self, k: usize, t: f64) -> f64 {
        self.sums[k].memory(self.mu, self.steps[k].interval[0], t)
    }

    /// The jet of step `k`'s formula at `t`, memory with history.
    pub fn jet_in_step(&self, k: usize, t: f64) -> Jet {
        let (x, dx, ddx) = self.sums[k].eval(t);
        let a = self.steps[k].interval[0];
        let memory = (-self.mu * (t - a)).exp() * self.y_start[k] + self.memory_in_step(k, t);
        Jet { x, dx, ddx, memory }
    }

    /// The index of the step that owns `t`: `[t_k, t_{k+1})`, the last step closed.
    pub fn step_of(&self, t: f64) -> usize {
        self.steps
            .iter()
            .position(|s| t < s.interval[1])
            .unwrap_or(self.steps.len() - 1)
    }

    /// `x̄(t)` of the owning step.
    pub fn x(&self, t: f64) -> f64 {
        self.steps[self.step_of(t)].eval(t)[0]
    }
}

/// Step `k` of the printed formula as a [`Candidate`] (for the optimiser's functional).
pub struct StepCandidate<'a> {
    /// The piecewise formula.
    pub pw: &'a PrintedPiecewise,
    /// The step.
    pub k: usize,
}

impl Candidate for StepCandidate<'_> {
    fn jet(&self, t: f64) -> Jet {
        self.pw.jet_in_step(self.k, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damped_trig_derivatives_match_differences() {
        let (pc, ps, a, b) = ([0.3, -1.2, 0.7], [2.0, 0.5, -0.4], 0.37, 2.9);
        for &t in &[0.0, 0.4, 1.7, 5.2] {
            let h = 1e-5;
            let f = |t| damped_trig(pc, ps, a, b, t);
            let d1 = (f(t + h)[0] - f(t - h)[0]) / (2.0 * h);
            let d2 = (f(t + h)[1] - f(t - h)[1]) / (2.0 * h);
            let g = f(t);
            assert!((g[1] - d1).abs() < 1e-7 * (1.0 + d1.abs()), "t = {t}");
            assert!((g[2] - d2).abs() < 1e-7 * (1.0 + d2.abs()), "t = {t}");
        }
    }

    fn load() -> Published {
        Published::paper().expect("the embedded data/published.json is valid")
    }

    #[test]
    fn term_sum_agrees_with_direct_evaluation() {
        for s in &load().steps {
            let ts = s.term_sum();
            for i in 0..=20 {
                let t = s.interval[0] + (s.interval[1] - s.interval[0]) * f64::from(i) / 20.0;
                let (a, b, c) = ts.eval(t);
                let d = s.eval(t);
                for (u, v) in [a, b, c].iter().zip(d) {
                    assert!(
                        (u - v).abs() < 1e-10 * (1.0 + v.abs()),
                        "eq. {} t = {t}: {u} vs {v}",
                        s.equation
                    );
                }
            }
        }
    }

    #[test]
    fn memory_agrees_with_quadrature() {
        let p = load();
        let mu = p.parameters.mu;
        let pw = PrintedPiecewise::new(&p.steps, mu);
        let rule = oham_optim::Quadrature::new(400, 20).unwrap();
        for (k, t) in [(0, 1.3), (1, 4.1), (1, 6.9), (2, 9.0)] {
            // ∫_0^t μ e^{−μ(t−τ)} x̄'(τ) dτ, each step's formula on its own step.
            let mut y = 0.0;
            for (j, s) in p.steps.iter().enumerate().take(k + 1) {
                let (a, b) = (s.interval[0], if j == k { t } else { s.interval[1] });
                y += rule.integrate(a, b, |tau| mu * (-mu * (t - tau)).exp() * s.eval(tau)[1]);
            }
            let got = pw.jet_in_step(k, t).memory;
            assert!(
                (got - y).abs() < 1e-10 * (1.0 + y.abs()),
                "t = {t}: {got} vs {y}"
            );
        }
    }

    #[test]
    fn memory_satisfies_its_ode() {
        // y' = μ (x̄' − y) inside a step, checked by central differences.
        let p = load();
        let pw = PrintedPiecewise::new(&p.steps, p.parameters.mu);
        for (k, t) in [(0, 1.3), (1, 4.1), (2, 9.0)] {
            let h = 1e-4;
            let dy =
                (pw.jet_in_step(k, t + h).memory - pw.jet_in_step(k, t - h).memory) / (2.0 * h);
            let j = pw.jet_in_step(k, t);
            let rhs = p.parameters.mu * (j.dx - j.memory);
            assert!(
                (dy - rhs).abs() < 1e-5 * (1.0 + rhs.abs()),
                "t = {t}: {dy} vs {rhs}"
            );
        }
    }
}

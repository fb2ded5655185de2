//! `--emit-config`: the `oham simulate` / `oham fit` config of a mass on a spring with the
//! identified damper.
//!
//! The system is eq. (10) with the identified damper force `F_d` (in SI):
//!
//! ```text
//! m ẍ + k x + α k x³ + F_d = 0,   x(0) = A,  ẋ(0) = v̇0
//! ```
//!
//! written dimensionless by the corrected scaling (28), `t = ω_n t̄`, `ω_n = √(k/m)`, and
//! division by `k` (eqs. (10)–(11) → (29)–(30)): `c = c̄/(2√(km))`, `μ = μ̄/ω_n`,
//! `β = fc/k`, `f0 = f̄0/k`, `c0 = c̄0/√(km)`, Herschel–Bulkley `consistency = k_HB ω_n^{1/m}/k`
//! (same `flow_index`), `added_mass = m_f/m`, `v0 = v̇0/ω_n`. The emitted `[model]` is
//! dimensionless, with the scaling printed beside it as comments. Laws with an internal state
//! (Bingham body, Gamota–Filisko, Bouc–Wen) cannot be simulated yet.

use crate::error::IdentifyError;
use crate::fit::LawFit;
use crate::laws::LawKind;
use oham_model::{DamperLaw, Params, Scaling};

/// The user's side of the emitted system.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmitOptions {
    /// Mass `m` (kg), `> 0`.
    pub mass: f64,
    /// Spring stiffness `k` (N/m), `> 0`.
    pub stiffness: f64,
    /// Cubic coefficient `α` of eq. (10) (1/m²), default 0.
    pub alpha: f64,
    /// Initial displacement `A` (m).
    pub x0: f64,
    /// Initial velocity (m/s).
    pub v0: f64,
    /// Dimensionless end time of the simulation.
    pub t_end: f64,
}

/// The dimensionless [`Params`] of the emitted system for an identified law's SI [`Params`]
/// (the damper) on the user's spring.
///
/// # Errors
/// [`IdentifyError::EmitValue`] for a mass or stiffness not finite and positive, or a
/// non-finite `α`, `A`, `v0`; [`IdentifyError::Model`] if the model rejects a value.
pub fn dimensionless(damper: &Params, o: &EmitOptions, law: &str) -> Result<Params, IdentifyError> {
    for (field, v) in [("mass", o.mass), ("k", o.stiffness), ("t_end", o.t_end)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(IdentifyError::EmitValue {
                field,
                value: v,
                rule: "must be finite and > 0",
            });
        }
    }
    for (field, v) in [("alpha", o.alpha), ("x0", o.x0), ("v0", o.v0)] {
        if !v.is_finite() {
            return Err(IdentifyError::EmitValue {
                field,
                value: v,
                rule: "must be finite",
            });
        }
    }
    let model = |e| IdentifyError::Model {
        law: law.to_string(),
        source: e,
    };
    let (m, k) = (o.mass, o.stiffness);
    let s = Scaling::new(m, k).map_err(model)?;
    let wn = s.omega_n();
    let km = (k * m).sqrt();
    // Params carries the memory as 2c·y: its c is c̄/2 (see LawSpec::params).
    let c_bar = 2.0 * damper.c();
    let mut p = Params::new(
        c_bar / (2.0 * km),
        damper.mu() / wn,
        o.alpha,
        damper.yield_force() / k,
        damper.damper_offset() / k,
    )
    .map_err(model)?;
    if damper.c0() != 0.0 {
        p = p.with_viscous(damper.c0() / km).map_err(model)?;
    }
    if damper.consistency() != 0.0 {
        let mi = damper.flow_index();
        p = p
            .with_herschel_bulkley(damper.consistency() * wn.powf(1.0 / mi) / k, mi)
            .map_err(model)?;
    }
    if damper.added_mass() != 0.0 {
        p = p.with_added_mass(damper.added_mass() / m).map_err(model)?;
    }
    Ok(p)
}

/// The TOML text of the emitted config for `fit` (its SI damper) on the user's system.
///
/// # Errors
/// [`IdentifyError::NotSimulable`] for a law with an internal state; as [`dimensionless`].
pub fn emit_config(fit: &LawFit, o: &EmitOptions, source: &str) -> Result<String, IdentifyError> {
    let label = fit.spec.label();
    if fit.spec.kind.has_internal_state() {
        return Err(IdentifyError::NotSimulable {
            law: label,
            reason: "has an internal state: simulating a mass with it is not implemented yet (only paper, bingham, herschel-bulkley)",
        });
    }
    let damper =
        fit.spec
            .params(&fit.theta, &fit.lin)?
            .ok_or_else(|| IdentifyError::NotSimulable {
                law: label.clone(),
                reason: "has no DamperLaw form",
            })?;
    emit_params(&damper, fit.spec.kind, o, &label, source)
}

/// [`emit_config`] from an SI damper directly (e.g. one evaluated by eq. (4) at a current).
///
/// # Errors
/// As [`dimensionless`].
pub fn emit_params(
    damper: &Params,
    kind: LawKind,
    o: &EmitOptions,
    label: &str,
    source: &str,
) -> Result<String, IdentifyError> {
    let p = dimensionless(damper, o, label)?;
    let s = Scaling::new(o.mass, o.stiffness).map_err(|e| IdentifyError::Model {
        law: label.to_string(),
        source: e,
    })?;
    let wn = s.omega_n();
    let law = match kind {
        LawKind::HerschelBulkley if p.consistency() != 0.0 => "herschel-bulkley",
        _ if p.c0() != 0.0 => "bingham",
        _ => "paper",
    };
    let mut t = String::new();
    t.push_str(&format!(
        "# Emitted by `oham identify --emit-config` from the {label} fit of {source}.\n\
         # System (eq. (10)): m ẍ + k x + α k x³ + F_d = 0 with the identified damper F_d,\n\
         # m = {m} kg, k = {k} N/m, α = {a} 1/m², made dimensionless by the corrected eq. (28):\n\
         # t = ω_n t̄, ω_n = √(k/m) = {wn} rad/s; forces divided by k (β = fc/k, f0 = f̄0/k),\n\
         # c = c̄/(2√(km)), μ = μ̄/ω_n, c0 = c̄0/√(km), consistency = k_HB ω_n^(1/m)/k,\n\
         # added_mass = m_f/m, v0 = ẋ(0)/ω_n; x stays in metres.\n",
        m = o.mass,
        k = o.stiffness,
        a = o.alpha,
    ));
    t.push_str("[model]\n");
    t.push_str(&format!("law = \"{law}\"\n"));
    t.push_str(&format!(
        "c = {:e}    # c̄ = {:e} N s/m\n",
        p.c(),
        2.0 * damper.c()
    ));
    t.push_str(&format!(
        "mu = {:e}    # μ̄ = {:e} 1/s\n",
        p.mu(),
        damper.mu()
    ));
    t.push_str(&format!("alpha = {:e}\n", p.alpha()));
    t.push_str(&format!(
        "beta = {:e}    # fc = {:e} N\n",
        p.beta(),
        damper.yield_force()
    ));
    t.push_str(&format!(
        "f0 = {:e}    # f̄0 = {:e} N\n",
        p.f0(),
        damper.damper_offset()
    ));
    if p.c0() != 0.0 {
        t.push_str(&format!(
            "c0 = {:e}    # c̄0 = {:e} N s/m\n",
            p.c0(),
            damper.c0()
        ));
    }
    if p.consistency() != 0.0 {
        t.push_str(&format!(
            "consistency = {:e}    # k_HB = {:e} N (s/m)^(1/m)\nflow_index = {:e}\n",
            p.consistency(),
            damper.consistency(),
            p.flow_index()
        ));
    }
    if p.added_mass() != 0.0 {
        t.push_str(&format!(
            "added_mass = {:e}    # m_f = {:e} kg\n",
            p.added_mass(),
            damper.added_mass()
        ));
    }
    t.push_str(&format!("A = {:e}    # m\n", o.x0));
    t.push_str(&format!(
        "v0 = {:e}    # ẋ(0) = {:e} m/s\n",
        o.v0 / wn,
        o.v0
    ));
    t.push_str(&format!(
        "\n[time]\nt_end = {:e}    # t̄_end = {:e} s\n",
        o.t_end,
        o.t_end / wn
    ));
    Ok(t)
}

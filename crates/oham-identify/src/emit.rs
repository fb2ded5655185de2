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

/// The end time an emitted config runs to when none is asked for (dimensionless; a free-decay
/// config runs to the record's length instead).
pub const DEFAULT_T_END: f64 = 10.0;

/// The user's side of the emitted system.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmitOptions {
    /// Mass `m` (kg), `> 0`: required for a rig config (`--mass`); a free-decay config
    /// identifies `ω_n` (or is given `m` and `k` in its own table) and refuses it.
    pub mass: Option<f64>,
    /// Spring stiffness `k` (N/m), `> 0`: as `mass` (`--stiffness`).
    pub stiffness: Option<f64>,
    /// Cubic coefficient `α` of eq. (10) (1/m²), default 0.
    pub alpha: f64,
    /// Initial displacement `A` (m).
    pub x0: f64,
    /// Initial velocity (m/s).
    pub v0: f64,
    /// Dimensionless end time of the simulation; `None`: [`DEFAULT_T_END`] (rig), the
    /// record's length (free decay).
    pub t_end: Option<f64>,
}

impl EmitOptions {
    /// The mass and stiffness, required here.
    ///
    /// # Errors
    /// [`IdentifyError::EmitMissing`] naming the missing option.
    pub fn mass_and_stiffness(&self) -> Result<(f64, f64), IdentifyError> {
        let mass = self
            .mass
            .ok_or(IdentifyError::EmitMissing { option: "--mass" })?;
        let k = self.stiffness.ok_or(IdentifyError::EmitMissing {
            option: "--stiffness",
        })?;
        Ok((mass, k))
    }
}

/// `t_end` as asked for (or `default`), checked finite and `> 0`.
///
/// # Errors
/// [`IdentifyError::EmitValue`] naming `t_end`.
pub fn checked_t_end(o: &EmitOptions, default: f64) -> Result<f64, IdentifyError> {
    let v = o.t_end.unwrap_or(default);
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(IdentifyError::EmitValue {
            field: "t_end",
            value: v,
            rule: "must be finite and > 0",
        })
    }
}

/// The dimensionless [`Params`] of the emitted system for an identified law's SI [`Params`]
/// (the damper) on the user's spring.
///
/// # Errors
/// [`IdentifyError::EmitMissing`] without a mass or stiffness; [`IdentifyError::EmitValue`]
/// for a mass, stiffness or `t_end` not finite and positive, or a non-finite `α`, `A`, `v0`;
/// [`IdentifyError::Model`] if the model rejects a value.
pub fn dimensionless(damper: &Params, o: &EmitOptions, law: &str) -> Result<Params, IdentifyError> {
    let (m, k) = o.mass_and_stiffness()?;
    for (field, v) in [("mass", m), ("k", k)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(IdentifyError::EmitValue {
                field,
                value: v,
                rule: "must be finite and > 0",
            });
        }
    }
    checked_t_end(o, DEFAULT_T_END)?;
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
    let (mass, stiffness) = o.mass_and_stiffness()?;
    let t_end = checked_t_end(o, DEFAULT_T_END)?;
    let s = Scaling::new(mass, stiffness).map_err(|e| IdentifyError::Model {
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
        m = mass,
        k = stiffness,
        a = o.alpha,
    ));
    if o.v0 == 0.0 && oham_model::system::can_hold(&p, o.x0, 0.0) {
        // Not an error (a damper holding its mass is a motion), but a user who emitted a
        // config to watch it move should know before running it.
        t.push_str(
            "# Note: the start (A, v0) is at rest inside the friction band (|x + αx³ + f0| ≤ β):\n\
             # the mass never moves. Give --x0 or --v0 beyond it to see the damper work.\n",
        );
    }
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
        t_end,
        t_end / wn
    ));
    Ok(t)
}

/// The `--emit-config` options a free-decay config refuses: a free-decay record fixes the
/// spring (`α`), the initial state and the time scale, so `--mass`, `--stiffness`, `--cubic`,
/// `--x0` and `--v0` do not apply (checked before any fit runs).
///
/// # Errors
/// [`IdentifyError::NotForDecay`] naming the first such option given.
pub fn refuse_for_decay(o: &EmitOptions) -> Result<(), IdentifyError> {
    let given = [
        ("--mass", o.mass.is_some()),
        ("--stiffness", o.stiffness.is_some()),
        ("--cubic", o.alpha != 0.0),
        ("--x0", o.x0 != 0.0),
        ("--v0", o.v0 != 0.0),
    ];
    match given.iter().find(|(_, g)| *g) {
        Some(&(option, _)) => Err(IdentifyError::NotForDecay { option }),
        None => Ok(()),
    }
}

/// The TOML text of the `oham simulate` / `oham fit` config of a free-decay fit: the
/// identified case of eqs. (29)–(30) itself (the `paper` law; `x` in metres, so `α` is in
/// 1/m² and `β`, `f0`, `A`, `v0` in m), with `ω_n` — identified or given — printed beside it.
/// `t_end` defaults to the record's length `ω_n (t_last − t_0)`.
///
/// # Errors
/// As [`refuse_for_decay`]; [`IdentifyError::EmitValue`] for a bad `t_end`.
pub fn emit_decay(
    result: &crate::decay::DecayResult,
    o: &EmitOptions,
) -> Result<String, IdentifyError> {
    refuse_for_decay(o)?;
    let (fit, t) = (&result.fit, &result.record.t);
    let wn = fit.params.omega_n;
    let seconds = match (t.first(), t.last()) {
        (Some(a), Some(b)) => b - a,
        _ => f64::NAN,
    };
    let t_end = checked_t_end(o, wn * seconds)?;
    let identified = fit.estimates.iter().any(|e| e.name == "omega_n");
    let (case, p) = (fit.params.case, fit.params.case.params());
    let mut s = format!(
        "# Emitted by `oham identify --emit-config` from the free-decay fit of {}.\n\
         # Eq. (29) as identified: t = ω_n t̄ with ω_n = {wn} rad/s ({}); x in metres, so\n\
         # α is in 1/m², β, f0 and A in m, and v0 = ẋ(0)/ω_n in m.\n\
         [model]\nlaw = \"paper\"\n",
        result.record.path.display(),
        if identified { "identified" } else { "given" },
    );
    s.push_str(&format!("c = {:e}\n", p.c()));
    s.push_str(&format!(
        "mu = {:e}    # μ̄ = {:e} 1/s\n",
        p.mu(),
        p.mu() * wn
    ));
    s.push_str(&format!("alpha = {:e}\n", p.alpha()));
    s.push_str(&format!("beta = {:e}\n", p.beta()));
    s.push_str(&format!("f0 = {:e}\n", p.f0()));
    s.push_str(&format!("A = {:e}    # m\n", case.a()));
    s.push_str(&format!(
        "v0 = {:e}    # ẋ(0) = {:e} m/s\n",
        case.v0(),
        case.v0() * wn
    ));
    s.push_str(&format!(
        "\n[time]\nt_end = {t_end:e}    # t̄_end = {:e} s\n",
        t_end / wn
    ));
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A start at rest inside the friction band is said in the emitted file (the mass never
    /// moves); one beyond it, or with a velocity, is not.
    #[test]
    fn a_start_the_friction_holds_is_noted() {
        // SI damper: c̄ = 100 N s/m (Params' c is c̄/2), μ̄ = 80 1/s, fc = 400 N, f̄0 = 10 N.
        let damper = Params::new(50.0, 80.0, 0.0, 400.0, 10.0).unwrap();
        let opts = |x0: f64, v0: f64| EmitOptions {
            mass: Some(20.0),
            stiffness: Some(40_000.0),
            alpha: 0.0,
            x0,
            v0,
            t_end: None,
        };
        let note = "the mass never moves";
        let emit = |o: &EmitOptions| emit_params(&damper, LawKind::Paper, o, "paper", "t").unwrap();
        // β = fc/k = 0.01 m, f0 = 2.5e-4 m: x0 = 0 and 0.005 m are held, 0.3 m is not.
        assert!(emit(&opts(0.0, 0.0)).contains(note));
        // Every line of the note is a comment from its first column.
        assert!(
            emit(&opts(0.0, 0.0)).lines().all(|l| !l.starts_with(' ')),
            "an indented line"
        );
        assert!(emit(&opts(0.005, 0.0)).contains(note));
        assert!(!emit(&opts(0.3, 0.0)).contains(note));
        assert!(!emit(&opts(0.0, 0.1)).contains(note));
    }
}

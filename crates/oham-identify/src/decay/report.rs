//! A record's report entry.

use crate::laws::Dims;
use crate::report::{FileReport, FitReport, ParamReport};
use oham_model::EventKind;
use std::collections::BTreeMap;

use super::{DecayFit, DecayRecord, LAW, LENGTH, NAMES, OMEGA, TimeScale};

/// The dimension of parameter `j` of [`NAMES`].
fn dims(j: usize) -> Dims {
    Dims {
        f: 0.0,
        l: LENGTH[j],
        t: if j == OMEGA { -1.0 } else { 0.0 },
    }
}

/// A record's report entry: the same keys as a rig file's, one fit labelled [`LAW`].
pub fn decay_report(rec: &DecayRecord, fit: &DecayFit, time_scale: TimeScale) -> FileReport {
    let u = &rec.units;
    let mut parameters = BTreeMap::new();
    let mut at_bound = Vec::new();
    for e in &fit.estimates {
        let Some(j) = NAMES.iter().position(|n| *n == e.name) else {
            continue;
        };
        parameters.insert(
            e.name.to_string(),
            ParamReport::from_estimate(e, &dims(j), u),
        );
        if e.at_bound {
            at_bound.push(e.name.to_string());
        }
    }
    let mut notes = rec.notes.clone();
    notes.push(format!(
        "free decay: eq. (29) fitted in t = ω_n (t̄ − {} {}), memory from rest at the first sample",
        rec.t[0] / u.t.si,
        u.t.name
    ));
    let mut conditions = BTreeMap::new();
    if let TimeScale::Given { mass, stiffness } = time_scale {
        conditions.insert("mass".to_string(), mass);
        conditions.insert("stiffness".to_string(), stiffness);
        let p = fit.params.case.params();
        notes.push(format!(
            "ω_n = √(k/m) = {:.6} 1/s given; dimensional (10): c̄ = 2c√(km) = {:.6e} N s/m, μ̄ = μ ω_n = {:.6e} 1/s, \
             friction k β = {:.6e} N, offset k f0 = {:.6e} N, cubic α k = {:.6e} N/m³",
            fit.params.omega_n,
            2.0 * p.c() * (stiffness * mass).sqrt(),
            p.mu() * fit.params.omega_n,
            stiffness * p.beta(),
            stiffness * p.f0(),
            stiffness * p.alpha()
        ));
    }
    let count = |kind: EventKind| fit.events.iter().filter(|e| e.1 == kind).count();
    let mut motion = format!(
        "fitted motion: {} reversals, {} sticks, {} slips",
        count(EventKind::Reversal),
        count(EventKind::Stick),
        count(EventKind::Slip)
    );
    if let Some(&(ts, _, xs)) = fit.events.iter().rev().find(|e| e.1 == EventKind::Stick) {
        motion.push_str(&format!(
            "; last stick at t = {:.6} {} (x = {:.6} {})",
            ts / u.t.si,
            u.t.name,
            xs / u.x.si,
            u.x.name
        ));
    }
    notes.push(motion);
    FileReport {
        file: rec.path.display().to_string(),
        conditions,
        samples: rec.t.len(),
        scored_from: 0,
        notes,
        fits: vec![FitReport {
            law: LAW.into(),
            parameters,
            scores: fit.scores,
            search: fit.search,
            at_bound,
            simulable: true,
        }],
        best: LAW.into(),
    }
}

//! Measurements held in memory (NumPy arrays from Python, a caller's own reader): the same
//! rules and the same derived quantities as a data file ([`crate::data`]), with errors that
//! name the record, the array and the index instead of the file, line and column.
//!
//! An [`Arrays`] is what one rig file holds after reading: the samples `t, x, (v), F` in the
//! units of [`Arrays::units`], the conditions a file name or a config table would give
//! (`current`, `field`, `amplitude`, `frequency`, …), and how to read it (the skipped start, the
//! derivative). [`Arrays::measurement`] checks it — every sample finite, `t` strictly
//! increasing, equal lengths, the settings' rules — and takes the steps every record takes
//! (`data::prepare`: the excitation frequency, the derived velocity and acceleration, the
//! scored window, at least one cycle scored). Arrays holding a file's columns give the
//! measurement of that file bit for bit.

use crate::data::{Differentiator, Measurement, Reading, Samples, SignRule, Skip, Units, prepare};
use crate::error::IdentifyError;
use std::collections::BTreeMap;
use std::path::Path;

/// One record's samples in memory, with its conditions and how to read it.
#[derive(Debug, Clone, PartialEq)]
pub struct Arrays {
    /// The record's name: the report's `file`, and how errors name it.
    pub name: String,
    /// Time.
    pub t: Vec<f64>,
    /// Piston displacement.
    pub x: Vec<f64>,
    /// Piston velocity, if measured (else derived from `x`).
    pub v: Option<Vec<f64>>,
    /// Damper force.
    pub f: Vec<f64>,
    /// The units of `t`, `x`, `v`, `F` (SI by default).
    pub units: Units,
    /// The start-up part left out of the score.
    pub skip: Skip,
    /// The derivative used where `v` (or the acceleration) is not measured.
    pub differentiator: Differentiator,
    /// The value of `sgn v` the laws regress on.
    pub sign: SignRule,
    /// Whether the internal states are integrated along `x` smoothed where its noise is
    /// resolved ([`Measurement::state_path`]; default true).
    pub smooth_x: bool,
    /// Conditions (`current`, `field`, `amplitude`, `frequency` in Hz, …); a `frequency` is
    /// used for cycles and starts instead of the one estimated from `x`.
    pub conditions: BTreeMap<String, f64>,
}

impl Arrays {
    /// A record in SI, scored whole, no conditions, the default derivative.
    pub fn new(name: &str, t: Vec<f64>, x: Vec<f64>, v: Option<Vec<f64>>, f: Vec<f64>) -> Self {
        Arrays {
            name: name.to_string(),
            t,
            x,
            v,
            f,
            units: Units::default(),
            skip: Skip::Cycles(0.0),
            differentiator: Differentiator::default(),
            sign: SignRule::default(),
            smooth_x: true,
            conditions: BTreeMap::new(),
        }
    }

    /// Check the record and prepare it as a file is prepared (module docs);
    /// `need_acceleration` derives `a` from `v` (a law with inertia).
    ///
    /// # Errors
    /// [`IdentifyError::ArrayLength`], [`IdentifyError::ArrayNotFinite`],
    /// [`IdentifyError::ArrayTimeNotIncreasing`] naming the array and the index;
    /// [`IdentifyError::ArraySetting`] for a skip, half-width or condition that breaks its
    /// rule (skip finite and ≥ 0, half-width in `1..=10000`, conditions finite, a `frequency`
    /// above 0); then as a file, [`IdentifyError::NoFrequency`] and
    /// [`IdentifyError::TooFewCycles`].
    pub fn measurement(&self, need_acceleration: bool) -> Result<Measurement, IdentifyError> {
        let name = &self.name;
        let setting = |field: &str, value: f64, rule| IdentifyError::ArraySetting {
            name: name.clone(),
            field: field.to_string(),
            value,
            rule,
        };
        match self.skip {
            Skip::Cycles(c) => Skip::cycles(c).map_err(|r| setting("skip_cycles", c, r))?,
            Skip::Seconds(s) => Skip::seconds(s).map_err(|r| setting("skip", s, r))?,
        };
        if let Some(h) = self.differentiator.half_width {
            let h = i64::try_from(h).unwrap_or(i64::MAX);
            Differentiator::with_half_width(h).map_err(|r| setting("half_width", h as f64, r))?;
        }
        for (k, &value) in &self.conditions {
            if !value.is_finite() {
                return Err(setting(k, value, "must be finite"));
            }
        }
        if let Some(&fr) = self.conditions.get("frequency")
            && fr <= 0.0
        {
            return Err(setting("frequency", fr, "must be > 0 (hertz)"));
        }
        let n = self.t.len();
        let mut arrays: Vec<(&'static str, &[f64], f64)> = vec![
            ("t", &self.t, self.units.t.si),
            ("x", &self.x, self.units.x.si),
        ];
        if let Some(v) = &self.v {
            arrays.push(("v", v, self.units.v.si));
        }
        arrays.push(("F", &self.f, self.units.f.si));
        let mut si = Vec::with_capacity(arrays.len());
        for (array, values, scale) in arrays {
            if values.len() != n {
                return Err(IdentifyError::ArrayLength {
                    name: name.clone(),
                    array,
                    len: values.len(),
                    expected: n,
                });
            }
            if let Some(index) = values.iter().position(|v| !v.is_finite()) {
                return Err(IdentifyError::ArrayNotFinite {
                    name: name.clone(),
                    array,
                    index,
                    value: values[index],
                });
            }
            // The same product as a file's reading, value by value.
            si.push(values.iter().map(|&v| v * scale).collect::<Vec<f64>>());
        }
        let t = si.remove(0);
        if let Some(k) = (1..n).find(|&k| t[k] <= t[k - 1]) {
            return Err(IdentifyError::ArrayTimeNotIncreasing {
                name: name.clone(),
                index: k,
                previous: self.t[k - 1],
                value: self.t[k],
            });
        }
        let x = si.remove(0);
        let v = self.v.as_ref().map(|_| si.remove(0));
        let f = si.remove(0);
        let reading = Reading {
            units: &self.units,
            skip: self.skip,
            differentiator: self.differentiator,
            sign: self.sign,
            smooth_x: self.smooth_x,
        };
        prepare(
            Path::new(name),
            Samples { t, x, v, f },
            self.conditions.clone(),
            &reading,
            need_acceleration,
        )
    }
}

//! The frequency response of a harmonically forced damper (`oham response`): the periodic
//! steady state against `Ω` by pseudo-arclength continuation (`oham::forced`).

use serde::Serialize;

use crate::config::Config;
use crate::error::Error;
use oham_forced::{
    ContinuationSettings, ForcedSystem, Response, ShootSettings, continue_response, settle, shoot,
};
use oham_model::State;

/// The reference tolerance of every period solve (rtol = atol).
pub const RESPONSE_TOL: f64 = 1e-10;
/// Shooting's periodicity tolerance `‖P(s) − s‖∞`.
pub const PERIODICITY_TOL: f64 = 1e-9;

/// One point of the response curve (the JSON schema of `oham response`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResponsePoint {
    /// Forcing frequency `Ω` ((29)'s time).
    pub omega: f64,
    /// Half the peak-to-peak displacement over one steady period.
    pub amplitude: f64,
    /// Phase of the first harmonic of `x` behind the forcing, in `[0, 2π)`.
    pub phase: f64,
    /// Fraction of each period spent stuck.
    pub stuck_fraction: f64,
    /// Peak damper force over the period.
    pub peak_force: f64,
    /// Whether a period-`T` steady state was found (shooting converged).
    pub periodic: bool,
    /// Every Floquet multiplier inside the unit circle.
    pub stable: bool,
    /// The Floquet multipliers `[re, im]`, by modulus descending.
    pub multipliers: Vec<[f64; 2]>,
    /// OHAM's error against the shooting solution: `null` (OHAM under forcing is not
    /// implemented).
    pub oham_error: Option<f64>,
    /// Index of the piece of the curve between turning points.
    pub branch: usize,
    /// A fold lies between this point and the next.
    pub turning_point: bool,
    /// What the transient settled into where no period-`T` state was found
    /// (`"subharmonic-2"`, `"not-periodic"`), else `null`.
    pub note: Option<String>,
}

/// The response curve: points in arclength order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ResponseReport {
    /// The points.
    pub points: Vec<ResponsePoint>,
    /// Whether the curve reached the end of the frequency range.
    pub complete: bool,
}

fn system(cfg: &Config) -> Result<ForcedSystem, Error> {
    let f = cfg.forcing.as_ref().ok_or_else(|| {
        Error::invalid(
            "forcing",
            "missing",
            "oham response needs a [forcing] table",
        )
    })?;
    match (f.kind.as_str(), f.forcing.harmonic_terms()) {
        ("harmonic", [h]) => Ok(ForcedSystem::new(
            *cfg.case.params(),
            h.amplitude,
            h.phase,
            RESPONSE_TOL,
        )?),
        _ => Err(Error::invalid(
            "forcing.kind",
            &f.kind,
            "oham response needs kind = \"harmonic\" (its frequency is swept)",
        )),
    }
}

fn point(
    sys: &ForcedSystem,
    omega: f64,
    state: State,
    multipliers: &[oham_forced::Multiplier],
    stable: bool,
) -> Result<ResponsePoint, Error> {
    let m = sys.measures(omega, state)?;
    Ok(ResponsePoint {
        omega,
        amplitude: m.amplitude,
        phase: m.phase,
        stuck_fraction: m.stuck_fraction,
        peak_force: m.peak_force,
        periodic: true,
        stable,
        multipliers: multipliers.iter().map(|l| [l.re, l.im]).collect(),
        oham_error: None,
        branch: 0,
        turning_point: false,
        note: None,
    })
}

/// The response from `from` to `to` with density `n` (`from == to`, `n = 1`: the steady state
/// at one frequency reached from the config's initial state). The first state is the
/// steady state after the transient from `(A, v0, 0)` (period-to-period test 1e-8, at most
/// 400 periods), polished by shooting; `progress(done, max)` after every point.
///
/// # Errors
/// [`Error::Invalid`] without a harmonic `[forcing]` table or for a bad range;
/// [`Error::Forced`] when the steady state or the curve fails.
pub fn response(
    cfg: &Config,
    from: f64,
    to: f64,
    n: usize,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<ResponseReport, Error> {
    let sys = system(cfg)?;
    if !(from.is_finite() && from > 0.0 && to.is_finite() && to > 0.0) || n == 0 {
        return Err(Error::invalid(
            "--omega",
            format!("{from}:{to}:{n}"),
            "needs FROM, TO finite and > 0 and N >= 1",
        ));
    }
    let start = State::new(cfg.case.a(), cfg.case.v0(), 0.0);
    let tr = settle(&sys, from, start, 400, 1e-8)?;
    if from == to || n == 1 {
        let note = match tr.response {
            Response::Periodic => None,
            Response::Subharmonic { order } => Some(format!("subharmonic-{order}")),
            Response::NotPeriodic => Some("not-periodic".to_string()),
        };
        let settings = ShootSettings {
            tol: PERIODICITY_TOL,
            ..ShootSettings::default()
        };
        let pt = match (note, shoot(&sys, from, tr.state, &settings)) {
            (None, Ok(sh)) => point(&sys, from, sh.state, &sh.multipliers, sh.stable)?,
            (note, _) => {
                let mut p = point(&sys, from, tr.state, &[], false)?;
                p.periodic = false;
                p.note = note.or(Some("not-periodic".to_string()));
                p
            }
        };
        progress(1, 1);
        return Ok(ResponseReport {
            points: vec![pt],
            complete: true,
        });
    }
    let mut set = ContinuationSettings::new(from, to, n)?;
    set.shoot.tol = PERIODICITY_TOL;
    let curve = continue_response(&sys, &set, tr.state, progress)?;
    let points = curve
        .points
        .iter()
        .map(|c| {
            let mut p = point(&sys, c.omega, c.state, &c.multipliers, c.stable)?;
            p.branch = c.branch;
            p.turning_point = c.turning_point;
            Ok(p)
        })
        .collect::<Result<Vec<_>, Error>>()?;
    Ok(ResponseReport {
        points,
        complete: curve.complete,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const CFG: &str = "[model]\nc = 0.1\nmu = 2.0\nalpha = 0.0\nbeta = 0.3\nf0 = 0.0\nA = 0.0\nv0 = 0.0\n[time]\nt_end = 5.0\n[forcing]\nkind = \"harmonic\"\namplitude = 0.4\nfrequency = 0.5\n";

    #[test]
    fn one_frequency_and_a_curve() {
        let cfg = Config::from_toml(CFG, "t").unwrap();
        let one = response(&cfg, 0.5, 0.5, 1, &mut |_, _| {}).unwrap();
        let p = &one.points[0];
        assert!(p.periodic && p.stable && p.note.is_none());
        assert!(p.stuck_fraction > 0.0 && p.stuck_fraction < 1.0, "{p:?}");
        assert!((0.0..2.0 * std::f64::consts::PI).contains(&p.phase));
        let curve = response(&cfg, 0.5, 1.5, 10, &mut |_, _| {}).unwrap();
        assert!(curve.complete);
        assert!(curve.points.len() >= 10);
        assert!(curve.points.windows(2).all(|w| w[1].omega > w[0].omega));
        assert!((curve.points[0].amplitude - p.amplitude).abs() <= 1e-8);
    }

    #[test]
    fn needs_a_harmonic_forcing() {
        let free = CFG.split("[forcing]").next().unwrap();
        let cfg = Config::from_toml(free, "t").unwrap();
        match response(&cfg, 0.5, 1.0, 5, &mut |_, _| {}) {
            Err(Error::Invalid { field, .. }) => assert_eq!(field, "forcing"),
            other => panic!("{other:?}"),
        }
        let cfg = Config::from_toml(CFG, "t").unwrap();
        assert!(matches!(
            response(&cfg, -1.0, 1.0, 5, &mut |_, _| {}),
            Err(Error::Invalid { .. })
        ));
    }
}

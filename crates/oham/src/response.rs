//! The frequency response of a harmonically forced damper (`oham response`): the periodic
//! steady state against `Ω` by pseudo-arclength continuation (`oham::forced`).

use serde::Serialize;

use crate::config::Config;
use crate::error::Error;
use oham_forced::{
    ContinuationSettings, ForcedError, ForcedSystem, MonodromyMethod, Response, ShootSettings,
    continue_response, settle, shoot,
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
    /// How their monodromy matrix was computed: `"variational"` (variational equations with
    /// saltation matrices along one period, docs/forced.md) or `"finite-difference"` (where
    /// the variational matrix is not defined: `monodromy_note` says why); `null` where no
    /// period-`T` state was found.
    pub monodromy: Option<&'static str>,
    /// Why the variational matrix was not used at this point, else `null`.
    pub monodromy_note: Option<String>,
    /// OHAM's error against the shooting solution over one steady period,
    /// `max |x̄ − x_shoot|` ([`steady_oham`]), for a single frequency with a periodic steady
    /// state (`--omega W:W:1`); `null` on a curve and where no period-`T` state was found.
    pub oham_error: Option<f64>,
    /// The reference-free estimate of `oham_error` (the defect propagated,
    /// `oham_optim::defect_error_estimate`); `null` where `oham_error` is.
    pub oham_error_estimate: Option<f64>,
    /// OHAM's periodicity defect `max(|x̄(T) − x̄(0)|, |x̄'(T) − x̄'(0)|, |ȳ(T) − ȳ(0)|)`;
    /// `null` where `oham_error` is.
    pub oham_periodicity: Option<f64>,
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

/// How a periodic point's multipliers were computed: the monodromy method's name and, where
/// the variational matrix was not used, why.
type HowComputed<'a> = Option<(MonodromyMethod, Option<&'a ForcedError>)>;

fn point(
    sys: &ForcedSystem,
    omega: f64,
    state: State,
    multipliers: &[oham_forced::Multiplier],
    stable: bool,
    monodromy: HowComputed<'_>,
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
        monodromy: monodromy.map(|(m, _)| m.name()),
        monodromy_note: monodromy.and_then(|(_, f)| f.map(ToString::to_string)),
        oham_error: None,
        oham_error_estimate: None,
        oham_periodicity: None,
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
/// OHAM over one steady period ([`steady_oham`]) fills `oham_error`, its estimate and the
/// periodicity defect at a single frequency always, and along a curve where `oham_curve` is
/// set (every periodic point; 0.4–2 s each, docs/forced.md): `progress` then counts the
/// continuation's points and again the fits. A point whose fit fails (at a single frequency
/// too) keeps `null`s and says why in its `note`; the steady state and the curve stand.
///
/// # Errors
/// [`Error::Invalid`] without a harmonic `[forcing]` table or for a bad range;
/// [`Error::Forced`] when the steady state or the curve fails.
pub fn response(
    cfg: &Config,
    from: f64,
    to: f64,
    n: usize,
    oham_curve: bool,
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
        let pt = match steady_from(&sys, from, tr) {
            Steady::Periodic(sh) => {
                let how = Some((sh.method, sh.fallback.as_ref()));
                let mut p = point(&sys, from, sh.state, &sh.multipliers, sh.stable, how)?;
                with_oham(&mut p, steady_oham(cfg, &sys, from, sh.state));
                p
            }
            Steady::Not { state, note } => {
                let mut p = point(&sys, from, state, &[], false, None)?;
                p.periodic = false;
                p.note = Some(note);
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
    let total = curve.points.len();
    let points = curve
        .points
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let how = Some((c.method, c.fallback.as_ref()));
            let mut p = point(&sys, c.omega, c.state, &c.multipliers, c.stable, how)?;
            p.branch = c.branch;
            p.turning_point = c.turning_point;
            if oham_curve {
                with_oham(&mut p, steady_oham(cfg, &sys, c.omega, c.state));
                progress(i + 1, total);
            }
            Ok(p)
        })
        .collect::<Result<Vec<_>, Error>>()?;
    Ok(ResponseReport {
        points,
        complete: curve.complete,
    })
}

/// A point's OHAM fields from its steady fit; a fit that fails leaves them `null` and says why
/// in the point's note (at a single frequency as on a curve: the steady state stands).
fn with_oham(p: &mut ResponsePoint, fit: Result<SteadyOham, Error>) {
    match fit {
        Ok(oham) => {
            p.oham_error = Some(oham.error);
            p.oham_error_estimate = Some(oham.estimate);
            p.oham_periodicity = Some(oham.periodicity);
        }
        Err(e) => p.note = Some(format!("OHAM over the period: {e}")),
    }
}

/// Refined OHAM over one steady period, compared with the shooting solution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SteadyOham {
    /// `max |x̄ − x_shoot|` over `[0, T]` (2001 points), `x_shoot` the reference's flow over
    /// one period from the shooting state.
    pub error: f64,
    /// The reference-free estimate of `error` (`oham_optim::defect_error_estimate`).
    pub estimate: f64,
    /// `max(|x̄(T) − s_x|, |x̄'(T) − s_v|, |ȳ(T) − s_y|)`: how far the approximation's end
    /// misses its start `s` (the shooting state; `x̄(0) = s` exactly).
    pub periodicity: f64,
    /// Pieces (ansatz and stuck) over the period.
    pub pieces: usize,
    /// Multistart fits run.
    pub fits: usize,
}

/// OHAM over one steady period `[0, T]`, `T = 2π/Ω`, from the periodic state `state` at
/// `t = 0` (shooting's): refined mode under the forcing `F cos(Ωt + φ)` of `sys` with the
/// `[fit]` table's settings (its `refine` tolerance, the tool's default `J/L ≤ 1e-11`
/// otherwise) and ansatz (plus the harmonics `kΩ`, `AnsatzChoice::build_forced`); the
/// ansatz keeps its exact initial conditions `x̄(0) = s_x`, `x̄'(0) = s_v`, the memory starts
/// at `s_y`, and stuck parts are exact. Its error against the shooting solution, the
/// reference-free estimate and the periodicity defect.
///
/// # Errors
/// The fit's errors (a period the refined driver cannot cover), the reference's.
pub fn steady_oham(
    cfg: &Config,
    sys: &ForcedSystem,
    omega: f64,
    state: State,
) -> Result<SteadyOham, Error> {
    let forcing = sys.forcing(omega)?;
    let period = 2.0 * std::f64::consts::PI / omega;
    let p = *cfg.case.params();
    let tol = match cfg.fit.mode {
        crate::config::FitMode::Refine { tol } => tol,
        crate::config::FitMode::Breakpoints(_) => crate::config::DEFAULT_TOL,
    };
    let rs = crate::run::refine_settings(cfg, tol, &forcing);
    let ansatz = cfg.fit.ansatz.build_forced(&p, &forcing)?;
    let sol = oham_optim::refine_from(&p, 0.0, state, period, ansatz, &rs)?;
    let reference = sys.solve_periods(omega, state, 1)?;
    let t_end = reference.t_end().min(period);
    let mut error = 0.0f64;
    for t in oham_reference::uniform_grid(0.0, t_end, crate::run::GRID_POINTS - 1) {
        let x_ref = reference
            .state_at(t)
            .map_err(|source| oham_forced::ForcedError::Reference {
                stage: "oham",
                omega,
                source,
            })?
            .x;
        error = error.max((sol.eval(t)?.x - x_ref).abs());
    }
    let estimate = oham_optim::defect_error_estimate(&sol, &p, 1000)?.max_abs();
    let end = sol.end_state()?;
    let periodicity = (end.x - state.x)
        .abs()
        .max((end.v - state.v).abs())
        .max((end.y - state.y).abs());
    Ok(SteadyOham {
        error,
        estimate,
        periodicity,
        pieces: sol.pieces().len(),
        fits: sol.fits(),
    })
}

/// What the transient settled into at one frequency: a period-`T` state polished by
/// shooting, or the last state with what it is (`"subharmonic-2"`, `"not-periodic"`).
enum Steady {
    Periodic(oham_forced::Shooting),
    Not { state: State, note: String },
}

fn steady_from(sys: &ForcedSystem, omega: f64, tr: oham_forced::Transient) -> Steady {
    let note = match tr.response {
        Response::Periodic => None,
        Response::Subharmonic { order } => Some(format!("subharmonic-{order}")),
        Response::NotPeriodic => Some("not-periodic".to_string()),
    };
    let settings = ShootSettings {
        tol: PERIODICITY_TOL,
        ..ShootSettings::default()
    };
    match (note, shoot(sys, omega, tr.state, &settings)) {
        (None, Ok(sh)) => Steady::Periodic(sh),
        (note, _) => Steady::Not {
            state: tr.state,
            note: note.unwrap_or_else(|| "not-periodic".to_string()),
        },
    }
}

/// One steady period at a forcing frequency, sampled: the force–displacement and
/// force–velocity loops.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyLoop {
    /// Forcing frequency `Ω`.
    pub omega: f64,
    /// `None` for a period-`T` steady state (shooting converged), else what the transient
    /// settled into (the loop is then its last period).
    pub note: Option<String>,
    /// Every Floquet multiplier inside the unit circle (`false` when not periodic).
    pub stable: bool,
    /// Times over one period `[0, 2π/Ω]`.
    pub t: Vec<f64>,
    /// Displacement.
    pub x: Vec<f64>,
    /// Velocity.
    pub v: Vec<f64>,
    /// The damper's resisting force ([`oham_model::system::resisting_force`]).
    pub force: Vec<f64>,
}

/// The steady period at `omega` reached from the config's initial state (as
/// [`response`] with `FROM = TO`), sampled at `samples + 1` times.
///
/// # Errors
/// [`Error::Invalid`] without a harmonic `[forcing]` table, for `omega` not finite and `> 0`
/// or `samples < 2`; [`Error::Forced`] when a period solve fails.
pub fn steady_loop(cfg: &Config, omega: f64, samples: usize) -> Result<SteadyLoop, Error> {
    let sys = system(cfg)?;
    if !(omega.is_finite() && omega > 0.0) || samples < 2 {
        return Err(Error::invalid(
            "--loops",
            format!("{omega} ({samples} samples)"),
            "needs a frequency finite and > 0 and at least 2 samples",
        ));
    }
    let start = State::new(cfg.case.a(), cfg.case.v0(), 0.0);
    let tr = settle(&sys, omega, start, 400, 1e-8)?;
    let (state, note, stable) = match steady_from(&sys, omega, tr) {
        Steady::Periodic(sh) => (sh.state, None, sh.stable),
        Steady::Not { state, note } => (state, Some(note), false),
    };
    let sol = sys.solve_periods(omega, state, 1)?;
    let forcing = sys.forcing(omega)?;
    let period = 2.0 * std::f64::consts::PI / omega;
    let mut out = SteadyLoop {
        omega,
        note,
        stable,
        t: Vec::with_capacity(samples + 1),
        x: Vec::with_capacity(samples + 1),
        v: Vec::with_capacity(samples + 1),
        force: Vec::with_capacity(samples + 1),
    };
    for k in 0..=samples {
        let t = (period * k as f64 / samples as f64).min(sol.t_end());
        let st = sol
            .state_at(t)
            .map_err(|source| oham_forced::ForcedError::Reference {
                stage: "loop",
                omega,
                source,
            })?;
        out.t.push(t);
        out.x.push(st.x);
        out.v.push(st.v);
        out.force.push(oham_model::system::resisting_force(
            cfg.case.params(),
            &forcing,
            t,
            &st,
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const CFG: &str = "[model]\nc = 0.1\nmu = 2.0\nalpha = 0.0\nbeta = 0.3\nf0 = 0.0\nA = 0.0\nv0 = 0.0\n[time]\nt_end = 5.0\n[forcing]\nkind = \"harmonic\"\namplitude = 0.4\nfrequency = 0.5\n";

    #[test]
    fn one_frequency_and_a_curve() {
        let cfg = Config::from_toml(CFG, "t").unwrap();
        let one = response(&cfg, 0.5, 0.5, 1, false, &mut |_, _| {}).unwrap();
        let p = &one.points[0];
        assert!(p.periodic && p.stable && p.note.is_none());
        // Sticking every cycle, the multipliers come from the variational equations with
        // their saltation matrices (no fallback to finite differences).
        assert_eq!(
            (p.monodromy, p.monodromy_note.as_deref()),
            (Some("variational"), None)
        );
        assert!(p.stuck_fraction > 0.0 && p.stuck_fraction < 1.0, "{p:?}");
        assert!((0.0..2.0 * std::f64::consts::PI).contains(&p.phase));
        // OHAM over the steady period (sticking every cycle) against the shooting solution:
        // the target 1e-4, with the estimate and the periodicity defect reported.
        let (e, est, per) = (
            p.oham_error.unwrap(),
            p.oham_error_estimate.unwrap(),
            p.oham_periodicity.unwrap(),
        );
        assert!(e <= 1e-4, "OHAM's periodic error {e:e}");
        assert!(est.is_finite() && est > 0.0, "estimate {est:e}");
        assert!(per <= 1e-4, "periodicity defect {per:e}");
        let curve = response(&cfg, 0.5, 1.5, 10, false, &mut |_, _| {}).unwrap();
        assert!(curve.complete);
        assert!(curve.points.len() >= 10);
        assert!(curve.points.windows(2).all(|w| w[1].omega > w[0].omega));
        assert!(curve.points.iter().all(|q| q.oham_error.is_none()));
        assert!((curve.points[0].amplitude - p.amplitude).abs() <= 1e-8);
    }

    /// The other periodic example, `crates/oham/examples/forced_stiff_cubic.toml` (hardening
    /// spring, no friction), at a frequency on the upper branch below the fold and one above
    /// it: OHAM over the steady period within the 1e-4 of the shooting solution, and
    /// without stops its estimate within a factor 10 of the error (the defect estimate is
    /// first order in the defect, docs/forced.md).
    #[test]
    fn oham_over_the_stiff_cubic_period() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/forced_stiff_cubic.toml"
        ))
        .unwrap();
        let cfg = Config::from_toml(&text, "forced_stiff_cubic.toml").unwrap();
        for w in [0.8, 2.5] {
            let p = &response(&cfg, w, w, 1, false, &mut |_, _| {})
                .unwrap()
                .points[0];
            assert!(p.periodic && p.stuck_fraction == 0.0, "{p:?}");
            let (e, est) = (p.oham_error.unwrap(), p.oham_error_estimate.unwrap());
            assert!(e <= 1e-4, "Ω = {w}: OHAM's periodic error {e:e}");
            assert!(
                est <= 10.0 * e && e <= 10.0 * est,
                "Ω = {w}: {e:e} vs {est:e}"
            );
            assert!(p.oham_periodicity.is_some_and(|d| d <= 1e-4));
        }
    }

    /// `oham_curve`: OHAM over the steady period at every point of a curve through stick and
    /// slip, each within the 1e-4 of the shooting solution, the points themselves
    /// those of the curve without it (bit for bit: OHAM only reads them).
    #[test]
    fn oham_along_a_curve() {
        let cfg = Config::from_toml(CFG, "t").unwrap();
        let plain = response(&cfg, 0.5, 0.9, 2, false, &mut |_, _| {}).unwrap();
        let mut calls = 0;
        let with = response(&cfg, 0.5, 0.9, 2, true, &mut |_, _| calls += 1).unwrap();
        assert_eq!(plain.points.len(), with.points.len());
        assert!(
            calls >= 2 * with.points.len(),
            "progress counts the fits too"
        );
        for (a, b) in plain.points.iter().zip(&with.points) {
            assert_eq!(a.amplitude.to_bits(), b.amplitude.to_bits());
            assert!(a.oham_error.is_none());
            let e = b.oham_error.unwrap_or(f64::INFINITY);
            assert!(e <= 1e-4, "Ω = {}: OHAM's periodic error {e:e}", b.omega);
            assert!(b.oham_periodicity.is_some_and(|d| d <= 1e-4));
        }
    }

    /// A steady state whose OHAM fit cannot meet the tolerance (Herschel–Bulkley with
    /// `m = 2`: `|v|^{1/2}` has no bounded slope at the reversals, and the default
    /// `J/L ≤ 1e-11` is out of reach there) is still reported, with the fit's failure in its
    /// note and `null` OHAM fields, as on a curve.
    #[test]
    fn a_failed_steady_fit_leaves_the_steady_state_and_says_why() {
        let text = CFG.replace(
            "[model]\n",
            "[model]\nlaw = \"herschel-bulkley\"\nconsistency = 0.1\nflow_index = 2.0\n",
        );
        let cfg = Config::from_toml(&text, "t").unwrap();
        let p = &response(&cfg, 0.8, 0.8, 1, false, &mut |_, _| {})
            .unwrap()
            .points[0];
        assert!(p.periodic, "{p:?}");
        // No variational matrix for m > 1: the multipliers say where they came from.
        assert_eq!(p.monodromy, Some("finite-difference"));
        assert!(p.monodromy_note.is_some());
        assert!(p.oham_error.is_none() && p.oham_error_estimate.is_none());
        let note = p.note.as_deref().unwrap_or("");
        assert!(note.starts_with("OHAM over the period: "), "{note}");
    }

    /// The loop is one steady period: it closes to shooting's tolerance, its amplitude is the
    /// response point's (to the sampling: the extremes lie between samples), it sticks where
    /// the point says, and while stuck the damper force is the load `F(t) − g(x)`.
    #[test]
    fn a_steady_loop_is_one_closed_period() {
        use oham_model::DamperLaw;
        let cfg = Config::from_toml(CFG, "t").unwrap();
        let w = 0.5;
        let lp = steady_loop(&cfg, w, 600).unwrap();
        let pt = &response(&cfg, w, w, 1, false, &mut |_, _| {})
            .unwrap()
            .points[0];
        assert!(lp.note.is_none() && lp.stable);
        let n = lp.x.len() - 1;
        assert_eq!(n, 600);
        let close = (lp.x[n] - lp.x[0]).abs().max((lp.v[n] - lp.v[0]).abs());
        assert!(close <= 10.0 * PERIODICITY_TOL, "{close}");
        let (lo, hi) =
            lp.x.iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        // Sampled extremes fall short of the true ones by at most max|v| · T/600.
        let vmax = lp.v.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let slack = vmax * (2.0 * std::f64::consts::PI / w) / 600.0;
        assert!(
            (0.5 * (hi - lo) - pt.amplitude).abs() <= slack,
            "{} vs {}",
            0.5 * (hi - lo),
            pt.amplitude
        );
        let p = cfg.case.params();
        let stuck = lp.v.iter().filter(|v| **v == 0.0).count();
        assert!(stuck > 0);
        for i in 0..=n {
            if lp.v[i] == 0.0 {
                let load = 0.4 * (w * lp.t[i]).cos() - p.restoring(lp.x[i]);
                assert!(
                    (lp.force[i] - load).abs() <= 1e-12,
                    "{i}: {} vs {load}",
                    lp.force[i]
                );
            }
        }
        assert!(matches!(
            steady_loop(&cfg, 0.0, 600),
            Err(Error::Invalid { .. })
        ));
    }

    #[test]
    fn needs_a_harmonic_forcing() {
        let free = CFG.split("[forcing]").next().unwrap();
        let cfg = Config::from_toml(free, "t").unwrap();
        match response(&cfg, 0.5, 1.0, 5, false, &mut |_, _| {}) {
            Err(Error::Invalid { field, .. }) => assert_eq!(field, "forcing"),
            other => panic!("{other:?}"),
        }
        let cfg = Config::from_toml(CFG, "t").unwrap();
        assert!(matches!(
            response(&cfg, -1.0, 1.0, 5, false, &mut |_, _| {}),
            Err(Error::Invalid { .. })
        ));
    }
}

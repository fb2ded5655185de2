//! Round trips: synthesise a law's force along a sinusoidal drive, add noise, identify.

use oham_identify::data::Measurement;
use oham_identify::fit::{FitSettings, LawFit, fit_law};
use oham_identify::laws::{LawKind, LawSpec};
use oham_identify::synth::{Gaussian, drive, standard_record};
use proptest::prelude::*;

/// Truth per law (SI): nonlinear, then linear values, in `LawSpec::names` order.
fn truth(kind: LawKind) -> (LawSpec, Vec<f64>, Vec<f64>) {
    let spec = LawSpec::new(kind);
    let (theta, lin) = match kind {
        LawKind::Bingham => (vec![], vec![300.0, 2000.0, 10.0]),
        LawKind::Paper => (vec![30.0], vec![300.0, 10.0, 3000.0]),
        LawKind::HerschelBulkley => (vec![2.0], vec![200.0, 1500.0, 10.0]),
        LawKind::BinghamBody => (vec![5e5, 300.0, 2000.0], vec![10.0]),
        // The Kelvin–Voigt time constant c1/k1 = 37.5 ms spans 7.5 samples of the standard
        // record; at 3.75 ms (below the 5 ms spacing) the element acts as a spring and
        // (k1, k2, c1) are not determined (their spread was up to 3x the standard errors).
        LawKind::GamotaFilisko => (vec![8e5, 5e5, 3e4, 2000.0, 300.0], vec![10.0]),
        LawKind::BoucWen => (vec![3e5, 7e5, 2.0], vec![1000.0, 2000.0, 4e5, 10.0]),
    };
    (spec, theta, lin)
}

/// 10 mm at 1 Hz, 200 samples per cycle, 4 cycles with a start-up ramp, the first unscored.
fn clean(spec: &LawSpec, theta: &[f64], lin: &[f64]) -> Measurement {
    standard_record(spec, theta, lin).unwrap()
}

fn noisy(m: &Measurement, sigma: f64, seed: u64) -> Measurement {
    let mut g = Gaussian::new(seed);
    let mut m = m.clone();
    for f in &mut m.f {
        *f += sigma * g.draw();
    }
    m
}

fn fit(m: &Measurement, spec: &LawSpec) -> LawFit {
    fit_law(m, spec, &FitSettings::default()).unwrap()
}

fn values(f: &LawFit) -> Vec<f64> {
    f.estimates.iter().map(|e| e.value).collect()
}

const SIGMA: f64 = 5.0; // N, about 1 % of the force amplitude

fn within_three_se(kind: LawKind, scale: f64, seed: u64) -> Result<(), TestCaseError> {
    let (spec, mut theta, mut lin) = truth(kind);
    for v in theta.iter_mut().chain(lin.iter_mut()) {
        if *v != 10.0 && !(kind == LawKind::BoucWen && *v == 2.0) {
            *v *= scale;
        }
    }
    let m = noisy(&clean(&spec, &theta, &lin), SIGMA, seed);
    let f = fit(&m, &spec);
    // Gamota–Filisko's fits often end on the stall window in its flat valley (the sum of
    // squares unchanged to 1e-7 over 20 steps, labelled not converged); its values are
    // checked all the same.
    prop_assert!(
        f.search.converged || kind == LawKind::GamotaFilisko,
        "{kind:?} did not converge"
    );
    let truth: Vec<f64> = theta.iter().chain(lin.iter()).copied().collect();
    for (e, t) in f.estimates.iter().zip(&truth) {
        prop_assert!(!e.at_bound, "{kind:?} {} at its bound", e.name);
        let se = e
            .std_error
            .ok_or_else(|| TestCaseError::fail(format!("{} has no s.e.", e.name)))?;
        prop_assert!(
            (e.value - t).abs() <= 3.0 * se,
            "{kind:?} {} = {} ± {se}, truth {t}",
            e.name,
            e.value
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(oham_testkit::config(3, 50))]

    #[test]
    fn bingham_round_trip(scale in 0.7f64..1.3, seed in any::<u64>()) {
        within_three_se(LawKind::Bingham, scale, seed)?;
    }
    #[test]
    fn paper_round_trip(scale in 0.7f64..1.3, seed in any::<u64>()) {
        within_three_se(LawKind::Paper, scale, seed)?;
    }
    #[test]
    fn herschel_bulkley_round_trip(scale in 0.7f64..1.3, seed in any::<u64>()) {
        within_three_se(LawKind::HerschelBulkley, scale, seed)?;
    }
    #[test]
    fn bingham_body_round_trip(scale in 0.7f64..1.3, seed in any::<u64>()) {
        within_three_se(LawKind::BinghamBody, scale, seed)?;
    }
    #[test]
    fn gamota_filisko_round_trip(scale in 0.7f64..1.3, seed in any::<u64>()) {
        within_three_se(LawKind::GamotaFilisko, scale, seed)?;
    }
    #[test]
    fn bouc_wen_round_trip(scale in 0.7f64..1.3, seed in any::<u64>()) {
        within_three_se(LawKind::BoucWen, scale, seed)?;
    }
}

/// The standard errors (plain and robust) agree with the spread of the estimates over 16 noise draws within a
/// factor of 2 (the sample standard deviation of 16 draws has a relative spread of about
/// 1/√30 ≈ 18 %, so a factor 2 is a test that can fail only for wrong standard errors).
fn se_matches_spread(kind: LawKind) {
    let (spec, theta, lin) = truth(kind);
    let m0 = clean(&spec, &theta, &lin);
    let fits: Vec<LawFit> = (0..16)
        .map(|s| fit(&noisy(&m0, SIGMA, 100 + s), &spec))
        .collect();
    let k = fits[0].estimates.len();
    for j in 0..k {
        let vals: Vec<f64> = fits.iter().map(|f| f.estimates[j].value).collect();
        let mean = vals.iter().sum::<f64>() / 16.0;
        let sd = (vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 15.0).sqrt();
        let se = fits
            .iter()
            .map(|f| f.estimates[j].std_error.unwrap())
            .sum::<f64>()
            / 16.0;
        let name = fits[0].estimates[j].name;
        // The cost rises over one standard error at least a quarter of what the
        // linearisation says (were the error two times too small, κ would be below 1/4).
        // Above 1 it may rise much more along the straight line where the valley is curved
        // (Bouc–Wen's (γ, β, n): κ ≈ 20 while the errors match the spread).
        for f in &fits {
            if let Some(kappa) = f.estimates[j].curvature {
                assert!(kappa > 0.25, "{kind:?} {name}: κ = {kappa}");
            }
        }
        assert!(
            sd / se > 0.5 && sd / se < 2.0,
            "{kind:?} {name}: spread {sd}, s.e. {se}"
        );
        // The robust ones mean the same under independent noise.
        let robust = fits
            .iter()
            .map(|f| f.estimates[j].robust_std_error.unwrap())
            .sum::<f64>()
            / 16.0;
        assert!(
            sd / robust > 0.5 && sd / robust < 2.0,
            "{kind:?} {name}: spread {sd}, robust s.e. {robust}"
        );
    }
}

#[test]
fn bingham_standard_errors_match_the_spread() {
    se_matches_spread(LawKind::Bingham);
}
#[test]
fn paper_standard_errors_match_the_spread() {
    se_matches_spread(LawKind::Paper);
}
#[test]
fn herschel_bulkley_standard_errors_match_the_spread() {
    se_matches_spread(LawKind::HerschelBulkley);
}
#[test]
fn bingham_body_standard_errors_match_the_spread() {
    se_matches_spread(LawKind::BinghamBody);
}
#[test]
fn gamota_filisko_standard_errors_match_the_spread() {
    se_matches_spread(LawKind::GamotaFilisko);
}
#[test]
fn bouc_wen_standard_errors_match_the_spread() {
    se_matches_spread(LawKind::BoucWen);
}

/// A near-rigid Bingham body: with `k = 10¹¹` N/m the elastic phase after a reversal lasts
/// far less than a sample and the plastic relaxation (rate `k/c0`) completes within one, so
/// the force does not depend on `k` to double precision and no data can determine it. The
/// identifiable parameters (`fc`, `c0`, `f0`) keep their standard errors and lie within
/// 3 of them of the truth; `k` is not reported at a bound (where its direction is
/// undetermined it alone has no standard error: the rule of `fit`'s module docs, tested on
/// constructed Jacobians in `fit::tests`).
#[test]
fn near_rigid_bingham_body_keeps_the_identifiable_standard_errors() {
    let spec = LawSpec::new(LawKind::BinghamBody);
    let (theta, lin) = (vec![1e11, 300.0, 2000.0], vec![10.0]);
    let m = noisy(&clean(&spec, &theta, &lin), SIGMA, 7);
    let f = fit(&m, &spec);
    let truth = [theta[1], theta[2], lin[0]];
    for (e, t) in f.estimates[1..].iter().zip(truth) {
        let se = e
            .std_error
            .unwrap_or_else(|| panic!("{} has no s.e.", e.name));
        assert!(
            (e.value - t).abs() <= 3.0 * se,
            "{} = {} ± {se}, truth {t}",
            e.name,
            e.value
        );
    }
    assert!(!f.estimates[0].at_bound, "k at its bound");
}

/// Without noise, the laws whose states are integrated exactly (memory, Bingham body) and
/// the laws with no state are recovered to the solver's tolerance (relative 1e-6; the
/// projected LM stops at `ftol = 1e-12` of the cost, i.e. ~1e-6 in the parameters).
#[test]
fn noise_free_recovery_of_the_exactly_integrated_laws() {
    for kind in [
        LawKind::Bingham,
        LawKind::Paper,
        LawKind::HerschelBulkley,
        LawKind::BinghamBody,
    ] {
        let (spec, theta, lin) = truth(kind);
        let f = fit(&clean(&spec, &theta, &lin), &spec);
        let t: Vec<f64> = theta.iter().chain(lin.iter()).copied().collect();
        for (v, t) in values(&f).iter().zip(&t) {
            assert!((v - t).abs() <= 1e-6 * t.abs(), "{kind:?}: {v} vs {t}");
        }
        assert!(f.scores.nrmse < 1e-7, "{kind:?} nrmse {}", f.scores.nrmse);
    }
}

/// The memory state is exact for v linear between samples: for `v = t` on any grid,
/// `y(t) = t − (1 − e^{−μt})/μ`.
#[test]
fn memory_is_exact_for_piecewise_linear_velocity() {
    let t: Vec<f64> = (0..50).map(|i| (i as f64 * 0.037).powf(1.3)).collect();
    let y = oham_identify::laws::memory_state(&t, &t, 7.0);
    for (ti, yi) in t.iter().zip(&y) {
        let exact = ti + (-7.0 * ti).exp_m1() / 7.0;
        assert!((yi - exact).abs() <= 1e-14 * (1.0 + ti), "{yi} vs {exact}");
    }
}

/// Bouc–Wen's state against its closed form at `n = 1/2`, where `|z|^n` has the cusp at
/// `z = 0` that a fixed step does not resolve: `dx/dz = 1/(1 − c√|z|)` integrates to
/// `F_c(√|z|)`, `F_c(u) = −2u/c − (2/c²) ln(1 − cu)`, on each branch (`c = β + γ` while `v z > 0`,
/// `β − γ` while `v z < 0`). An up-stroke from rest to 8 `z_s` (`z_s = (β + γ)^{−2}`), then a
/// down-stroke through the zero of `z` and on to saturation on the other side. The error
/// bound: each accepted step's local error is below `BOUC_WEN_RTOL · z_s` by its estimate and
/// the flow contracts on both branches (`∂ż/∂z ≤ 0` away from 0), so the global error is at
/// most their sum — here bounded by one step's worth per sample with a factor 10 for the
/// estimate's own error. The RK4 step of a quarter of `z_s` that this integrator replaced
/// missed it by orders of magnitude at the cusp.
#[test]
fn bouc_wen_state_matches_its_closed_form_through_the_cusp() {
    use oham_identify::laws::BOUC_WEN_RTOL;
    let (gamma, beta) = (3.0f64, 1.0f64);
    let zs = (gamma + beta).powf(-2.0);
    let f = |c: f64, u: f64| -2.0 * u / c - 2.0 / (c * c) * (-c * u).ln_1p();
    // The u in [lo, hi] with F_c(u) = target (F_c increases with u).
    let solve = |c: f64, target: f64, mut lo: f64, mut hi: f64| {
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(c, mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let (plus, minus) = (beta + gamma, beta - gamma);
    let top = 8.0 * zs;
    let n = 400;
    let mut x: Vec<f64> = (0..=n).map(|i| top * i as f64 / n as f64).collect();
    x.extend((1..=2 * n).map(|i| top - top * i as f64 / n as f64));
    let z = oham_identify::laws::bouc_wen_state(&x, gamma, beta, 0.5);
    let u_max = 1.0 / plus;
    let u_top = solve(plus, top, 0.0, u_max);
    let x_cross = top - f(minus, u_top);
    let mut worst = 0.0f64;
    for (i, (&xi, &zi)) in x.iter().zip(&z).enumerate() {
        let exact = if i <= n {
            solve(plus, xi, 0.0, u_max).powi(2)
        } else if xi >= x_cross {
            solve(minus, f(minus, u_top) + (xi - top), 0.0, u_top).powi(2)
        } else {
            -solve(plus, x_cross - xi, 0.0, u_max).powi(2)
        };
        worst = worst.max((zi - exact).abs());
    }
    let bound = 10.0 * BOUC_WEN_RTOL * zs * x.len() as f64;
    assert!(
        worst <= bound,
        "max error {worst:e} > {bound:e} (z_s {zs:e})"
    );
    // Near saturation at both ends (the approach is e^{−n x/z_s}: 2 % left after 8 z_s).
    assert!((z[n] - zs).abs() < 0.05 * zs && (z[3 * n] + zs).abs() < 0.05 * zs);
}

/// Model selection: data of the Bingham body and of Bouc–Wen, fitted by `bingham`, lose by
/// BIC to their own law; `paper` data fitted by `bingham+memory` (the paper's law plus
/// `c0 v`: nested, one more parameter) does not win by BIC.
#[test]
fn bic_selects_the_generating_law() {
    for kind in [LawKind::BinghamBody, LawKind::BoucWen] {
        let (spec, theta, lin) = truth(kind);
        let m = noisy(&clean(&spec, &theta, &lin), SIGMA, 5);
        let own = fit(&m, &spec);
        let bingham = fit(&m, &LawSpec::new(LawKind::Bingham));
        assert!(
            own.scores.bic < bingham.scores.bic,
            "{kind:?}: own {} bingham {}",
            own.scores.bic,
            bingham.scores.bic
        );
    }
    let (spec, theta, lin) = truth(LawKind::Paper);
    let m = noisy(&clean(&spec, &theta, &lin), SIGMA, 6);
    let own = fit(&m, &spec);
    let nested = fit(
        &m,
        &LawSpec {
            memory: true,
            ..LawSpec::new(LawKind::Bingham)
        },
    );
    assert!(
        own.scores.bic < nested.scores.bic,
        "paper {} bingham+memory {}",
        own.scores.bic,
        nested.scores.bic
    );
}

/// Bouc–Wen fitted to Bingham data (15 mm at 2 Hz, 1 % noise) drifts to a flow exponent
/// `n < 1` with a huge `bw_alpha`: `z` is then a steep sign function whose sensitivities
/// through `|z|^{n−1}` are not finite where it crosses zero. The fit returns (the standard
/// errors' SVD once iterated for ever on such a Jacobian), the parameters with finite
/// sensitivities keep finite standard errors, and the others have none.
#[test]
fn bouc_wen_on_bingham_data_returns_with_the_errors_it_can_give() {
    let spec = LawSpec::new(LawKind::Bingham);
    let m0 = oham_identify::synth::record(
        &spec,
        &[],
        &[450.0, 3500.0, -25.0],
        drive(0.015, 2.0, 5.0, 250, 0.3),
        2.0,
        1.0,
    )
    .unwrap();
    let fmax = m0.f.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let m = noisy(&m0, 0.01 * fmax, 1003);
    let f = fit(&m, &LawSpec::new(LawKind::BoucWen));
    for e in &f.estimates {
        if let Some(se) = e.std_error {
            assert!(se.is_finite() && se > 0.0, "{} ± {se}", e.name);
        }
    }
    for name in ["c0", "f0"] {
        let e = f.estimates.iter().find(|e| e.name == name).unwrap();
        assert!(
            e.std_error.is_some(),
            "{name} has no standard error: {:?}",
            f.estimates
        );
    }
}

/// Bouc–Wen fitted to the data of Bingham with memory (8 mm at 2.5 Hz, AR(1) force noise
/// ρ = 0.8) runs to a flow exponent `n < 1`, where `|z|^n` has its cusp at `z = 0`: the data
/// do not determine `gamma` and `n`, and the report must not say they do. With the fixed
/// RK4 sub-steps used until 2026-12-25 the discrete sensitivities through `|z|^{n−1}` reached
/// 1e72 at the cusp and the linearisation claimed errors of 1e-71, which the curvature check
/// withdrew; with the controlled steps the sensitivities are those of the law and the errors
/// come out larger than the values. Either way every error that stands must be one the cost
/// bears out on its own: moving that parameter alone by one error, the others fixed, raises
/// the sum of squares by at least `s²` in the linearised model, and by at least the
/// curvature floor's share of it here (the withdrawal rule itself:
/// `fit::curvature::tests`).
#[test]
fn errors_that_stand_are_borne_out_by_the_cost() {
    let mut spec = LawSpec::new(LawKind::Bingham);
    spec.memory = true;
    let mut m = oham_identify::synth::record(
        &spec,
        &[45.0],
        &[276.5, 1311.0, -7.0, 1868.8],
        drive(0.008, 2.5, 11.0, 240, 0.3),
        2.5,
        1.0,
    )
    .unwrap();
    let mut g = Gaussian::new(1);
    let mut e = 0.0;
    for f in &mut m.f {
        e = 0.8 * e + 0.6 * 8.0 * g.draw();
        *f += e;
    }
    let bw = LawSpec::new(LawKind::BoucWen);
    let f = fit(&m, &bw);
    for name in ["gamma", "n"] {
        let e = f.estimates.iter().find(|e| e.name == name).unwrap();
        assert!(
            e.std_error.is_none_or(|se| se > e.value),
            "{name} = {} ± {:?} claims to be determined",
            e.value,
            e.std_error
        );
    }
    let rows = m.scored_from..m.t.len();
    let ssr = |theta: &[f64], lin: &[f64]| -> f64 {
        let model = bw.force(&m, theta, lin).unwrap();
        rows.clone().map(|i| (m.f[i] - model[i]).powi(2)).sum()
    };
    let k = f.estimates.len();
    let s2 = ssr(&f.theta, &f.lin) / (rows.len() - k) as f64;
    let nt = f.theta.len();
    for (j, est) in f.estimates.iter().enumerate() {
        let Some(se) = est.std_error else { continue };
        let mut rise = f64::INFINITY;
        for sign in [1.0, -1.0] {
            let (mut theta, mut lin) = (f.theta.clone(), f.lin.clone());
            if j < nt {
                theta[j] += sign * se;
            } else {
                lin[j - nt] += sign * se;
            }
            rise = rise.min(ssr(&theta, &lin) - ssr(&f.theta, &f.lin));
        }
        assert!(
            rise >= oham_identify::fit::CURVATURE_FLOOR * s2,
            "{} ± {se}: the sum of squares rises by {rise} against s² = {s2}",
            est.name
        );
    }
}

/// The identified laws without internal state are evaluated through the model's
/// `DamperLaw::damper_force`: it equals the variable-projection columns' combination.
#[test]
fn damper_force_is_the_fitted_combination() {
    for kind in [LawKind::Bingham, LawKind::Paper, LawKind::HerschelBulkley] {
        for inertia in [false, true] {
            let (mut spec, theta, mut lin) = truth(kind);
            spec.inertia = inertia;
            if inertia {
                lin.push(0.7);
            }
            let m = clean(&spec, &theta, &lin);
            let via_model = spec.force(&m, &theta, &lin).unwrap();
            let via_cols = oham_identify::laws::combine(&spec.basis(&m, &theta), &lin);
            for (a, b) in via_model.iter().zip(&via_cols) {
                assert!(
                    (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                    "{kind:?}: {a} vs {b}"
                );
            }
        }
    }
}

/// Gamota–Filisko with a rigid Kelvin–Voigt element (`k1 → ∞`) is the Bingham body with the
/// spring `k2`: the exponential integrator (phase fixed per sample interval, first order at
/// the switches) stays within a few per cent of the yield force of the exact Bingham body,
/// and the gap halves when the sampling is refined twice (first order).
#[test]
fn gamota_filisko_with_a_rigid_kelvin_voigt_element_is_the_bingham_body() {
    let gap = |per: usize| {
        let (t, x, _) = drive(0.010, 1.0, 3.0, per, 0.3);
        let gf = oham_identify::laws::gamota_filisko_force(&t, &x, 1e12, 5e5, 1e3, 2000.0, 300.0);
        let bb = oham_identify::laws::bingham_body_force(&t, &x, 5e5, 300.0, 2000.0);
        gf.iter()
            .zip(&bb)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f64, f64::max)
    };
    let (g1, g2) = (gap(400), gap(800));
    assert!(g1 < 0.05 * 300.0, "gap {g1}");
    assert!(
        g2 < 0.7 * g1,
        "gap {g1} -> {g2}: not converging at first order"
    );
}

/// `m` with stationary AR(1) noise on `F`: standard deviation `sigma`, lag-1 correlation
/// `rho` (`e_t = ρ e_{t−1} + √(1−ρ²) σ g_t`, `e_0 = σ g_0`).
fn ar1_noisy(m: &Measurement, sigma: f64, rho: f64, seed: u64) -> Measurement {
    let mut g = Gaussian::new(seed);
    let mut m = m.clone();
    let mut e = sigma * g.draw();
    let s = sigma * (1.0 - rho * rho).sqrt();
    for f in &mut m.f {
        *f += e;
        e = rho * e + s * g.draw();
    }
    m
}

/// Correlated noise (AR(1), ρ = 0.8): the robust standard errors agree with the spread over
/// 16 draws within a factor 2 (as the plain ones do under independent noise,
/// [`se_matches_spread`]). With `plain_too_small`, the plain ones are also checked to be too
/// small by more than 1.5: the theory gives `√((1+ρ)/(1−ρ)) = 3` for a parameter whose row
/// of `(JᵀJ)⁻¹Jᵀ` varies slowly against the noise's correlation time (4.5 samples here, 200
/// per cycle) — true of Bingham's columns `sgn v`, `v`, 1, not of every law's (the
/// Herschel–Bulkley `fc` row, a difference of the nearly collinear `sgn v` and
/// `sgn v |v|^{1/m}`, is inflated by only about 1.2).
fn robust_se_matches_spread_under_correlated_noise(kind: LawKind, plain_too_small: bool) {
    let (spec, theta, lin) = truth(kind);
    let m0 = clean(&spec, &theta, &lin);
    let fits: Vec<LawFit> = (0..16)
        .map(|s| fit(&ar1_noisy(&m0, SIGMA, 0.8, 200 + s), &spec))
        .collect();
    let k = fits[0].estimates.len();
    for j in 0..k {
        let vals: Vec<f64> = fits.iter().map(|f| f.estimates[j].value).collect();
        let mean = vals.iter().sum::<f64>() / 16.0;
        let sd = (vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 15.0).sqrt();
        let avg = |g: &dyn Fn(&LawFit) -> Option<f64>| {
            fits.iter().map(|f| g(f).unwrap()).sum::<f64>() / 16.0
        };
        let robust = avg(&|f| f.estimates[j].robust_std_error);
        let plain = avg(&|f| f.estimates[j].std_error);
        let name = fits[0].estimates[j].name;
        assert!(
            sd / robust > 0.5 && sd / robust < 2.0,
            "{kind:?} {name}: spread {sd}, robust s.e. {robust}"
        );
        assert!(
            !plain_too_small || sd / plain > 1.5,
            "{kind:?} {name}: spread {sd}, plain s.e. {plain}"
        );
    }
}

#[test]
fn robust_errors_hold_under_correlated_noise_bingham() {
    robust_se_matches_spread_under_correlated_noise(LawKind::Bingham, true);
}
#[test]
fn robust_errors_hold_under_correlated_noise_paper() {
    robust_se_matches_spread_under_correlated_noise(LawKind::Paper, false);
}
#[test]
fn robust_errors_hold_under_correlated_noise_herschel_bulkley() {
    robust_se_matches_spread_under_correlated_noise(LawKind::HerschelBulkley, false);
}
#[test]
fn robust_errors_hold_under_correlated_noise_bingham_body() {
    robust_se_matches_spread_under_correlated_noise(LawKind::BinghamBody, false);
}
#[test]
fn robust_errors_hold_under_correlated_noise_bouc_wen() {
    robust_se_matches_spread_under_correlated_noise(LawKind::BoucWen, false);
}

/// Noise on `x` and the path-dependent states: Bouc–Wen (`γ = 10⁴`, `β = 7213`, `n = 1.5`: a
/// saturation level of 1.5 mm) at 1 Hz, 10 mm, 1000 samples per cycle, with 5 µm of noise on
/// `x` (1 mm/s on `v`, 3 N on `F`). Near each reversal the true steps of `x` are below the
/// noise for about ±13 samples, and along `x` as measured `z` takes every spurious reversal:
/// `n` comes out many standard errors low. Along the smoothed path
/// (`Measurement::state_path`, set by `add_noise` as a read record's) every parameter is
/// within three standard errors of the truth.
#[test]
fn states_along_the_smoothed_path_are_not_biased_by_noise_on_x() {
    let spec = LawSpec::new(LawKind::BoucWen);
    let (theta, lin) = ([1e4, 7213.0, 1.5], [1063.0, 2000.0, 2.392e5, 8.0]);
    let m0 = oham_identify::synth::record(
        &spec,
        &theta,
        &lin,
        drive(0.010, 1.0, 5.0, 1000, 0.3),
        1.0,
        1.0,
    )
    .unwrap();
    let mut m = m0.clone();
    oham_identify::synth::add_noise(&mut m, 11, 3.0, 5e-6, 1e-3);
    assert!(m.state_x.is_some(), "the noise on x is resolved");
    let truth: Vec<f64> = theta.iter().chain(&lin).copied().collect();
    let smoothed = fit(&m, &spec);
    for (e, t) in smoothed.estimates.iter().zip(&truth) {
        let se = e.std_error.unwrap();
        assert!(
            (e.value - t).abs() <= 3.0 * se,
            "{}: {} ± {se} against {t}",
            e.name,
            e.value
        );
    }
    let raw = fit(&Measurement { state_x: None, ..m }, &spec);
    let n = &raw.estimates[2];
    assert_eq!(n.name, "n");
    assert!(
        (1.5 - n.value) > 5.0 * n.std_error.unwrap(),
        "raw path: n = {} ± {:?}",
        n.value,
        n.std_error
    );
}

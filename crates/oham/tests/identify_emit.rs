//! `oham identify --emit-config`: the emitted TOML is a valid `oham simulate`/`fit` config,
//! and its (dimensionless) law gives the identified damper force.

use oham::config::Config;
use oham::identify::emit::{EmitOptions, emit_config};
use oham::identify::fit::{FitSettings, fit_law};
use oham::identify::laws::{LawKind, LawSpec, memory_state};
use oham::identify::synth::{add_noise, standard_record};
use oham::model::{DamperLaw, Scaling, sgn};

#[test]
fn emitted_config_is_accepted_and_gives_the_identified_damper_force() {
    let opts = EmitOptions {
        mass: Some(12.0),
        stiffness: Some(3e4),
        alpha: 50.0,
        x0: 0.01,
        v0: 0.0,
        t_end: Some(20.0),
    };
    let cases = [
        (
            LawSpec::new(LawKind::Paper),
            vec![30.0],
            vec![300.0, 10.0, 3000.0],
        ),
        (
            LawSpec::new(LawKind::Bingham),
            vec![],
            vec![300.0, 2000.0, 10.0],
        ),
        (
            LawSpec::new(LawKind::HerschelBulkley),
            vec![2.0],
            vec![200.0, 1500.0, 10.0],
        ),
        (
            LawSpec {
                memory: true,
                inertia: true,
                ..LawSpec::new(LawKind::Bingham)
            },
            vec![25.0],
            vec![300.0, 800.0, 10.0, 2000.0, 0.8],
        ),
    ];
    for (spec, theta, lin) in cases {
        let mut m = standard_record(&spec, &theta, &lin).unwrap();
        add_noise(&mut m, 3, 2.0, 0.0, 0.0);
        let fit = fit_law(&m, &spec, &FitSettings::default()).unwrap();
        let text = emit_config(&fit, &opts, "test").unwrap();
        let cfg = Config::from_toml(&text, "emitted").unwrap_or_else(|e| panic!("{e}\n{text}"));
        let p = cfg.case.params();
        let identified = spec.params(&fit.theta, &fit.lin).unwrap().unwrap();
        let wn = Scaling::new(opts.mass.unwrap(), opts.stiffness.unwrap())
            .unwrap()
            .omega_n();
        let y = memory_state(&m.t, &m.v, identified.mu());
        // F_d (SI) = k · F_d(dimensionless) at x' = ẋ/ω_n, y = ȳ/ω_n, x'' = ẍ/ω_n².
        for i in (m.scored_from..m.t.len()).step_by(37) {
            let (v, a) = (m.v[i], m.a[i]);
            let yi = if spec.memory { y[i] } else { 0.0 };
            let si = identified.damper_force(a, v, yi, sgn(v));
            let dl =
                opts.stiffness.unwrap() * p.damper_force(a / (wn * wn), v / wn, yi / wn, sgn(v));
            assert!(
                (si - dl).abs() <= 1e-9 * (1.0 + si.abs()),
                "{}: {si} vs {dl}",
                spec.label()
            );
        }
        assert_eq!(cfg.case.a(), opts.x0);
    }
}

#[test]
fn laws_with_an_internal_state_cannot_be_emitted() {
    let spec = LawSpec::new(LawKind::BinghamBody);
    let m = standard_record(&spec, &[5e5, 300.0, 2000.0], &[10.0]).unwrap();
    let fit = fit_law(&m, &spec, &FitSettings::default()).unwrap();
    let opts = EmitOptions {
        mass: Some(1.0),
        stiffness: Some(1.0),
        alpha: 0.0,
        x0: 0.0,
        v0: 0.0,
        t_end: Some(1.0),
    };
    assert!(matches!(
        emit_config(&fit, &opts, "test"),
        Err(oham::identify::IdentifyError::NotSimulable { .. })
    ));
}

//! The builder: eq. (40) as a configuration, exact initial conditions, gradients, errors.

use oham_ansatz::{Ansatz, AnsatzBuilder, AnsatzError, Eq40, InitialState, ParamKind, Shape, Trig};
use oham_model::Jet;
use proptest::prelude::*;

fn params(n: usize) -> impl Strategy<Value = Vec<f64>> {
    (
        prop::collection::vec(-20.0..20.0f64, n),
        0.05..3.0f64,
        0.2..4.0f64,
    )
        .prop_map(|(mut c, l, w)| {
            c.push(l);
            c.push(w);
            c
        })
}

fn start() -> impl Strategy<Value = InitialState> {
    (-10.0..10.0f64, -5.0..5.0f64).prop_map(|(x0, v0)| InitialState { x0, v0 })
}

fn close(a: &Jet, b: &Jet, tol: f64) -> bool {
    let d = |x: f64, y: f64| (x - y).abs() <= tol * (1.0 + x.abs().max(y.abs()));
    d(a.x, b.x) && d(a.dx, b.dx) && d(a.ddx, b.ddx) && d(a.memory, b.memory)
}

/// A random configuration: a grid plus optional extras, λ/ω free or fixed.
fn config() -> impl Strategy<Value = AnsatzBuilder> {
    (
        0u32..=3,
        prop::sample::subsequence(vec![0.0, 1.0, 2.0, 3.0], 1..3),
        prop::sample::subsequence(vec![0u32, 1, 3, 5], 1..3),
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(|(deg, rates, harms, x0, fl, fw, forced)| {
            // the grid, plus an undamped cos ωs (once) and a term with a fixed extra rate
            let undamped = Shape::new(0, 0.0, 1, Trig::Cos);
            let mut b = AnsatzBuilder::new(20.0)
                .grid(deg, &rates, &harms)
                .without(undamped)
                .shape(undamped)
                .include_x0(x0);
            b = b.shape(Shape::new(1, 7.0, 2, Trig::Cos).with_fixed_rate(0.5));
            if forced {
                // a forcing's harmonics Ω = 0.9, 2.7, and a fixed frequency beside hω
                for sh in oham_ansatz::forcing_shapes(&[0.9], 2, 0, 1) {
                    b = b.shape(sh);
                }
                b = b.shape(Shape::new(1, 1.0, 1, Trig::Sin).with_fixed_frequency(0.4));
            }
            if fl {
                b = b.fix_lambda(0.7);
            }
            if fw {
                b = b.fix_omega(1.3);
            }
            b
        })
}

proptest! {
    #![proptest_config(oham_testkit::config(100, 100_000))]

    /// The builder's eq. (40) is Eq40: same values and derivatives (all parameters) to 1e-12.
    #[test]
    fn eq40_configuration_equals_eq40(p in params(7), st in start(), s in 0.0..8.0f64, mu in 0.5..40.0f64, fixed in any::<bool>()) {
        let (a, b) = if fixed {
            (Box::new(Eq40::with_fixed_omega(mu, p[8]).unwrap()) as Box<dyn Ansatz>,
             Box::new(AnsatzBuilder::eq40(mu).fix_omega(p[8]).build().unwrap()) as Box<dyn Ansatz>)
        } else {
            (Box::new(Eq40::new(mu).unwrap()) as Box<dyn Ansatz>,
             Box::new(AnsatzBuilder::eq40(mu).build().unwrap()) as Box<dyn Ansatz>)
        };
        let n = a.n_params();
        prop_assert_eq!(n, b.n_params());
        let p = &p[..n];
        for i in 0..n {
            prop_assert_eq!(a.param_name(i), b.param_name(i));
            prop_assert_eq!(a.param_kind(i), b.param_kind(i));
        }
        let (mut ga, mut gb) = (vec![Jet::default(); n], vec![Jet::default(); n]);
        let ja = a.eval_grad(&st, p, s, &mut ga).unwrap();
        let jb = b.eval_grad(&st, p, s, &mut gb).unwrap();
        prop_assert!(close(&ja, &jb, 1e-12), "{ja:?} vs {jb:?}");
        for i in 0..n {
            let scale = 1.0 + ga[i].x.abs() + ga[i].dx.abs() + ga[i].ddx.abs() + ga[i].memory.abs();
            let d = [ga[i].x - gb[i].x, ga[i].dx - gb[i].dx, ga[i].ddx - gb[i].ddx, ga[i].memory - gb[i].memory];
            prop_assert!(d.iter().all(|x| x.abs() <= 1e-12 * scale), "param {i}: {:?} vs {:?}", ga[i], gb[i]);
        }
    }

    /// ICs hold exactly for every configuration and parameter vector; gradient = central differences.
    #[test]
    fn random_configurations(cfg in config(), st in start(), seed in prop::collection::vec(-5.0..5.0f64, 64), s in 0.05..4.0f64, l in 0.1..2.0f64, w in 0.3..3.0f64) {
        let a = match cfg.build() {
            Ok(a) => a,
            Err(e) => {
                let ok = matches!(e, AnsatzError::InvalidConfig { .. });
                prop_assert!(ok);
                return Ok(());
            }
        };
        let n = a.n_params();
        let mut p: Vec<f64> = seed[..n].to_vec();
        for (i, pi) in p.iter_mut().enumerate() {
            match a.param_kind(i) {
                ParamKind::Rate => *pi = l,
                ParamKind::Frequency => *pi = w,
                ParamKind::Coefficient => {}
            }
        }
        let j0 = match a.eval(&st, &p, 0.0) {
            Ok(j) => j,
            Err(e) => {
                let ok = matches!(e, AnsatzError::SingularConstraint { .. });
                prop_assert!(ok);
                return Ok(());
            }
        };
        let scale = 1.0 + p.iter().map(|x| x.abs()).sum::<f64>() * 10.0 + st.x0.abs() * (1.0 + w * w / l);
        prop_assert!((j0.x - st.x0).abs() <= 1e-13 * scale, "x(0) {} vs {}", j0.x, st.x0);
        prop_assert!((j0.dx - st.v0).abs() <= 1e-13 * scale * 10.0, "x'(0) {} vs {}", j0.dx, st.v0);
        let mut g = vec![Jet::default(); n];
        let j = a.eval_grad(&st, &p, s, &mut g).unwrap();
        prop_assert_eq!(j, a.eval(&st, &p, s).unwrap());
        for i in 0..n {
            let h = 1e-5 * (1.0 + p[i].abs());
            let (mut pp, mut pm) = (p.clone(), p.clone());
            pp[i] += h; pm[i] -= h;
            let (jp, jm) = (a.eval(&st, &pp, s).unwrap(), a.eval(&st, &pm, s).unwrap());
            let (mut pp2, mut pm2) = (p.clone(), p.clone());
            pp2[i] += 2.0 * h; pm2[i] -= 2.0 * h;
            let (jp2, jm2) = (a.eval(&st, &pp2, s).unwrap(), a.eval(&st, &pm2, s).unwrap());
            let comps = |j: &Jet| [j.x, j.dx, j.ddx, j.memory];
            let (cp, cm, cp2, cm2) = (comps(&jp), comps(&jm), comps(&jp2), comps(&jm2));
            let fd: [f64; 4] = std::array::from_fn(|k| (cp[k] - cm[k]) / (2.0 * h));
            let fd2: [f64; 4] = std::array::from_fn(|k| (cp2[k] - cm2[k]) / (4.0 * h));
            let an = [g[i].x, g[i].dx, g[i].ddx, g[i].memory];
            for k in 0..4 {
                // the difference quotient's own error (truncation estimated from h vs 2h, and
                // rounding) beside the original allowance
                let f_max = [cp[k], cm[k], cp2[k], cm2[k]].iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let tol = 1e-6 * (1.0 + an[k].abs() + fd[k].abs()) * (1.0 + s * s) * (1.0 + 1.0 / (l * l))
                    + oham_testkit::central_difference_error(fd[k], fd2[k], f_max, h);
                prop_assert!((an[k] - fd[k]).abs() <= tol, "param {} comp {k}: {} vs {}", a.param_name(i), an[k], fd[k]);
            }
        }
        // closed form agrees
        let (f, d, _) = a.closed_form(&st, &p).unwrap().eval(s);
        prop_assert!((f - j.x).abs() <= 1e-12 * (1.0 + f.abs()) * scale);
        prop_assert!((d - j.dx).abs() <= 1e-11 * (1.0 + d.abs()) * scale);
    }

    /// The batch evaluations are the point-by-point ones bit for bit, errors included (a bad
    /// point anywhere, a parameter outside the domain), for Eq40, the builder and the trait's
    /// default loop.
    #[test]
    fn batch_evaluation_is_pointwise_evaluation(cfg in config(), st in start(), p9 in params(7),
            seed in prop::collection::vec(-5.0..5.0f64, 64), pts in prop::collection::vec(0.0..6.0f64, 0..12),
            bad in prop::option::of((0usize..12, prop::sample::select(vec![f64::NAN, f64::INFINITY, -1.0]))),
            mu in 0.5..40.0f64) {
        let built = cfg.build();
        let mut cases: Vec<(Box<dyn Ansatz>, Vec<f64>)> = vec![
            (Box::new(Eq40::new(mu).unwrap()), p9.clone()),
            (Box::new(Pointwise(Eq40::new(mu).unwrap())), p9.clone()),
        ];
        if let Ok(b) = built {
            let n = b.n_params();
            let mut p = seed[..n].to_vec();
            for (i, pi) in p.iter_mut().enumerate() {
                if b.param_kind(i) != ParamKind::Coefficient {
                    *pi = 0.3 + pi.abs();
                }
            }
            cases.push((Box::new(b), p));
        }
        for (a, mut p) in cases {
            let mut s = pts.clone();
            // a non-finite point, or a rate/frequency outside its domain
            match bad {
                Some((k, v)) if v.is_nan() && !s.is_empty() => { let k = k % s.len(); s[k] = v; }
                Some((_, v)) if v == -1.0 => { let n = p.len(); p[n - 1] = v; }
                _ => {}
            }
            let n = a.n_params();
            let mut want = Ok(());
            let (mut jets, mut grads) = (Vec::new(), Vec::new());
            let (mut wjets, mut wgrads) = (Vec::new(), Vec::new());
            for &si in &s {
                let mut g = vec![Jet::default(); n];
                match (a.eval(&st, &p, si), a.eval_grad(&st, &p, si, &mut g)) {
                    (Ok(j), Ok(jg)) => {
                        prop_assert_eq!(j, jg);
                        wjets.push(j);
                        wgrads.extend(g);
                    }
                    (Err(e), _) => { want = Err(e); break; }
                    (Ok(_), Err(e)) => { want = Err(e); break; }
                }
            }
            jets.resize(s.len(), Jet::default());
            grads.resize(s.len() * n, Jet::default());
            let got = a.eval_many(&st, &p, &s, &mut jets);
            // (as text: an error carrying NaN is not equal to itself)
            prop_assert_eq!(format!("{got:?}"), format!("{want:?}"));
            let got_g = a.eval_grad_many(&st, &p, &s, &mut jets.clone(), &mut grads);
            prop_assert_eq!(format!("{got_g:?}"), format!("{want:?}"));
            if want.is_ok() {
                // bitwise: compare the bit patterns (NaN-safe)
                let bits = |j: &[Jet]| j.iter().flat_map(|j| [j.x, j.dx, j.ddx, j.memory].map(f64::to_bits)).collect::<Vec<_>>();
                prop_assert_eq!(bits(&jets), bits(&wjets));
                prop_assert_eq!(bits(&grads), bits(&wgrads));
            }
            // wrong lengths are typed errors, never a panic
            let wrong = a.eval_grad_many(&st, &p, &s, &mut vec![Jet::default(); s.len()], &mut vec![Jet::default(); s.len() * n + 1]);
            let is_len = matches!(wrong, Err(AnsatzError::WrongLength { .. }));
            prop_assert!(is_len);
            let wrong = a.eval_many(&st, &p, &s, &mut vec![Jet::default(); s.len() + 1]);
            let is_len = matches!(wrong, Err(AnsatzError::WrongLength { .. }));
            prop_assert!(is_len);
        }
    }
}

/// An ansatz that forwards `eval` and `eval_grad` only, so the trait's default batch loops run.
struct Pointwise(Eq40);

impl Ansatz for Pointwise {
    fn n_params(&self) -> usize {
        self.0.n_params()
    }
    fn param_name(&self, i: usize) -> String {
        self.0.param_name(i)
    }
    fn param_kind(&self, i: usize) -> ParamKind {
        self.0.param_kind(i)
    }
    fn validate(&self, p: &[f64]) -> Result<(), AnsatzError> {
        self.0.validate(p)
    }
    fn eval(&self, start: &InitialState, p: &[f64], s: f64) -> Result<Jet, AnsatzError> {
        self.0.eval(start, p, s)
    }
    fn eval_grad(
        &self,
        start: &InitialState,
        p: &[f64],
        s: f64,
        grad: &mut [Jet],
    ) -> Result<Jet, AnsatzError> {
        self.0.eval_grad(start, p, s, grad)
    }
}

#[test]
fn configuration_errors() {
    let c = Shape::new(0, 1.0, 1, Trig::Cos);
    let bad = |r: Result<_, AnsatzError>| matches!(r, Err(AnsatzError::InvalidConfig { .. }));
    assert!(bad(AnsatzBuilder::new(20.0).shape(c).build()));
    assert!(bad(AnsatzBuilder::new(20.0).shape(c).shape(c).build()));
    assert!(bad(AnsatzBuilder::new(20.0)
        .shape(Shape::new(0, 1.0, 0, Trig::Sin))
        .shape(c)
        .build()));
    assert!(bad(AnsatzBuilder::new(20.0)
        .shape(Shape::new(9, 1.0, 1, Trig::Cos))
        .shape(c)
        .build()));
    // no shape able to carry x'(0)
    assert!(bad(AnsatzBuilder::new(20.0)
        .shape(c)
        .shape(Shape::new(2, 1.0, 1, Trig::Cos))
        .build()));
    // eliminated shape fixed
    assert!(bad(AnsatzBuilder::eq40(20.0)
        .fix_coefficient(Shape::new(0, 0.0, 1, Trig::Cos), 1.0)
        .build()));
    assert!(matches!(
        AnsatzBuilder::eq40(0.0).build(),
        Err(AnsatzError::OutOfDomain { .. })
    ));
    assert!(matches!(
        AnsatzBuilder::eq40(20.0).fix_omega(-1.0).build(),
        Err(AnsatzError::OutOfDomain { .. })
    ));
    assert!(matches!(
        AnsatzBuilder::eq40(20.0).fix_lambda(f64::NAN).build(),
        Err(AnsatzError::NotFinite { .. })
    ));
    // two s^0 cos shapes eliminated: singular when their rates coincide (λ = 1/2 here)
    let a = AnsatzBuilder::new(20.0)
        .shape(Shape::new(0, 1.0, 0, Trig::Cos))
        .shape(Shape::new(0, 0.0, 0, Trig::Cos).with_fixed_rate(0.5))
        .eliminate(
            Shape::new(0, 1.0, 0, Trig::Cos),
            Shape::new(0, 0.0, 0, Trig::Cos).with_fixed_rate(0.5),
        )
        .build()
        .unwrap();
    assert_eq!(a.n_params(), 2);
    let st = InitialState { x0: 1.0, v0: 0.0 };
    assert!(a.eval(&st, &[0.7, 1.0], 1.0).is_ok());
    assert!(matches!(
        a.eval(&st, &[0.5, 1.0], 1.0),
        Err(AnsatzError::SingularConstraint { .. })
    ));
}

/// Fixed coefficients and fixed λ drop out of the parameter list; names follow shape order.
#[test]
fn parameter_list() {
    let a = AnsatzBuilder::eq40(20.0)
        .fix_coefficient(Shape::new(2, 1.0, 1, Trig::Cos), 0.5)
        .fix_lambda(0.4)
        .build()
        .unwrap();
    let names: Vec<String> = (0..a.n_params()).map(|i| a.param_name(i)).collect();
    assert_eq!(names, ["C2", "C3", "C4", "C5", "C6", "C7", "omega"]);
    let b = AnsatzBuilder::new(20.0)
        .grid(1, &[1.0], &[1])
        .build()
        .unwrap();
    // shapes: cos, sin, s cos, s sin; cos and s cos eliminated → C1 (sin), C2 (s sin), λ, ω
    assert_eq!(b.n_params(), 4);
    assert_eq!(b.eliminated(), [0, 2]);
    let c = AnsatzBuilder::new(20.0).n_z0_shapes(3, 1).build().unwrap();
    assert!(c.n_params() > 20);
}

/// `(power, rate_lambda, rate_fixed, harmonic, trig)` of every shape, in order.
fn shape_list(a: &oham_ansatz::BuiltAnsatz) -> Vec<(u32, f64, f64, u32, Trig)> {
    a.shapes()
        .iter()
        .map(|s| (s.power, s.rate_lambda, s.rate_fixed, s.harmonic, s.trig))
        .collect()
}

#[test]
fn law_shapes_follow_the_law() {
    use oham_model::{DamperLaw, LawStructure, Params};
    let mu = 20.0;
    // The paper's law: the shapes of N(z0) written out by hand from eq. (35) — rates λ (h1),
    // 3λ (h1, h3), the constant, the sgn series' h1, h3 at rate 0, and μ — times s^0, s^1.
    let mut expected = Vec::new();
    for (r, f, h) in [
        (1.0, 0.0, 1),
        (3.0, 0.0, 1),
        (3.0, 0.0, 3),
        (0.0, 0.0, 0),
        (0.0, 0.0, 1),
        (0.0, 0.0, 3),
        (0.0, mu, 0),
    ] {
        for n in 0..=1 {
            expected.push((n, r, f, h, Trig::Cos));
            if h > 0 {
                expected.push((n, r, f, h, Trig::Sin));
            }
        }
    }
    let paper = AnsatzBuilder::new(mu)
        .law_shapes(&LawStructure::paper(), 2, 1)
        .build()
        .unwrap();
    assert_eq!(shape_list(&paper), expected);
    let nz0 = AnsatzBuilder::new(mu).n_z0_shapes(2, 1).build().unwrap();
    assert_eq!(shape_list(&nz0), expected);
    // Params of the paper's case report that structure.
    let p = Params::new(0.1, mu, 1.0, 0.1, 0.1).unwrap();
    assert_eq!(p.structure(), Some(LawStructure::paper()));
    // Herschel–Bulkley k|v|^{1/m}, m = 2: the friction power 1/2 adds rate λ/2 with the odd
    // harmonics; no cubic spring (α = 0) drops the 3λ shapes; no memory drops μ.
    let hb = Params::new(0.0, mu, 0.0, 0.1, 0.0)
        .unwrap()
        .with_herschel_bulkley(0.3, 2.0)
        .unwrap();
    let s = hb.structure().unwrap();
    assert_eq!(s.spring_powers, [1]);
    assert_eq!(s.friction_powers, [0.0, 0.5]);
    assert!(!s.memory);
    let b = AnsatzBuilder::new(mu).law_shapes(&s, 2, 0).build().unwrap();
    let got = shape_list(&b);
    let rates: Vec<(f64, u32)> = got.iter().map(|e| (e.1, e.3)).collect();
    assert_eq!(
        rates,
        [
            (1.0, 1),
            (1.0, 1),
            (0.0, 0),
            (0.0, 1),
            (0.0, 1),
            (0.0, 3),
            (0.0, 3),
            (0.5, 1),
            (0.5, 1),
            (0.5, 3),
            (0.5, 3)
        ]
    );
    assert!(got.iter().all(|e| e.2 == 0.0));
    // A friction power 1 (a viscous-like term) repeats z0's shape: listed once.
    let lin = LawStructure {
        spring_powers: vec![1],
        friction_powers: vec![1.0],
        memory: false,
    };
    let b = AnsatzBuilder::new(mu)
        .law_shapes(&lin, 2, 0)
        .build()
        .unwrap();
    assert_eq!(b.shapes().len(), 2 + 1 + 4 - 2);
}

/// A shape of fixed frequency `Ω` is the shape of harmonic 1 at `ω = Ω` fixed: the same
/// value, derivatives, memory and gradients (the two compute the same complex exponentials
/// by different routes — `sin_cos(Ωs)` against the powers of `e^{iωs}` — so they agree to
/// rounding, a few ulps of the terms).
#[test]
fn fixed_frequency_is_a_fixed_omega_harmonic() {
    let w = 0.9;
    let base = |b: AnsatzBuilder| {
        b.include_x0(false)
            .shape(Shape::new(0, 1.0, 0, Trig::Cos))
            .shape(Shape::new(1, 1.0, 0, Trig::Cos))
            .shape(Shape::new(2, 1.0, 0, Trig::Cos))
    };
    let fixed = base(AnsatzBuilder::new(3.0))
        .shape(Shape::new(0, 0.0, 0, Trig::Cos).with_fixed_frequency(w))
        .shape(Shape::new(0, 0.0, 0, Trig::Sin).with_fixed_frequency(w))
        .shape(Shape::new(1, 0.0, 0, Trig::Sin).with_fixed_frequency(w))
        .fix_omega(2.0)
        .build()
        .unwrap();
    let harmonic = base(AnsatzBuilder::new(3.0))
        .shape(Shape::new(0, 0.0, 1, Trig::Cos))
        .shape(Shape::new(0, 0.0, 1, Trig::Sin))
        .shape(Shape::new(1, 0.0, 1, Trig::Sin))
        .fix_omega(w)
        .build()
        .unwrap();
    assert_eq!(fixed.n_params(), 5);
    assert_eq!(harmonic.n_params(), 5);
    let st = InitialState { x0: 0.7, v0: -0.4 };
    let p = [0.3, -1.1, 0.5, 0.8, 0.6];
    let n = p.len();
    for s in [0.0, 0.3, 1.7, 4.2] {
        let (mut ga, mut gb) = (vec![Jet::default(); n], vec![Jet::default(); n]);
        let ja = fixed.eval_grad(&st, &p, s, &mut ga).unwrap();
        let jb = harmonic.eval_grad(&st, &p, s, &mut gb).unwrap();
        assert!(close(&ja, &jb, 1e-14), "s = {s}: {ja:?} vs {jb:?}");
        for i in 0..n {
            assert!(close(&ga[i], &gb[i], 1e-14), "s = {s}, param {i}");
        }
    }
    let j0 = fixed.eval(&st, &p, 0.0).unwrap();
    assert!((j0.x - st.x0).abs() <= 1e-15 && (j0.dx - st.v0).abs() <= 1e-15);
    // The builder refuses a negative or non-finite fixed frequency.
    for bad in [-1.0, f64::NAN] {
        let e = base(AnsatzBuilder::new(3.0))
            .shape(Shape::new(0, 0.0, 0, Trig::Sin).with_fixed_frequency(bad))
            .build()
            .unwrap_err();
        assert!(
            matches!(
                e,
                AnsatzError::OutOfDomain { .. } | AnsatzError::NotFinite { .. }
            ),
            "{e:?}"
        );
    }
    // forcing_shapes: odd multiples first, then even ones, no repeats.
    let list = oham_ansatz::forcing_shapes(&[0.5, 1.5], 2, 1, 0);
    let freqs: Vec<f64> = list.iter().step_by(2).map(|s| s.frequency_fixed).collect();
    assert_eq!(freqs, vec![0.5, 1.5, 1.0, 4.5, 3.0]);
}

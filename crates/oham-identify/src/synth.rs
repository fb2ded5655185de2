//! Synthetic rig records from known laws: the motion a rig drives, the force a law gives
//! along it, and seeded Gaussian noise. Used by the committed example data
//! (`examples/make_rig.rs`), the tests and the benchmarks.

use crate::data::Measurement;
use crate::error::IdentifyError;
use crate::laws::LawSpec;
use oham_optim::SplitMix64;
use std::path::Path;

/// A sinusoidal drive `x = A sin(2πft)·(1 − e^{−t/τ})` with `τ = ramp/f` (a start-up
/// transient; `ramp = 0` for none), sampled `per_cycle` times per cycle over `cycles` cycles
/// (the end included). Returns `(t, x, v)` with the exact velocity.
pub fn drive(
    amplitude: f64,
    frequency: f64,
    cycles: f64,
    per_cycle: usize,
    ramp: f64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = (cycles * per_cycle as f64).round() as usize + 1;
    let dt = 1.0 / (frequency * per_cycle as f64);
    let w = 2.0 * std::f64::consts::PI * frequency;
    let mut t = Vec::with_capacity(n);
    let mut x = Vec::with_capacity(n);
    let mut v = Vec::with_capacity(n);
    for i in 0..n {
        let ti = i as f64 * dt;
        let (r, dr) = if ramp > 0.0 {
            let tau = ramp / frequency;
            let e = (-ti / tau).exp();
            (1.0 - e, e / tau)
        } else {
            (1.0, 0.0)
        };
        t.push(ti);
        x.push(amplitude * (w * ti).sin() * r);
        v.push(amplitude * (w * (w * ti).cos() * r + (w * ti).sin() * dr));
    }
    (t, x, v)
}

/// Standard normal draws (Box–Muller on [`SplitMix64`]).
pub struct Gaussian(SplitMix64);

impl Gaussian {
    /// A generator with a seed.
    pub fn new(seed: u64) -> Self {
        Gaussian(SplitMix64::new(seed))
    }
    /// One draw of N(0, 1).
    pub fn draw(&mut self) -> f64 {
        let u1 = 1.0 - self.0.next_f64(); // (0, 1]
        let u2 = self.0.next_f64();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The force of `law` with nonlinear values `theta` and linear `lin` (SI, in
/// [`LawSpec::names`] order) along the motion `(t, x, v)`, as a [`Measurement`] with that
/// force (noise-free) and the first `skip_cycles` cycles unscored.
///
/// # Errors
/// As [`LawSpec::force`].
pub fn record(
    law: &LawSpec,
    theta: &[f64],
    lin: &[f64],
    (t, x, v): (Vec<f64>, Vec<f64>, Vec<f64>),
    frequency: f64,
    skip_cycles: f64,
) -> Result<Measurement, IdentifyError> {
    let t_skip = t[0] + skip_cycles / frequency;
    let scored_from = t.partition_point(|&tk| tk < t_skip);
    let n = t.len();
    let mut m = Measurement::from_si(
        Path::new("synthetic"),
        t,
        x,
        v,
        vec![0.0; n],
        frequency,
        scored_from,
    );
    m.f = law.force(&m, theta, lin)?;
    Ok(m)
}

/// Add independent Gaussian noise of standard deviations `sf` (N), `sx` (m), `sv` (m/s) to
/// `F`, `x`, `v` of every sample (drawn in that order per sample from one seeded stream); the
/// velocity's noise is then known ([`Measurement::velocity_noise`] = `sv` where `sv > 0`), and
/// with `sx > 0` the internal states' path is smoothed as a read record's would be where the
/// noise is resolved ([`Measurement::state_x`], the default half-width).
pub fn add_noise(m: &mut Measurement, seed: u64, sf: f64, sx: f64, sv: f64) {
    let mut g = Gaussian::new(seed);
    for i in 0..m.t.len() {
        m.f[i] += sf * g.draw();
        let (dx, dv) = (sx * g.draw(), sv * g.draw());
        m.x[i] += dx;
        m.v[i] += dv;
    }
    if sv > 0.0 {
        m.velocity_noise = Some(sv);
    }
    // As a read record: the internal states' path smoothed where x's noise is resolved.
    if sx > 0.0 {
        let s = crate::data::Sampling::of(&m.t, m.frequency);
        let h = crate::data::half_width_rule(None, s.per_cycle);
        m.state_x = crate::data::state_path_of(&m.t, &m.x, s.theta, h).map(|(path, _)| path);
    }
}

/// The tests' and examples' standard record of `law`: 10 mm at 1 Hz, 200 samples per cycle,
/// 4 cycles with a start-up ramp (τ = 0.3 cycles), the first cycle unscored, noise-free.
///
/// # Errors
/// As [`record`].
pub fn standard_record(
    law: &LawSpec,
    theta: &[f64],
    lin: &[f64],
) -> Result<Measurement, IdentifyError> {
    record(law, theta, lin, drive(0.010, 1.0, 4.0, 200, 0.3), 1.0, 1.0)
}

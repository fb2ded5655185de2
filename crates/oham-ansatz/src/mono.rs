//! Jets of the monomial-exponentials `s^m e^{σs}`: the building blocks every ansatz here is a
//! real linear combination of.

use crate::complex::C64;
use crate::phi::{GroupExp, MAX_JETS, conv_monomials_pre};
use oham_model::Jet;

/// A complex jet: value, first and second derivative, and in-segment memory
/// `μ ∫0^s e^{−μ(s−σ)} f'(σ) dσ` of a complex-valued function.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct CJet {
    pub x: C64,
    pub dx: C64,
    pub ddx: C64,
    pub mem: C64,
}

impl CJet {
    /// `Re(b · self)` as a real [`Jet`].
    #[inline]
    pub fn re_times(&self, b: C64) -> Jet {
        Jet {
            x: re_mul(b, self.x),
            dx: re_mul(b, self.dx),
            ddx: re_mul(b, self.ddx),
            memory: re_mul(b, self.mem),
        }
    }
}

/// `Re(a·b)`.
#[inline]
pub(crate) fn re_mul(a: C64, b: C64) -> f64 {
    a.re * b.re - a.im * b.im
}

/// `acc += Re(b · y)`, component-wise.
#[inline]
pub(crate) fn add_re(acc: &mut Jet, b: C64, y: &CJet) {
    acc.x += re_mul(b, y.x);
    acc.dx += re_mul(b, y.dx);
    acc.ddx += re_mul(b, y.ddx);
    acc.memory += re_mul(b, y.mem);
}

/// Fills `out[m]` (for `m = 0..out.len()`, at most `MAX_JETS` entries) with the jet of
/// `Y_m(s) = s^m e^{σs}`:
///
/// ```text
/// Y_m   = s^m E,                    Y_m'  = (m s^{m−1} + σ s^m) E,
/// Y_m'' = (m(m−1) s^{m−2} + 2mσ s^{m−1} + σ² s^m) E,      E = e^{σs},
/// mem_m = μ ∫0^s e^{−μ(s−τ)} Y_m'(τ) dτ = μ (m J_{m−1} + σ J_m),
/// ```
///
/// with `J_k` the exact, stably evaluated convolution of [`crate::phi::conv_monomials`];
/// `g` holds `σ`, `e^{σs}` and the kernel's exponentials for rate `a = −μ`.
///
/// The kernels are computed for indices `0..kernel` (`kernel ≥ out.len()`): their values
/// depend on the top index (the downward sweep starts there), so a caller that needs fewer
/// jets but the same bits passes the larger table's size.
pub(crate) fn mono_jets(g: &GroupExp, mu: f64, s: f64, kernel: usize, out: &mut [CJet]) {
    let n = out.len();
    debug_assert!(n <= kernel && kernel <= MAX_JETS);
    let sigma = g.sigma;
    let mut j = [C64::ZERO; MAX_JETS];
    conv_monomials_pre(g, s, &mut j[..kernel]);
    // powers s^k E for k = 0..n−1
    let mut p = [C64::ZERO; MAX_JETS];
    p[0] = g.e;
    for k in 1..n {
        p[k] = p[k - 1].scale(s);
    }
    let s2 = sigma * sigma;
    for (m, o) in out.iter_mut().enumerate() {
        let mf = m as f64;
        let pm = p[m];
        let pm1 = if m >= 1 { p[m - 1] } else { C64::ZERO };
        let pm2 = if m >= 2 { p[m - 2] } else { C64::ZERO };
        let jm1 = if m >= 1 { j[m - 1] } else { C64::ZERO };
        o.x = pm;
        o.dx = pm1.scale(mf) + sigma * pm;
        o.ddx = pm2.scale(mf * (mf - 1.0)) + (sigma * pm1).scale(2.0 * mf) + s2 * pm;
        o.mem = (jm1.scale(mf) + sigma * j[m]).scale(mu);
    }
}

//! The scan of a fitted velocity: `x̄'` sampled on 400 steps, a sign change refined by bisection.
//!
//! One [`VelocityScan`] serves every question the drivers ask of a closed form's velocity: where
//! it first reverses ([`VelocityScan::reversal`]), where it last passes from the sign of the
//! motion to the other ([`VelocityScan::last_sign_change`]), and which way it leaves rest
//! ([`VelocityScan::leaves_rest_towards`]). The velocity is the ansatz's own `x̄'` in local time;
//! where the ansatz cannot be evaluated it is NaN, which no sign test accepts.

use oham_ansatz::{Ansatz, InitialState};

/// Smallest reversal time (local) the refined driver snaps to: below it a sign change of `x̄'`
/// is rounding noise of a segment that starts at a reversal.
pub const SNAP_MIN: f64 = 1e-6;

/// Samples of a scan over its horizon.
const SCAN_STEPS: usize = 400;

/// Bisection steps refining a sign change found between two samples.
const BISECTIONS: usize = 80;

/// The local times at which [`VelocityScan::leaves_rest_towards`] looks (fractions of the
/// segment's length); the first nonzero velocity decides.
const LEAVING_REST: [f64; 3] = [0.01, 0.02, 0.05];

/// What a bisection does when it lands on an exact zero of `x̄'`.
#[derive(Clone, Copy)]
enum OnExactZero {
    /// Return it.
    Stop,
    /// Treat it as the other sign and go on.
    Continue,
}

/// The velocity `x̄'(s)` of one ansatz at one parameter vector from one initial state.
pub(crate) struct VelocityScan<'a> {
    ansatz: &'a dyn Ansatz,
    start: &'a InitialState,
    params: &'a [f64],
}

/// Sample `i` of [`SCAN_STEPS`] on `[0, horizon]`.
fn node(horizon: f64, i: usize) -> f64 {
    horizon * i as f64 / SCAN_STEPS as f64
}

impl<'a> VelocityScan<'a> {
    /// The velocity of `ansatz` at `params` from `start`.
    pub(crate) fn new(ansatz: &'a dyn Ansatz, start: &'a InitialState, params: &'a [f64]) -> Self {
        Self {
            ansatz,
            start,
            params,
        }
    }

    /// `x̄'` at local time `s` (NaN where the ansatz cannot be evaluated).
    fn velocity(&self, s: f64) -> f64 {
        self.ansatz
            .eval(self.start, self.params, s)
            .map_or(f64::NAN, |j| j.dx)
    }

    /// Bisection of a sign change on `[lo, hi]`, where `x̄'` has the sign `d` at `lo` and not at
    /// `hi`.
    fn bisect(&self, mut lo: f64, mut hi: f64, d: f64, on_zero: OnExactZero) -> f64 {
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (lo + hi);
            let fm = self.velocity(mid);
            if fm == 0.0 && matches!(on_zero, OnExactZero::Stop) {
                return mid;
            }
            if fm * d > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// The first zero in `(from, horizon]` where `x̄'` passes from the sign `d` of the motion to
    /// the other sign and `is_reversal(zero, d)` accepts it (`d = 0`: the sign of the first
    /// nonzero sample). Samples of the other sign before the motion has taken sign `d` (a start
    /// from rest that first creeps the wrong way) are not a reversal; after a sign change that
    /// `is_reversal` refuses, the scan waits for `x̄'` to take the sign of the motion again.
    pub(crate) fn reversal(
        &self,
        horizon: f64,
        d: f64,
        from: f64,
        is_reversal: impl Fn(f64, f64) -> bool,
    ) -> Option<f64> {
        let mut dir = d;
        let mut a = from;
        let mut fa = self.velocity(a);
        let mut moving = dir != 0.0 && fa * dir > 0.0;
        if dir == 0.0 && fa != 0.0 && fa.is_finite() {
            dir = fa.signum();
            moving = true;
        }
        for i in 1..=SCAN_STEPS {
            let b = node(horizon, i).max(from);
            if b <= a {
                continue;
            }
            let fb = self.velocity(b);
            if !moving {
                if fb.is_finite() && fb != 0.0 && (dir == 0.0 || fb * dir > 0.0) {
                    dir = fb.signum();
                    moving = true;
                }
                a = b;
                fa = fb;
                continue;
            }
            if fb * dir < 0.0 && fa * dir > 0.0 {
                let r = self.bisect(a, b, dir, OnExactZero::Stop);
                if is_reversal(r, dir) {
                    return Some(r);
                }
                // Not a reversal of the motion: wait for x̄' to take the sign of the motion again.
                moving = false;
                a = b;
                fa = fb;
                continue;
            }
            if fb * dir > 0.0 {
                a = b;
                fa = fb;
            }
        }
        None
    }

    /// The last zero in `[SNAP_MIN, len]` where `x̄'` passes from the sign `d` to the other sign,
    /// scanning back from `len`; `None` if `x̄'` never has sign `d` after [`SNAP_MIN`].
    pub(crate) fn last_sign_change(&self, len: f64, d: f64) -> Option<f64> {
        let mut b = len;
        for i in (0..SCAN_STEPS).rev() {
            let a = node(len, i).max(SNAP_MIN);
            if self.velocity(a) * d > 0.0 {
                return Some(self.bisect(a, b, d, OnExactZero::Continue));
            }
            if a <= SNAP_MIN {
                break;
            }
            b = a;
        }
        None
    }

    /// Does the motion, started from rest, first move in direction `d`? `x̄'` at 1%, 2%, 5% of
    /// `length`; the first nonzero value decides (false if none is, or one is NaN).
    pub(crate) fn leaves_rest_towards(&self, d: f64, length: f64) -> bool {
        for f in LEAVING_REST {
            let v = self.velocity(f * length);
            if v != 0.0 {
                return v.signum() == d.signum();
            }
        }
        false
    }
}

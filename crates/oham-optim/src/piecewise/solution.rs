//! What the drivers return — fitted segments, stuck pieces, the piecewise solution — and the
//! assembly that builds it piece by piece.

use super::scan::{SNAP_MIN, VelocityScan};
use crate::error::OptimError;
use crate::local::{FitStats, Termination};
use oham_ansatz::{Ansatz, InitialState};
use oham_model::system::{Period, break_away, mode_at_rest_forced};
use oham_model::{Candidate, DamperLaw, Event, EventKind, Forcing, Jet, Mode, State};
use std::sync::Arc;

/// One fitted segment.
#[derive(Clone)]
pub struct FittedSegment {
    pub(crate) t0: f64,
    pub(crate) t1: f64,
    pub(crate) start: InitialState,
    pub(crate) y0: f64,
    pub(crate) params: Vec<f64>,
    pub(crate) names: Vec<String>,
    pub(crate) cost: f64,
    pub(crate) criterion_cost: f64,
    pub(crate) solved: bool,
    pub(crate) termination: Termination,
    pub(crate) best_start: usize,
    /// Starts a [`crate::Screen`] pruned (0 without one).
    pub(crate) pruned: usize,
    pub(crate) stats: FitStats,
    pub(crate) ansatz: Arc<dyn Ansatz>,
    pub(crate) mu: f64,
    /// For a segment from rest, the direction `±1` the driver let it leave rest in; 0 otherwise.
    pub(crate) direction: f64,
}

impl std::fmt::Debug for FittedSegment {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FittedSegment")
            .field("interval", &(self.t0, self.t1))
            .field("params", &self.named_params())
            .field("cost", &self.cost)
            .field("termination", &self.termination)
            .field("stats", &self.stats)
            .finish()
    }
}

impl FittedSegment {
    /// `[t_k, t_{k+1}]` in absolute time.
    pub fn interval(&self) -> (f64, f64) {
        (self.t0, self.t1)
    }
    /// The segment's starting state `(x_k, v_k)` (local time 0).
    pub fn initial_state(&self) -> InitialState {
        self.start
    }
    /// Memory carried in, `y_k`.
    pub fn y0(&self) -> f64 {
        self.y0
    }
    /// The fitted ansatz parameters.
    pub fn params(&self) -> &[f64] {
        &self.params
    }
    /// Parameter names, as the ansatz reports them.
    pub fn param_names(&self) -> &[String] {
        &self.names
    }
    /// `(name, value)` pairs.
    pub fn named_params(&self) -> Vec<(String, f64)> {
        self.names
            .iter()
            .cloned()
            .zip(self.params.iter().copied())
            .collect()
    }
    /// `J = ∫ R²` over the segment (the least-squares functional, whatever the criterion).
    pub fn cost(&self) -> f64 {
        self.cost
    }
    /// The criterion's own cost `‖r‖²` (equals [`FittedSegment::cost`] for least squares).
    pub fn criterion_cost(&self) -> f64 {
        self.criterion_cost
    }
    /// Whether the criterion was solved: least squares, the winning local fit converged (a
    /// stationary point of `J`); collocation and Galerkin, its residual reached a root
    /// ([`MultiFit::solved`](crate::MultiFit::solved)). A piece cut short at a reversal or stick
    /// keeps its fit's parameters; for a square system it counts as solved only if its
    /// residual on the shortened segment is still a root
    /// ([`SegmentProblem::is_root`](crate::SegmentProblem::is_root)), for least squares it keeps its fit's verdict.
    pub fn solved(&self) -> bool {
        self.solved
    }
    /// Why the best start's local fit stopped.
    pub fn termination(&self) -> Termination {
        self.termination
    }
    /// Index of the winning start (extras first).
    pub fn best_start(&self) -> usize {
        self.best_start
    }
    /// How many of this fit's starts a [`crate::Screen`] ended as
    /// [`Termination::Pruned`] (0 without one).
    pub fn pruned(&self) -> usize {
        self.pruned
    }
    /// Work counters summed over all starts (and, in refined mode, all trial fits).
    pub fn stats(&self) -> FitStats {
        self.stats
    }
    /// The ansatz.
    pub fn ansatz(&self) -> &Arc<dyn Ansatz> {
        &self.ansatz
    }

    /// The jet at absolute time `t` (not range-checked), memory including history.
    pub(crate) fn jet_abs(&self, t: f64) -> Result<Jet, OptimError> {
        let s = t - self.t0;
        let mut j = self.ansatz.eval(&self.start, &self.params, s)?;
        j.memory += self.y0 * (-self.mu * s).exp();
        Ok(j)
    }
}

/// A piece of exact stuck motion: `x = x_s`, `x' = 0`, `y = y_s e^{−μ(t−t_s)}` on
/// `[t_s, t_e]` (see [`PiecewiseSolution`]). Its residual is zero in Filippov's sense, its `J` is 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StuckPiece {
    pub(crate) t0: f64,
    pub(crate) t1: f64,
    pub(crate) x: f64,
    pub(crate) y0: f64,
    pub(crate) mu: f64,
}

impl StuckPiece {
    /// `[t_s, t_e]` in absolute time.
    pub fn interval(&self) -> (f64, f64) {
        (self.t0, self.t1)
    }
    /// The rest position `x_s`.
    pub fn x(&self) -> f64 {
        self.x
    }
    /// The memory at the start of the stick, `y_s`.
    pub fn y0(&self) -> f64 {
        self.y0
    }
    pub(crate) fn jet_abs(&self, t: f64) -> Jet {
        Jet {
            x: self.x,
            dx: 0.0,
            ddx: 0.0,
            memory: self.y0 * (-self.mu * (t - self.t0)).exp(),
        }
    }
}

/// One piece of a [`PiecewiseSolution`], in time order.
#[derive(Debug, Clone, Copy)]
pub enum Piece<'a> {
    /// A fitted ansatz segment.
    Ansatz(&'a FittedSegment),
    /// Exact stuck motion.
    Stuck(&'a StuckPiece),
}

impl Piece<'_> {
    /// The piece's interval.
    pub fn interval(&self) -> (f64, f64) {
        match self {
            Piece::Ansatz(s) => s.interval(),
            Piece::Stuck(s) => s.interval(),
        }
    }
    /// `J = ∫R²` over the piece (0 for a stuck piece).
    pub fn cost(&self) -> f64 {
        match self {
            Piece::Ansatz(s) => s.cost(),
            Piece::Stuck(_) => 0.0,
        }
    }
}

#[derive(Debug, Clone)]
pub(crate) enum PieceSlot {
    Ansatz(usize),
    Stuck(StuckPiece),
}

impl PieceSlot {
    fn t0(&self, segs: &[FittedSegment]) -> f64 {
        match self {
            PieceSlot::Ansatz(i) => segs[*i].t0,
            PieceSlot::Stuck(p) => p.t0,
        }
    }
    fn t1(&self, segs: &[FittedSegment]) -> f64 {
        match self {
            PieceSlot::Ansatz(i) => segs[*i].t1,
            PieceSlot::Stuck(p) => p.t1,
        }
    }
}

/// A piecewise closed-form approximation on `[t_0, t_n]`: fitted ansatz segments and, where
/// the approximation sticks, exact stuck pieces.
///
/// Segment `k` covers `[t_k, t_{k+1}]` and is fitted in local time `s = t − t_k`. It starts
/// from the state of the **previous segment's approximation** at its end —
/// `x_k = x̄_{k−1}(L_{k−1})`, `v_k = x̄'_{k−1}(L_{k−1})`, `y_k = y_{k−1}(L_{k−1})` — never from a
/// numerical solution. The ansatz satisfies `x̄(0) = x_k`, `x̄'(0) = v_k` exactly, so `x` and
/// `x'` are continuous at every breakpoint by construction, and the memory is carried as
/// `y(s) = y_k e^{−μ s} + m(s)`.
///
/// # Stick and slip
/// A Bingham damper stops and holds: once the approximation's own velocity reaches zero at a
/// state `(x_s, y_s)` where friction can hold it — the Filippov test
/// `|x_s + αx_s³ + f0 + 2c·y_s| ≤ β` of [`oham_model::system::can_hold`], applied to the
/// approximation, never to a numerical solution — the next piece is the exact stuck motion
/// ([`StuckPiece`]): `x = x_s`, `x' = 0`, `y = y_s e^{−μ(t−t_s)}`, up to the closed-form slip
/// time of [`oham_model::system::slip_time`] (the formula the reference solver uses) or the end
/// of the interval. On a stuck piece the residual of (29) is zero in Filippov's sense: at
/// `x' = 0` the sign is set-valued, `sgn(0) ∈ [−1, 1]`, and the value `−F/β` makes `R = 0`; so
/// `J` counts the piece as 0. After a slip, and at every reversal, the next segment starts
/// from rest; a start at rest slips in the direction `−sgn F` of the net force (the
/// reference's rule, [`oham_model::system::mode_at_rest`]), and only starts whose motion leaves
/// rest in that direction are tried (all of them if none does). Where a fitted segment from rest
/// first creeps the other way (right after a slip, where `x''(0) = 0`, by amounts at the fit's
/// resolution), that creep is not a reversal: neither the driver's snapping nor
/// [`PiecewiseSolution::events`] counts it.
///
/// # Under forcing
/// With an external force `F(t)` ([`FitSettings::forcing`](crate::FitSettings::forcing)) every
/// segment's residual is that of the forced eq. (29) + F (`R − F(t)`, see
/// [`SegmentProblem`](crate::SegmentProblem)), and the rest test is the reference's under
/// forcing: at `v = 0` and time `t` the mass sticks while `|g(x_s) + 2c y_s − F(t)| ≤ φ(0)`
/// ([`oham_model::system::mode_at_rest_forced`]), and a stuck piece — still `x = x_s`,
/// `y = y_s e^{−μ(t−t_s)}` — ends at the break-away time, the first root of
/// `|g(x_s) + 2c y_s e^{−μ(t−t_s)} − F(t)| = φ(0)`, found by
/// [`oham_model::system::break_away`], the one root finder the reference uses too (without
/// forcing it is the closed form `slip_time`, bit for bit). A forced solution is never
/// periodic in the sense below (the free period does not apply).
///
/// # Default starting point
/// The base of the generated starts ([`Multistart`](crate::Multistart)) is: coefficients 0; rate
/// `λ = FitSettings::rate_guess` (default 0.3); frequency from first-order harmonic balance of
/// the undamped Duffing oscillator at the segment's energy amplitude `a`:
/// `ω = √(1 + ¾ α a²)`, `a` solving `a²/2 + α a⁴/4 = v_k²/2 + x_k²/2 + α x_k⁴/4` (for `α ≤ 0`
/// or a non-positive radicand, `ω = 1`). A warm start — the previous segment's parameters,
/// when its ansatz has the same parameter kinds — is added as an extra start.
///
/// # Periodic solutions
/// For a conservative law the refined driver fits one period `[t_0, t_0 + T]` and the
/// solution is **periodic** ([`PiecewiseSolution::period`]): its pieces cover that one period
/// ([`PiecewiseSolution::fitted_interval`]), and it evaluates anywhere in
/// [`PiecewiseSolution::interval`] `= [t_0, t_end]` at `t_0 + ((t − t_0) mod T)`. Its events
/// are the one period's, repeated every `T` up to `t_end`; [`PiecewiseSolution::total_cost`]
/// is `J` over the one period. The memory `y` repeats with `x` (its start-up transient
/// `y_0 e^{−μt}` included): for a conservative law `c = 0`, so `y` does not enter (29).
#[derive(Clone, Debug)]
pub struct PiecewiseSolution {
    segments: Vec<FittedSegment>,
    slots: Vec<PieceSlot>,
    events: Vec<Event>,
    fits: usize,
    periodic: Option<Periodicity>,
    forcing: Forcing,
}

/// The period of a periodic solution and the end of its domain.
#[derive(Clone, Copy, Debug)]
struct Periodicity {
    period: Period,
    end: f64,
}

impl PiecewiseSolution {
    /// The fitted ansatz segments, in time order (stuck pieces are in [`Self::pieces`]).
    pub fn segments(&self) -> &[FittedSegment] {
        &self.segments
    }
    /// Every piece, ansatz and stuck, in time order.
    pub fn pieces(&self) -> Vec<Piece<'_>> {
        self.slots
            .iter()
            .map(|s| match s {
                PieceSlot::Ansatz(i) => Piece::Ansatz(&self.segments[*i]),
                PieceSlot::Stuck(p) => Piece::Stuck(p),
            })
            .collect()
    }
    /// The switching events of the approximation itself, in time order: a `Reversal` where its
    /// velocity changes sign and friction cannot hold it, `Stick` where a stuck piece begins
    /// (at the start too, for a start at rest that friction holds), `Slip` where one ends
    /// before the end of the interval. Each carries the approximation's state there.
    pub fn events(&self) -> &[Event] {
        &self.events
    }
    /// `[t_0, t_n]`: where the solution evaluates (for a periodic solution `[t_0, t_end]`,
    /// beyond the one period its pieces cover).
    pub fn interval(&self) -> (f64, f64) {
        match &self.periodic {
            Some(p) => (self.fitted_interval().0, p.end),
            None => self.fitted_interval(),
        }
    }
    /// The span of the pieces: [`PiecewiseSolution::interval`] itself, or the one period
    /// `[t_0, t_0 + T]` of a periodic solution.
    pub fn fitted_interval(&self) -> (f64, f64) {
        let segs = &self.segments;
        (
            self.slots[0].t0(segs),
            self.slots[self.slots.len() - 1].t1(segs),
        )
    }
    /// The external force `F(t)` the solution was fitted under ([`FitSettings::forcing`](crate::FitSettings::forcing);
    /// [`Forcing::none`] for the free vibration): its residual is that of the forced
    /// eq. (29) + F, which [`defect_error_estimate`](crate::defect_error_estimate) propagates.
    pub fn forcing(&self) -> &Forcing {
        &self.forcing
    }
    /// The period `T` of a periodic solution (module docs, "Periodic solutions"), with how it
    /// was computed ([`Period::method`]: the closed form or the quadrature); `None` otherwise.
    pub fn period(&self) -> Option<&Period> {
        self.periodic.as_ref().map(|p| &p.period)
    }
    /// This solution, fitted on `[t_0, t_0 + T]`, as a periodic solution with period `T` on
    /// `[t_0, t_end]`: the one period's events inside `(t_0, t_0 + T)` repeated every `T`, and
    /// a start from rest (a turning point) a `Reversal` at every `t_0 + kT`, `k ≥ 1`.
    pub(crate) fn into_periodic(mut self, period: Period, end: f64) -> Self {
        let (a, b) = self.fitted_interval();
        let t = period.period;
        let tol = 1e-12 * end.abs().max(1.0);
        let base = std::mem::take(&mut self.events);
        let from_rest = self
            .segments
            .first()
            .filter(|s| s.t0 == a && s.start.v0 == 0.0)
            .map(|s| State::new(s.start.x0, 0.0, s.y0));
        let mut k = 0usize;
        while a + k as f64 * t <= end + tol {
            let shift = k as f64 * t;
            if let (Some(state), true) = (from_rest, k > 0) {
                self.events.push(Event {
                    t: a + shift,
                    kind: EventKind::Reversal,
                    state,
                });
            }
            for e in base.iter().filter(|e| (k == 0 || e.t > a) && e.t < b - tol) {
                if e.t + shift <= end + tol {
                    self.events.push(Event {
                        t: e.t + shift,
                        ..*e
                    });
                }
            }
            k += 1;
        }
        self.events.sort_by(|x, y| x.t.total_cmp(&y.t));
        self.periodic = Some(Periodicity { period, end });
        self
    }
    /// Breakpoints `t_0 < t_1 < … < t_n` (the ends of every piece; one period of a periodic
    /// solution).
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut b: Vec<f64> = self.slots.iter().map(|s| s.t0(&self.segments)).collect();
        b.push(self.interval().1);
        b
    }
    /// `Σ_k J_k = ∫ R²` over the whole interval (stuck pieces count 0, see the module docs;
    /// over the one period of a periodic solution).
    pub fn total_cost(&self) -> f64 {
        self.segments.iter().map(|s| s.cost).sum()
    }
    /// Work counters summed over all segments.
    pub fn stats(&self) -> FitStats {
        let mut s = FitStats::default();
        for seg in &self.segments {
            s += seg.stats;
        }
        s
    }
    /// Number of multistart fits run to build this solution (refined mode tries several
    /// lengths per segment).
    pub fn fits(&self) -> usize {
        self.fits
    }

    /// `x̄, x̄', x̄''` and the full memory `y` at absolute time `t`. At a breakpoint the later
    /// segment is used (the earlier one agrees in `x`, `x'`, `y`); times within `1e-12·max(1,|t|)`
    /// outside the interval are clamped. A periodic solution evaluates its one period at
    /// `t_0 + ((t − t_0) mod T)`.
    ///
    /// # Errors
    /// [`OptimError::OutOfRange`] outside the interval; ansatz errors (none for a fitted
    /// solution).
    pub fn eval(&self, t: f64) -> Result<Jet, OptimError> {
        let (a, b) = self.interval();
        let tol = 1e-12 * t.abs().max(1.0);
        if !(t >= a - tol && t <= b + tol) {
            return Err(OptimError::OutOfRange { t0: a, t1: b, t });
        }
        let t = match &self.periodic {
            None => t.clamp(a, b),
            Some(p) => {
                let (t_per, end) = (p.period.period, self.fitted_interval().1);
                let u = (t.clamp(a, b) - a).max(0.0);
                let r = u - (u / t_per).floor() * t_per;
                (a + r.clamp(0.0, t_per)).min(end)
            }
        };
        let k = self
            .slots
            .partition_point(|s| s.t0(&self.segments) <= t)
            .saturating_sub(1);
        match &self.slots[k] {
            PieceSlot::Ansatz(i) => self.segments[*i].jet_abs(t),
            PieceSlot::Stuck(p) => Ok(p.jet_abs(t)),
        }
    }

    /// The state `(x, x', y)` at the end of the interval.
    ///
    /// # Errors
    /// As [`PiecewiseSolution::eval`].
    pub fn end_state(&self) -> Result<State, OptimError> {
        let j = self.eval(self.interval().1)?;
        Ok(State::new(j.x, j.dx, j.memory))
    }
}

impl Candidate for PiecewiseSolution {
    /// As [`PiecewiseSolution::eval`]; a jet of `NaN`s outside the interval.
    fn jet(&self, t: f64) -> Jet {
        self.eval(t).unwrap_or(Jet {
            x: f64::NAN,
            dx: f64::NAN,
            ddx: f64::NAN,
            memory: f64::NAN,
        })
    }
}

/// The state `(x, x', y)` of a fitted segment's approximation at its end.
pub(crate) fn end_state(seg: &FittedSegment) -> Result<State, OptimError> {
    let j = seg.jet_abs(seg.t1)?;
    let state = State::new(j.x, j.dx, j.memory);
    check_finite(
        &state,
        ["x at segment end", "x' at segment end", "y at segment end"],
    )?;
    Ok(state)
}

/// [`OptimError::NotFinite`] naming the first non-finite component of `state` (`names` for
/// `x`, `v`, `y`).
pub(crate) fn check_finite(state: &State, names: [&'static str; 3]) -> Result<(), OptimError> {
    for (field, value) in names.into_iter().zip(state.to_array()) {
        if !value.is_finite() {
            return Err(OptimError::NotFinite { field, value });
        }
    }
    Ok(())
}

impl FittedSegment {
    /// The scan of this segment's velocity `x̄'` in local time.
    fn scan(&self) -> VelocityScan<'_> {
        VelocityScan::new(self.ansatz.as_ref(), &self.start, &self.params)
    }

    /// First reversal of the velocity in `(from, horizon)` (`horizon` may exceed the segment's
    /// length: the closed form is extrapolated), by [`VelocityScan::reversal`]: the first zero
    /// where `x̄'` passes from the sign `d` of the motion to the other sign (`d = 0`: the sign
    /// of the first nonzero sample) at a state where the motion can come to rest
    /// ([`FittedSegment::can_reverse`]). `None` if there is none or the zero is the segment's
    /// end itself.
    pub(crate) fn first_reversal<L: DamperLaw + ?Sized>(
        &self,
        (p, forcing): (&L, &Forcing),
        horizon: f64,
        d: f64,
        from: f64,
    ) -> Option<f64> {
        let len = self.t1 - self.t0;
        self.reversal_in((p, forcing), horizon, d, from)
            .filter(|s| (s - len).abs() > 1e-9 * len)
    }

    /// As [`FittedSegment::first_reversal`], but a zero at the segment's end counts.
    pub(crate) fn reversal_in<L: DamperLaw + ?Sized>(
        &self,
        (p, forcing): (&L, &Forcing),
        horizon: f64,
        d: f64,
        from: f64,
    ) -> Option<f64> {
        self.scan().reversal(horizon, d, from, |r, dir| {
            self.can_reverse(p, forcing, r, dir)
        })
    }

    /// The last zero of `x̄'` where it passes from the sign `d` of the motion to the other sign,
    /// scanning back from the segment's end ([`VelocityScan::last_sign_change`]).
    pub(crate) fn last_sign_change(&self, d: f64) -> Option<f64> {
        self.scan().last_sign_change(self.t1 - self.t0, d)
    }

    /// Can the motion in direction `d` come to rest at local time `r` of the segment, in the
    /// approximation's own state there? At `v = 0` the true acceleration in direction `d` is
    /// `d·x'' = −d·F − β` (`F` the holding force `x + αx³ + f0 + 2cy`), so a motion can only stop
    /// where `d·F > −β`: friction holds it (`|F| ≤ β`) or the net force pushes it back. Where the
    /// net force pushes on in direction `d` ([`mode_at_rest`] slips in direction `d`) a sign change
    /// of `x̄'` is not a reversal but the approximation's velocity error — typically just after a
    /// slip from rest, where the true velocity grows from 0 as `t²` and any trial fit of useful
    /// length is wrong about its sign for a while. Under forcing the net force includes
    /// `−F(t)` at the absolute time of the zero ([`mode_at_rest_forced`]).
    fn can_reverse<L: DamperLaw + ?Sized>(&self, p: &L, forcing: &Forcing, r: f64, d: f64) -> bool {
        let t = self.t0 + r;
        match self.jet_abs(t) {
            Ok(j) => mode_at_rest_forced(p, forcing, t, j.x, j.memory).sign() != d,
            Err(_) => true,
        }
    }
}

/// The pieces, events and counters a driver accumulates.
pub(crate) struct Assembly<L> {
    pub(crate) params: L,
    pub(crate) forcing: Forcing,
    pub(crate) segments: Vec<FittedSegment>,
    pub(crate) slots: Vec<PieceSlot>,
    pub(crate) events: Vec<Event>,
    pub(crate) fits: usize,
}

impl<L: DamperLaw> Assembly<L> {
    pub(crate) fn new(params: L, forcing: Forcing) -> Self {
        Self {
            params,
            forcing,
            segments: Vec::new(),
            slots: Vec::new(),
            events: Vec::new(),
            fits: 0,
        }
    }

    pub(crate) fn push_segment(&mut self, seg: FittedSegment) {
        self.slots.push(PieceSlot::Ansatz(self.segments.len()));
        self.segments.push(seg);
    }

    pub(crate) fn event(&mut self, t: f64, kind: EventKind, state: State) {
        self.events.push(Event { t, kind, state });
    }

    /// The motion is at rest at `t` in `state` (`v = 0`). If friction holds it, push the stuck
    /// piece up to the slip time or `t_end` and move `t`, `state` there. Returns the direction of
    /// the motion that follows, or `None` if the mass stays stuck up to `t_end`. `from`: the
    /// direction of the motion that came to rest (0 for none); a `Reversal` event is recorded
    /// when the mass slips on at once the other way.
    ///
    /// The stick test and the slip time are the reference's: [`mode_at_rest_forced`] at the
    /// time `t` and [`break_away`], the one break-away root finder (without forcing the
    /// closed form [`slip_time`](oham_model::system::slip_time), bit for bit; under forcing
    /// the first `t` where `|g(x_s) + 2c y_s e^{−μ(t−t_s)} − F(t)|` reaches the yield force).
    ///
    /// # Errors
    /// [`OptimError::Model`] if the break-away search runs out of its work bound.
    pub(crate) fn at_rest(
        &mut self,
        t: &mut f64,
        state: &mut State,
        t_end: f64,
        from: f64,
    ) -> Result<Option<f64>, OptimError> {
        state.v = 0.0;
        match mode_at_rest_forced(&self.params, &self.forcing, *t, state.x, state.y) {
            Mode::Stick => {}
            mode => {
                if from != 0.0 && mode.sign() != from {
                    self.event(*t, EventKind::Reversal, *state);
                }
                return Ok(Some(mode.sign()));
            }
        }
        let slip = break_away(
            &self.params,
            &self.forcing,
            *t,
            state.x,
            state.y,
            t_end,
            0.0,
        )?;
        if let Some((ts, mode)) = slip {
            if ts <= *t {
                // |F| = β exactly: slips at once, no stick of positive length.
                return Ok(Some(mode.sign()));
            }
        }
        self.event(*t, EventKind::Stick, *state);
        let end = slip.map_or(t_end, |(ts, _)| ts.min(t_end));
        let piece = StuckPiece {
            t0: *t,
            t1: end,
            x: state.x,
            y0: state.y,
            mu: self.params.mu(),
        };
        self.slots.push(PieceSlot::Stuck(piece));
        state.y = piece.jet_abs(end).memory;
        *t = end;
        Ok(match slip {
            Some((ts, mode)) if ts < t_end => {
                self.event(ts, EventKind::Slip, *state);
                Some(mode.sign())
            }
            _ => None,
        })
    }

    /// Reversals strictly inside the fitted segments (the driver records those at piece ends).
    pub(crate) fn finish(mut self) -> Option<PiecewiseSolution> {
        if self.slots.is_empty() {
            return None;
        }
        for seg in &self.segments {
            let len = seg.t1 - seg.t0;
            let mut a = SNAP_MIN;
            // A segment from rest moves the way the net force pushes (the driver's rule); a
            // first creep of its approximation the other way is not a reversal of the motion.
            let mut d = seg.direction;
            // horizon = len: first_reversal never returns the end itself
            while let Some(r) = seg.first_reversal((&self.params, &self.forcing), len, d, a) {
                d = 0.0;
                if let Ok(j) = seg.jet_abs(seg.t0 + r) {
                    self.events.push(Event {
                        t: seg.t0 + r,
                        kind: EventKind::Reversal,
                        state: State::new(j.x, 0.0, j.memory),
                    });
                }
                a = r + SNAP_MIN.max(1e-9 * len);
            }
        }
        self.events.sort_by(|a, b| a.t.total_cmp(&b.t));
        Some(PiecewiseSolution {
            segments: self.segments,
            slots: self.slots,
            events: self.events,
            fits: self.fits,
            periodic: None,
            forcing: self.forcing,
        })
    }
}

/// [`OptimError::NotFinite`] naming the first non-finite component of a driver's initial state.
pub(crate) fn check_state(state: &State) -> Result<(), OptimError> {
    check_finite(state, ["state.x", "state.v", "state.y"])
}

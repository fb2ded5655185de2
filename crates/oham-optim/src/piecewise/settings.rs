//! The settings of one segment fit and of the refined driver.

use crate::error::OptimError;
use crate::functional::{Criterion, SgnRule};
use crate::local::LocalSettings;
use crate::multistart::{Multistart, Screen};
use crate::quadrature::Quadrature;
use oham_model::Forcing;

/// Settings of one segment fit. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct FitSettings {
    /// Quadrature for `J` (default: 16 panels × 8 nodes).
    pub quadrature: Quadrature,
    /// `sgn` rule (default: [`SgnRule::Exact`]).
    pub sgn: SgnRule,
    /// Criterion (default: [`Criterion::LeastSquares`]).
    pub criterion: Criterion,
    /// Local solver settings (default: [`LocalSettings::default`]).
    pub local: LocalSettings,
    /// Multistart settings (default: [`Multistart::default`]).
    pub multistart: Multistart,
    /// Base rate guess `λ` for the generated starts (default: 0.3).
    pub rate_guess: f64,
    /// For collocation and Galerkin only: first fit the segment by least squares (same starts)
    /// and add that solution as an extra start of the square system (default: false). From
    /// generic starts most roots of the square systems are spurious (see
    /// [`Multistart`](crate::Multistart)); this option asks for the root next to the least-squares
    /// fit instead. The segment's stats then include the least-squares work.
    pub seed_from_least_squares: bool,
    /// Run the generated starts only if the caller's extra starts and the warm starts do not
    /// already reach `J ≤ good_enough` ([`crate::multistart_lazy`]; default: `None`, every
    /// start always runs). The refined driver sets it per trial segment
    /// ([`RefineSettings::warm_accept`]).
    pub good_enough: Option<f64>,
    /// The external force `F(t)` on the mass, in absolute time: every segment's residual is
    /// that of the forced eq. (29) + F ([`SegmentSetup`](crate::SegmentSetup)), and the
    /// drivers' stick test and break-away are those under forcing
    /// ([`oham_model::system::mode_at_rest_forced`], [`oham_model::system::break_away`], the
    /// reference's). Default [`Forcing::none`]: the free vibration, bit for bit.
    pub forcing: Forcing,
    /// Screen each round of starts: only the best `keep` after `iterations` trial steps go on
    /// ([`Screen`], [`crate::multistart_screened`]; default `None`, every start runs to its
    /// own end).
    pub screen: Option<Screen>,
}

impl Default for FitSettings {
    fn default() -> Self {
        Self {
            quadrature: Quadrature::default(),
            sgn: SgnRule::Exact,
            criterion: Criterion::LeastSquares,
            local: LocalSettings::default(),
            multistart: Multistart::default(),
            rate_guess: 0.3,
            seed_from_least_squares: false,
            good_enough: None,
            forcing: Forcing::none(),
            screen: None,
        }
    }
}

impl FitSettings {
    /// Check every field.
    ///
    /// # Errors
    /// As [`LocalSettings::validate`], [`Multistart::validate`]; [`OptimError::InvalidSetting`]
    /// for `rate_guess` not finite and positive, or a NaN `good_enough`.
    pub fn validate(&self) -> Result<(), OptimError> {
        self.local.validate()?;
        self.multistart.validate()?;
        if let Some(sc) = &self.screen {
            sc.validate()?;
        }
        if !(self.rate_guess.is_finite() && self.rate_guess > 0.0) {
            return Err(OptimError::InvalidSetting {
                field: "rate_guess",
                value: self.rate_guess,
                reason: "must be finite and > 0",
            });
        }
        if let Some(g) = self.good_enough.filter(|g| g.is_nan()) {
            return Err(OptimError::InvalidSetting {
                field: "good_enough",
                value: g,
                reason: "must not be NaN",
            });
        }
        Ok(())
    }
}

/// Settings of the refined driver. Defaults in brackets.
#[derive(Debug, Clone, PartialEq)]
pub struct RefineSettings {
    /// Settings of every segment fit (default: [`FitSettings::default`] except 4 generated
    /// starts, 60 iterations per local fit, quadrature 8 panels × 8 nodes).
    pub fit: FitSettings,
    /// Accept a segment when `J / L ≤ tol_per_length` (default: 1e-7; chosen from the
    /// robustness sweep, `docs/robustness.md`: at 1e-5 some of its stiff many-cycle dampers end above
    /// 1e-3 and slow creeps between sticks go unresolved, see `docs/method.md` §4a).
    pub tol_per_length: f64,
    /// Longest segment tried (default: 2.0).
    pub max_length: f64,
    /// A trial segment is at most `growth ×` the previous accepted segment's length, but never
    /// shorter than `max_length / 4` (default: 1.5).
    pub growth: f64,
    /// Segments are not split below this length (default: 1e-4).
    pub min_length: f64,
    /// Give up after this many pieces, ansatz and stuck (default: 400).
    pub max_segments: usize,
    /// Give up after this many multistart fits in all, trial lengths included (default: 5000;
    /// the sweep's stiffest many-cycle cases need up to about 1700 at the default tolerance).
    /// With the segment cap this bounds the work of one call; the typed error says where it
    /// stopped.
    pub max_fits: usize,
    /// End segments at velocity reversals of the approximation (default: true).
    pub snap_to_reversals: bool,
    /// Refits per segment while snapping to a reversal (default: 3).
    pub snap_passes: usize,
    /// A trial fit of length `L` runs its generated starts only if its warm starts (the
    /// previous segment's fit, the fit it replaces) do not already reach
    /// `J ≤ warm_accept · tol_per_length · L` ([`FitSettings::good_enough`]; default 0, off:
    /// every start always runs). In refined mode the warm start wins most segments, so `1`
    /// saves most generated starts; the results differ (a segment keeps its warm fit where a
    /// generated start would have found a lower `J`). Measured in
    /// `docs/performance/perf.md` §5 (`cargo run --release -p oham-benches --bin perf`).
    pub warm_accept: f64,
    /// Stop a trial segment's local solves as soon as `J ≤ target_margin · tol_per_length · L`
    /// ([`LocalSettings::target_cost`]; least squares only, where the criterion's cost is `J`):
    /// the segment then meets the tolerance with the factor `target_margin` to spare, and the
    /// winning start is labelled [`Termination::TargetReached`](crate::Termination::TargetReached).
    /// Unlike `warm_accept` every start still runs (each just stops when its work is done), so
    /// the results do not depend on which start finishes first and stay identical on any
    /// thread count. In `[0, 1]`; 0 is off (default: 0). Measured in
    /// `docs/performance/perf.md` §5.
    pub target_margin: f64,
    /// For a conservative law ([`DamperLaw::is_conservative`](oham_model::DamperLaw::is_conservative))
    /// whose motion is bounded, fit one period `[t0, t0 + T]` — `T` from
    /// [`oham_model::system::period`], the closed form or the quadrature — and return the
    /// periodic solution on `[t0, t1]` ([`PiecewiseSolution`](crate::PiecewiseSolution), "Periodic
    /// solutions"; default: true). See [`refine_observed`](crate::refine_observed).
    pub periodic: bool,
}

impl RefineSettings {
    /// The local solvers' [`LocalSettings::target_cost`] for a trial segment of length `l`:
    /// `target_margin · tol_per_length · l` for least squares, else 0 (off).
    pub(crate) fn target_cost(&self, l: f64) -> f64 {
        if self.fit.criterion == Criterion::LeastSquares {
            self.target_margin * self.tol_per_length * l
        } else {
            0.0
        }
    }
}

impl Default for RefineSettings {
    fn default() -> Self {
        let mut fit = FitSettings::default();
        fit.multistart.count = 4;
        fit.local.max_iters = 60;
        fit.quadrature = Quadrature::new(8, 8).unwrap_or_else(|_| unreachable!("8 x 8 is valid"));
        Self {
            fit,
            tol_per_length: 1e-7,
            max_length: 2.0,
            growth: 1.5,
            min_length: 1e-4,
            max_segments: 400,
            max_fits: 5000,
            snap_to_reversals: true,
            snap_passes: 3,
            warm_accept: 0.0,
            target_margin: 0.0,
            periodic: true,
        }
    }
}

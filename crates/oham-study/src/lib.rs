//! **oham-study** — the project's studies of the OHAM implementation, as a library: what
//! `oham reproduce | sweep | convergence` and `cargo xtask reproduce | sweep | convergence` run.
//!
//! - [`reproduction`]: the paper's §4 and Fig. 5 recomputed — the references, the printed
//!   formulas (41)–(43) as printed, our own fits ([`reproduction::run`], options
//!   [`reproduction::ReproduceOpts`]), with the drift check against a committed `fig5.json`.
//! - [`sweep`]: the robustness sweep of the refined driver over random dampers
//!   ([`sweep::run`], [`sweep::SweepOpts`]); case `i` of seed `S` depends only on `(S, i)`,
//!   so shares (`--part K/N`) are independent and concatenate.
//! - [`convergence`]: ansatz families × tolerances on four cases ([`convergence::run`],
//!   [`convergence::ConvergenceOpts`]).
//! - [`paper`]: paper mode, the three steps of §4 with eq. (40) ([`paper::paper_mode`]).
//! - [`published`]: the paper's published data, the project's one copy of the printed numbers
//!   ([`published::Published::paper`], embedded from `data/published.json`).
//! - [`perf`]: the shared code of the performance tables (`perf.md`, `perf.json`).
//! - [`StudyError`]: the crate's one error type.
//!
//! The options structs derive `clap::Args`: the binaries flatten them, so each study's flags
//! are defined once ([`args`] holds their defaults and value parsers).
//!
//! ```
//! use oham_study::published::Published;
//! use oham_study::paper::{PaperVariant, paper_mode};
//!
//! let paper = Published::paper()?;
//! assert_eq!(paper.breakpoints(), [0.0, 3.5, 7.0, 10.0]);
//! let start = paper.printed_step1(true).expect("the paper prints C1..C7, λ, ω");
//! assert_eq!(start.len(), 9);
//! // Paper mode on the printed case, with a small multistart.
//! let case = paper.parameters.to_case("parameters").map_err(|e| e.to_string())?;
//! let mut settings = oham::optim::FitSettings::default();
//! settings.multistart.count = 2;
//! settings.local.max_iters = 30;
//! let sol = paper_mode(&case, &paper, PaperVariant::OmegaFree, &settings)?;
//! assert_eq!(sol.breakpoints(), [0.0, 3.5, 7.0, 10.0]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Library code never prints: it writes the files its caller names and reports progress
//! through callbacks; the binaries print.

pub mod args;
pub mod convergence;
mod error;
pub mod paper;
pub mod perf;
pub mod published;
pub mod reproduction;
pub mod sweep;

pub use error::StudyError;

/// One JSON line per item (the `.jsonl` files of the studies); `path` names the file in errors.
fn json_lines<T: serde::Serialize>(
    items: &[T],
    path: &std::path::Path,
) -> Result<String, StudyError> {
    let mut s = String::new();
    for r in items {
        s += &serde_json::to_string(r).map_err(|source| StudyError::Json {
            origin: path.display().to_string(),
            source,
        })?;
        s.push('\n');
    }
    Ok(s)
}

//! The crate's one error type.

use oham_ansatz::AnsatzError;
use oham_model::ModelError;
use oham_optim::OptimError;
use oham_reference::ReferenceError;
use std::path::PathBuf;

/// What can go wrong in a study. Every variant names where it happened (a file, a fit, a case,
/// a stage) and carries the underlying typed error. [`StudyError::is_input`] tells bad input
/// (exit code 2 in the binaries) from a computation or an output that failed (exit code 1).
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// A file or directory could not be created or written.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file or directory.
        path: PathBuf,
        /// The system's reason.
        source: std::io::Error,
    },
    /// A JSON input (the published coefficients, a committed `fig5.json`, a line of a sweep
    /// file) could not be parsed.
    #[error("cannot parse {origin}: {source}")]
    Json {
        /// The input, e.g. `docs/sweep.jsonl:12` or `data/published.json`.
        origin: String,
        /// The parser's reason.
        source: serde_json::Error,
    },
    /// An input's value breaks its rule.
    #[error("{origin}: {field} = {value}: {rule}")]
    Invalid {
        /// The input (a file, a flag).
        origin: String,
        /// The offending field, e.g. `steps[1].interval`.
        field: String,
        /// The value given, as written back.
        value: String,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// A value of the product layer (a configuration, a case, an ansatz choice) is not valid.
    #[error("{context}: {source}")]
    Oham {
        /// Where: e.g. `case 12` or `data/published.json`.
        context: String,
        /// The product layer's error.
        source: oham::Error,
    },
    /// The model rejected a drawn or listed case.
    #[error("{context}: {source}")]
    Model {
        /// Where: e.g. `case 12 of seed 1`.
        context: String,
        /// The model's error.
        source: ModelError,
    },
    /// A reference solution failed or was asked outside its interval.
    #[error("{context}: {source}")]
    Reference {
        /// Where: e.g. `DOP853`, `reference at t = 3.5`.
        context: String,
        /// The solver's error.
        source: ReferenceError,
    },
    /// An ansatz could not be built or evaluated.
    #[error("{context}: {source}")]
    Ansatz {
        /// Where: e.g. `Eq40`.
        context: String,
        /// The ansatz layer's error.
        source: AnsatzError,
    },
    /// A fit failed.
    #[error("fit `{fit}`: {source}")]
    Fit {
        /// The fit (e.g. `paper-segments`, `case 12`).
        fit: String,
        /// The optimiser's error.
        source: OptimError,
    },
    /// A figure could not be drawn.
    #[error("drawing {}: {message}", path.display())]
    Plot {
        /// The SVG file.
        path: PathBuf,
        /// The plotting backend's reason (plotters' error is not `'static`).
        message: String,
    },
    /// `reproduce --check`: a value drifted from the committed file.
    #[error("--check failed against {}: {first}{}", committed.display(),
        if *more > 0 { format!(" (and {more} more)") } else { String::new() })]
    Drift {
        /// The committed file.
        committed: PathBuf,
        /// The first drift, naming the field and both values.
        first: String,
        /// How many more drifts there are.
        more: usize,
    },
}

impl StudyError {
    /// Is this bad input (a file or value the user can fix) rather than a failed computation?
    pub fn is_input(&self) -> bool {
        match self {
            StudyError::Read { .. } | StudyError::Json { .. } | StudyError::Invalid { .. } => true,
            StudyError::Oham { source, .. } => source.is_input(),
            _ => false,
        }
    }

    pub(crate) fn reference(context: impl Into<String>) -> impl FnOnce(ReferenceError) -> Self {
        let context = context.into();
        move |source| StudyError::Reference { context, source }
    }

    pub(crate) fn ansatz(context: impl Into<String>) -> impl FnOnce(AnsatzError) -> Self {
        let context = context.into();
        move |source| StudyError::Ansatz { context, source }
    }

    pub(crate) fn model(context: impl Into<String>) -> impl FnOnce(ModelError) -> Self {
        let context = context.into();
        move |source| StudyError::Model { context, source }
    }

    pub(crate) fn oham(context: impl Into<String>) -> impl FnOnce(oham::Error) -> Self {
        let context = context.into();
        move |source| StudyError::Oham { context, source }
    }

    pub(crate) fn fit(fit: impl Into<String>) -> impl FnOnce(OptimError) -> Self {
        let fit = fit.into();
        move |source| StudyError::Fit { fit, source }
    }

    pub(crate) fn read(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> Self + '_ {
        move |source| StudyError::Read {
            path: path.to_path_buf(),
            source,
        }
    }

    pub(crate) fn write(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> Self + '_ {
        move |source| StudyError::Write {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Write `text` to `path`, naming the file on failure.
pub(crate) fn write_file(path: &std::path::Path, text: &str) -> Result<(), StudyError> {
    std::fs::write(path, text).map_err(StudyError::write(path))
}

/// Create `dir` (and its parents), naming it on failure.
pub(crate) fn create_dir(dir: &std::path::Path) -> Result<(), StudyError> {
    std::fs::create_dir_all(dir).map_err(StudyError::write(dir))
}

//! The crate's one error type.

use oham_ansatz::AnsatzError;
use oham_optim::OptimError;
use oham_reference::ReferenceError;

/// What can go wrong in the product layer. [`Error::is_input`] tells bad input (exit code 2 in
/// the binary) from a computation that failed (exit code 1).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read.
    #[error("{path}: cannot read: {message}")]
    Read {
        /// The file.
        path: String,
        /// The system's reason.
        message: String,
    },
    /// A configuration is not valid TOML or has a key that does not exist or a value of the
    /// wrong type (the message names the key and the line).
    #[error("{path}: {message}")]
    Parse {
        /// The file (or `<string>`).
        path: String,
        /// The parser's message, on one line.
        message: String,
    },
    /// A value breaks its rule, e.g. `model.mu = -1: must be > 0`.
    #[error("{field} = {value}: {rule}")]
    Invalid {
        /// The dotted key, e.g. `model.mu`.
        field: String,
        /// The value given, as written back.
        value: String,
        /// The rule it breaks.
        rule: String,
    },
    /// The reference solver failed (its message starts with `reference:`).
    #[error("{0}")]
    Reference(#[from] ReferenceError),
    /// An ansatz could not be built or evaluated.
    #[error("ansatz: {0}")]
    Ansatz(#[from] AnsatzError),
    /// A fit failed.
    #[error("{0}")]
    Optim(#[from] OptimError),
    /// A forced steady state or response curve failed (`oham response`).
    #[error("{0}")]
    Forced(#[from] oham_forced::ForcedError),
    /// An output could not be written or drawn.
    #[error("{path}: cannot write: {message}")]
    Write {
        /// The file.
        path: String,
        /// The reason.
        message: String,
    },
}

impl Error {
    /// Is this bad input (a file, key or value the user can fix) rather than a failed
    /// computation?
    pub fn is_input(&self) -> bool {
        matches!(
            self,
            Error::Read { .. }
                | Error::Parse { .. }
                | Error::Invalid { .. }
                | Error::Forced(oham_forced::ForcedError::InvalidSetting { .. })
        )
    }

    pub(crate) fn invalid(field: impl Into<String>, value: impl ToString, rule: &str) -> Self {
        Error::Invalid {
            field: field.into(),
            value: value.to_string(),
            rule: rule.to_string(),
        }
    }
}

//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong reading measurements, identifying a law or writing results.
///
/// Input errors ([`IdentifyError::is_input`]) name the file and, where there is one, the line
/// and column (1-based); the rest are failed computations.
#[derive(Debug, thiserror::Error)]
pub enum IdentifyError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The configuration is not valid TOML or does not have the expected shape.
    #[error("{path}:{line}:{column}: {message}")]
    ConfigSyntax {
        /// The configuration file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The TOML parser's message.
        message: String,
    },
    /// A configuration value breaks a rule.
    #[error("{path}:{line}:{column}: {field} = {value:?}: {rule}")]
    ConfigValue {
        /// The configuration file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The key, e.g. `data.units.x`.
        field: String,
        /// The offending value as written.
        value: String,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// A glob of `[data] files` matched no file.
    #[error("data.files: {pattern:?} matches no file")]
    NoFiles {
        /// The pattern as given.
        pattern: String,
    },
    /// A field of a data file is not a number.
    #[error("{path}:{line}:{column}: {text:?} is not a number")]
    NotANumber {
        /// The data file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column (field index).
        column: usize,
        /// The field as written.
        text: String,
    },
    /// A field of a data file is NaN or infinite.
    #[error("{path}:{line}:{column}: {value} is not finite")]
    NotFinite {
        /// The data file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// The value read.
        value: f64,
    },
    /// A row has another number of columns than the first data row.
    #[error("{path}:{line}:{column}: {found} columns where the first data row has {expected}")]
    ColumnCount {
        /// The data file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column of the first missing or extra field.
        column: usize,
        /// Columns of the first data row.
        expected: usize,
        /// Columns of this row.
        found: usize,
    },
    /// The configuration's `columns` do not fit the file.
    #[error("{path}:{line}: the file has {found} columns, data.columns names {expected}")]
    ColumnsConfig {
        /// The data file.
        path: PathBuf,
        /// 1-based line of the first data row.
        line: usize,
        /// Columns the configuration names.
        expected: usize,
        /// Columns in the file.
        found: usize,
    },
    /// Time does not increase strictly from one row to the next.
    #[error("{path}:{line}:{column}: time {value} does not increase (previous row {previous})")]
    TimeNotIncreasing {
        /// The data file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column of `t`.
        column: usize,
        /// The previous time.
        previous: f64,
        /// This row's time.
        value: f64,
    },
    /// A sample of an in-memory record ([`crate::arrays`]) is NaN or infinite.
    #[error("{name}: {array}[{index}] = {value} is not finite")]
    ArrayNotFinite {
        /// The record's name.
        name: String,
        /// The array: `t`, `x`, `v` or `F`.
        array: &'static str,
        /// 0-based index of the sample.
        index: usize,
        /// The value given.
        value: f64,
    },
    /// The time array of an in-memory record does not increase strictly.
    #[error("{name}: t[{index}] = {value} does not increase (previous sample {previous})")]
    ArrayTimeNotIncreasing {
        /// The record's name.
        name: String,
        /// 0-based index of the sample (≥ 1).
        index: usize,
        /// The previous time, as given.
        previous: f64,
        /// This sample's time, as given.
        value: f64,
    },
    /// An array of an in-memory record has another length than its time array.
    #[error("{name}: {array} has {len} samples where t has {expected}")]
    ArrayLength {
        /// The record's name.
        name: String,
        /// The array: `x`, `v` or `F`.
        array: &'static str,
        /// Its length.
        len: usize,
        /// The length of `t`.
        expected: usize,
    },
    /// A setting or condition of an in-memory record breaks its rule.
    #[error("{name}: {field} = {value}: {rule}")]
    ArraySetting {
        /// The record's name.
        name: String,
        /// The setting (`skip_cycles`, `skip`, `half_width`) or condition (`frequency`,
        /// `current`, …).
        field: String,
        /// The value given.
        value: f64,
        /// The rule it breaks.
        rule: &'static str,
    },
    /// Less than one full cycle remains after the skipped part.
    #[error("{path}: {cycles:.3} cycles remain after the skipped part (at least 1 needed)")]
    TooFewCycles {
        /// The data file.
        path: PathBuf,
        /// Cycles in the scored window.
        cycles: f64,
    },
    /// Fewer than 20 scored samples per fitted parameter.
    #[error(
        "{path}: {samples} scored samples for {parameters} parameters of {law} (at least {needed})"
    )]
    TooFewSamples {
        /// The data file.
        path: PathBuf,
        /// The law.
        law: String,
        /// Scored samples.
        samples: usize,
        /// Fitted parameters.
        parameters: usize,
        /// 20 per parameter.
        needed: usize,
    },
    /// The excitation frequency is neither given nor visible in the data (no two upward
    /// crossings of the mean displacement).
    #[error("{path}: no frequency given and the displacement has no full cycle")]
    NoFrequency {
        /// The data file.
        path: PathBuf,
    },
    /// A condition read from a file name is not a number.
    #[error("{path}: condition {name} = {text:?} from the file name is not a number")]
    BadCondition {
        /// The data file.
        path: PathBuf,
        /// The condition (capture group).
        name: String,
        /// The text captured.
        text: String,
    },
    /// A law name that is not known.
    #[error(
        "law {name:?} is not known (bingham, paper, herschel-bulkley, bingham-body, gamota-filisko, bouc-wen)"
    )]
    UnknownLaw {
        /// The name as given.
        name: String,
    },
    /// A parameter name that the law does not have.
    #[error("law {law} has no parameter {name:?}")]
    UnknownParameter {
        /// The law.
        law: String,
        /// The name asked for.
        name: String,
    },
    /// Eq. (4) needs at least four distinct currents (or fields).
    #[error(
        "field dependence of {parameter}: {distinct} distinct currents/fields, at least {needed} needed"
    )]
    TooFewCurrents {
        /// The parameter.
        parameter: String,
        /// Distinct values found.
        distinct: usize,
        /// At least this many.
        needed: usize,
    },
    /// A file has neither a current nor a field for the field-dependence fit.
    #[error("{path}: no current I or field B for the field dependence")]
    NoCurrent {
        /// The data file.
        path: PathBuf,
    },
    /// The law cannot be emitted as a simulation config.
    #[error("--emit-config: law {law} {reason}")]
    NotSimulable {
        /// The law.
        law: String,
        /// Why.
        reason: &'static str,
    },
    /// An `--emit-config` input that this config needs was not given.
    #[error("--emit-config: {option} is required for a rig config")]
    EmitMissing {
        /// The option.
        option: &'static str,
    },
    /// An `--emit-config` input is out of range.
    #[error("--emit-config: {field} = {value}: {rule}")]
    EmitValue {
        /// The option.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The rule.
        rule: &'static str,
    },
    /// The fit produced a non-finite cost or parameter.
    #[error("{law} on {path}: the fit became non-finite ({stage})")]
    NonFinite {
        /// The data file.
        path: PathBuf,
        /// The law.
        law: String,
        /// Where.
        stage: &'static str,
    },
    /// A free-decay record does not move (every displacement equal).
    #[error("{path}: the displacement is constant: a free-decay record must move")]
    NoMotion {
        /// The record.
        path: PathBuf,
    },
    /// The reference solver failed where it must not (a free-decay fit's optimum, a
    /// synthetic record).
    #[error("{path}: the reference solution failed ({stage}): {source}")]
    Reference {
        /// The record.
        path: PathBuf,
        /// Where.
        stage: &'static str,
        /// The solver's error.
        source: oham_reference::ReferenceError,
    },
    /// A command-line option that a free-decay config does not take.
    #[error("{option} does not apply to a [free_decay] config (it fits eq. (29) only)")]
    NotForDecay {
        /// The option.
        option: &'static str,
    },
    /// The project's Levenberg–Marquardt reported an error.
    #[error("{law}: {source}")]
    Optim {
        /// The law.
        law: String,
        /// The solver's error.
        source: oham_optim::OptimError,
    },
    /// The model's constructor rejected identified parameters.
    #[error("{law}: {source}")]
    Model {
        /// The law.
        law: String,
        /// The model's error.
        source: oham_model::ModelError,
    },
    /// A figure could not be drawn.
    #[error("{path}: drawing failed: {message}")]
    Plot {
        /// The figure's file.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
    /// A report could not be serialised.
    #[error("report: {source}")]
    Json {
        /// serde_json's error.
        source: serde_json::Error,
    },
}

impl IdentifyError {
    /// Whether the error is bad input (exit code 2) rather than a failed computation (1).
    pub fn is_input(&self) -> bool {
        !matches!(
            self,
            IdentifyError::NonFinite { .. }
                | IdentifyError::Optim { .. }
                | IdentifyError::Model { .. }
                | IdentifyError::Reference { .. }
                | IdentifyError::Plot { .. }
                | IdentifyError::Json { .. }
        )
    }
}

/// Line and column (1-based) of a byte offset in a text.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |s| s.chars().count()) + 1;
    (line, column)
}

//! Names of the crate's choices (criteria, local methods), as configurations spell them.

use crate::error::OptimError;

/// The member of `all` whose `name` is `s`, else [`OptimError::UnknownName`] for `field` with the
/// `expected` names: the one `FromStr` behind [`crate::Criterion`] and [`crate::Method`].
pub(crate) fn from_name<T: Copy>(
    all: &[T],
    name: impl Fn(T) -> &'static str,
    s: &str,
    field: &'static str,
    expected: &'static str,
) -> Result<T, OptimError> {
    all.iter()
        .copied()
        .find(|&t| name(t) == s)
        .ok_or_else(|| OptimError::UnknownName {
            field,
            value: s.to_owned(),
            expected,
        })
}

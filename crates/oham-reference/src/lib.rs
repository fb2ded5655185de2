//! # oham-reference — numerical reference solutions (work in progress)
#![warn(missing_docs)]

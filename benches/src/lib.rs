//! Shared set-up for the criterion benchmarks in `benches/benches/`.
#![warn(missing_docs)]

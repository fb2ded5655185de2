//! `reproduce --check`: compare this run's `fig5.json` with the committed one.
//!
//! A number passes if `|new − old| ≤ atol + rtol·max(|old|, |new|)`: relative 1e-9 for
//! everything about the reference and the printed formulas, relative 1e-6 for our fits
//! (`fits`, `step1_comparison`), each with an absolute floor of 1e-12 (so that a `J` of 1e-20,
//! which is zero to the fits' accuracy, is not held to 1e-26); `timing_s` is excluded. Strings,
//! integers, array lengths and the set of keys must match exactly. The committed file is read
//! before this run writes anything, so `--out docs/reproduction --check` compares with what was
//! committed, not with itself.

use crate::StudyError;
use serde_json::Value;
use std::path::Path;

/// Relative tolerance for reference and published values.
pub const TOL_EXACT: f64 = 1e-9;
/// Relative tolerance for the fits.
pub const TOL_FITS: f64 = 1e-6;
/// Absolute floor of every tolerance.
pub const ATOL: f64 = 1e-12;

/// Read the committed file (before the run overwrites anything).
///
/// # Errors
/// [`StudyError::Read`] or [`StudyError::Json`] naming the file.
pub fn read_committed(committed: &Path) -> Result<Value, StudyError> {
    let text = std::fs::read_to_string(committed).map_err(StudyError::read(committed))?;
    serde_json::from_str(&text).map_err(|source| StudyError::Json {
        origin: committed.display().to_string(),
        source,
    })
}

/// Compare the committed file's content `old` (read by [`read_committed`]) with the JSON text
/// of this run.
///
/// # Errors
/// [`StudyError::Drift`] with the first drift and the count of the others;
/// [`StudyError::Json`] if `now` is not JSON.
pub fn compare_files(committed: &Path, old: &Value, now: &str) -> Result<(), StudyError> {
    let new: Value = serde_json::from_str(now).map_err(|source| StudyError::Json {
        origin: "this run's fig5.json".to_string(),
        source,
    })?;
    let mut drifts = compare(old, &new).into_iter();
    match drifts.next() {
        None => Ok(()),
        Some(first) => Err(StudyError::Drift {
            committed: committed.to_path_buf(),
            first,
            more: drifts.len(),
        }),
    }
}

/// Every drift between `old` (committed) and `new`, as one line each naming the field.
pub fn compare(old: &Value, new: &Value) -> Vec<String> {
    let mut out = Vec::new();
    walk("", old, new, None, &mut out);
    out
}

fn tolerance_for(top: &str) -> Option<f64> {
    match top {
        "timing_s" => None,
        "fits" | "step1_comparison" => Some(TOL_FITS),
        _ => Some(TOL_EXACT),
    }
}

fn walk(path: &str, old: &Value, new: &Value, tol: Option<f64>, out: &mut Vec<String>) {
    match (old, new) {
        (Value::Object(a), Value::Object(b)) => {
            for (k, va) in a {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                let tol = if path.is_empty() {
                    tolerance_for(k)
                } else {
                    tol
                };
                if path.is_empty() && tol.is_none() {
                    continue;
                }
                match b.get(k) {
                    Some(vb) => walk(&p, va, vb, tol, out),
                    None => out.push(format!("{p}: missing in this run")),
                }
            }
            for k in b.keys().filter(|k| !a.contains_key(*k)) {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                if !(path.is_empty() && tolerance_for(k).is_none()) {
                    out.push(format!("{p}: not in the committed file"));
                }
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                out.push(format!(
                    "{path}: length {} committed, {} now",
                    a.len(),
                    b.len()
                ));
                return;
            }
            for (i, (va, vb)) in a.iter().zip(b).enumerate() {
                walk(&format!("{path}[{i}]"), va, vb, tol, out);
            }
        }
        (Value::Number(a), Value::Number(b)) => {
            let (x, y) = (
                a.as_f64().unwrap_or(f64::NAN),
                b.as_f64().unwrap_or(f64::NAN),
            );
            let rtol = tol.unwrap_or(TOL_EXACT);
            let bound = ATOL + rtol * x.abs().max(y.abs());
            // NaN differences fail too.
            let within = (x - y).abs() <= bound;
            if !within {
                out.push(format!(
                    "{path}: committed {x:e}, now {y:e} (|diff| {:.3e} > {bound:.3e} = {ATOL:e} + {rtol:e}·max)",
                    (x - y).abs()
                ));
            }
        }
        (a, b) if a == b => {}
        (a, b) => out.push(format!("{path}: committed {a}, now {b}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn names_the_drifted_field() {
        let old = json!({"published": {"steps": [{"J": 1.0}]}, "fits": [{"J": 2.0}], "timing_s": {"total": 1.0}});
        let new = json!({"published": {"steps": [{"J": 1.0 + 2e-9}]}, "fits": [{"J": 2.0 + 1e-6}], "timing_s": {"total": 9.0}});
        let d = compare(&old, &new);
        assert_eq!(d.len(), 1, "{d:?}");
        assert!(d[0].starts_with("published.steps[0].J:"), "{}", d[0]);
        assert!(compare(&old, &old).is_empty());
        let new = json!({"published": {"steps": [{"J": 1.0}]}, "fits": [{"J": 2.0 + 5e-6}], "timing_s": {}});
        let d = compare(&old, &new);
        assert_eq!(d.len(), 1, "{d:?}");
        assert!(d[0].starts_with("fits[0].J:"), "{}", d[0]);
        // Relative: a large value may move more in absolute terms, a small one less.
        let big = json!({"published": {"J": 896.0}});
        assert!(compare(&big, &json!({"published": {"J": 896.0 + 5e-7}})).is_empty());
        assert_eq!(
            compare(&big, &json!({"published": {"J": 896.0 + 2e-6}})).len(),
            1
        );
        let small = json!({"published": {"x": 1e-3}});
        assert_eq!(
            compare(&small, &json!({"published": {"x": 1e-3 + 1e-11}})).len(),
            1
        );
        // The absolute floor: a J that is zero to the fits' accuracy.
        let tiny = json!({"fits": [{"J": 3.7e-20}]});
        assert!(compare(&tiny, &json!({"fits": [{"J": 9.1e-20}]})).is_empty());
    }

    #[test]
    fn structure_changes_are_drifts() {
        let old = json!({"grid": [0.0, 0.25], "reference": {"method": "a"}});
        let new = json!({"grid": [0.0], "reference": {"method": "b"}, "extra": 1});
        let d = compare(&old, &new);
        assert_eq!(d.len(), 3, "{d:?}");
        assert!(d.iter().any(|s| s.starts_with("grid: length")));
        assert!(d.iter().any(|s| s.starts_with("reference.method")));
        assert!(d.iter().any(|s| s.starts_with("extra")));
    }
}

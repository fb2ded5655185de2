//! `reproduce --check`: compare this run's `fig5.json` with the committed one.
//!
//! Tolerances (absolute): 1e-9 for everything about the reference and the printed formulas,
//! 1e-6 for our fits (`fits`, `step1_comparison`); `timing_s` is excluded. Strings, integers,
//! array lengths and the set of keys must match exactly.

use serde_json::Value;
use std::path::Path;

/// Tolerance for reference and published values.
pub const TOL_EXACT: f64 = 1e-9;
/// Tolerance for the fits.
pub const TOL_FITS: f64 = 1e-6;

/// Compare the committed file with the JSON text of this run.
pub fn compare_files(committed: &Path, now: &str) -> Result<(), String> {
    let text = std::fs::read_to_string(committed)
        .map_err(|e| format!("--check: cannot read {}: {e}", committed.display()))?;
    let old: Value = serde_json::from_str(&text)
        .map_err(|e| format!("--check: cannot parse {}: {e}", committed.display()))?;
    let new: Value =
        serde_json::from_str(now).map_err(|e| format!("--check: this run's JSON: {e}"))?;
    let drifts = compare(&old, &new);
    match drifts.first() {
        None => Ok(()),
        Some(first) => Err(format!(
            "--check failed against {}: {first}{}",
            committed.display(),
            if drifts.len() > 1 {
                format!(" (and {} more)", drifts.len() - 1)
            } else {
                String::new()
            }
        )),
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
            let tol = tol.unwrap_or(TOL_EXACT);
            // NaN differences fail too.
            let within = (x - y).abs() <= tol;
            if !within {
                out.push(format!(
                    "{path}: committed {x:e}, now {y:e} (|diff| {:.3e} > {tol:e})",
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
        let new = json!({"published": {"steps": [{"J": 1.0 + 2e-9}]}, "fits": [{"J": 2.0 + 5e-7}], "timing_s": {"total": 9.0}});
        let d = compare(&old, &new);
        assert_eq!(d.len(), 1, "{d:?}");
        assert!(d[0].starts_with("published.steps[0].J:"), "{}", d[0]);
        assert!(compare(&old, &old).is_empty());
        let new = json!({"published": {"steps": [{"J": 1.0}]}, "fits": [{"J": 2.0 + 2e-6}], "timing_s": {}});
        let d = compare(&old, &new);
        assert_eq!(d.len(), 1, "{d:?}");
        assert!(d[0].starts_with("fits[0].J:"), "{}", d[0]);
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

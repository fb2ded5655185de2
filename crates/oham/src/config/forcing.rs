//! The `[forcing]` table: an external force on the mass (`oham_model::Forcing`).
//!
//! ```toml
//! [forcing]
//! kind = "harmonic"      # or "harmonics" (amplitudes, frequencies, phases = [...]),
//!                        # "force-record", "ground-acceleration" (times, values = [...],
//!                        # or file = "record.csv": columns t, value)
//! amplitude = 0.5        # F, in (29)'s scaling ([dimensional] configs: newtons)
//! frequency = 1.3        # Ω, in (29)'s time ([dimensional] configs: hertz)
//! phase = 0.0            # radians (default 0)
//! ```
//!
//! With a `[dimensional]` table the values are physical: a force `F̄` in newtons is `F̄/k` in
//! (29)'s scaling (the friction force is `kβ`, the offset `k f0`), a frequency `f` in hertz
//! is `Ω = 2π f / ω_n` (`t = ω_n t̄`), record times in seconds are `ω_n t̄`, and a ground
//! acceleration `ā_g` in m/s² is `ā_g/ω_n²` (acting as `−m a_g` with the structural mass
//! `m = 1` of (29)'s scaling).
//!
//! A record is given inline (`times`, `values`) or as a file (`file`, relative to the config
//! file's directory): two columns `t, value`, comma- or whitespace-separated, an optional
//! header line and `#` comments, read by the rig files' reader (every bad field an error naming
//! the file, line and column; time strictly increasing). A `[dimensional]` config may give
//! `units = { t = "s" | "ms", value = ... }` — a force in `"N"` or `"kN"`, a ground
//! acceleration in `"m/s^2"`, `"mm/s^2"` or `"g"` (9.806 65 m/s²) — defaults s, N, m/s².

use oham_identify::IdentifyError;
use oham_identify::data::{parse_table, si_columns, unit_value};
use oham_model::{Dimensional, Forcing, Harmonic};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

use crate::error::Error;

/// The raw `[forcing]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawForcing {
    kind: String,
    amplitude: Option<f64>,
    frequency: Option<f64>,
    phase: Option<f64>,
    amplitudes: Option<Vec<f64>>,
    frequencies: Option<Vec<f64>>,
    phases: Option<Vec<f64>>,
    times: Option<Vec<f64>>,
    values: Option<Vec<f64>>,
    file: Option<String>,
    units: Option<BTreeMap<String, String>>,
}

/// A validated `[forcing]` table: the forcing in (29)'s scaling and how it was given.
#[derive(Debug, Clone, PartialEq)]
pub struct ForcingConfig {
    /// The forcing in (29)'s scaling.
    pub forcing: Forcing,
    /// `"harmonic"`, `"harmonics"`, `"force-record"` or `"ground-acceleration"`.
    pub kind: String,
    /// The harmonics as given (amplitude, frequency, phase) in the config's units (newtons
    /// and hertz for a `[dimensional]` config), for `oham check` to print beside the scaled
    /// ones.
    pub given: Vec<Harmonic>,
}

fn required<T>(v: Option<T>, field: &str, kind: &str) -> Result<T, Error> {
    v.ok_or_else(|| {
        Error::invalid(
            field,
            "missing",
            &format!("is required for kind = \"{kind}\""),
        )
    })
}

fn unused<T>(v: &Option<T>, field: &str, kind: &str) -> Result<(), Error> {
    match v {
        Some(_) => Err(Error::invalid(
            field,
            "given",
            &format!("is not used by kind = \"{kind}\""),
        )),
        None => Ok(()),
    }
}

/// Validate a `[forcing]` table (scaled by `dim` for a `[dimensional]` config; a record
/// `file` relative to `base`).
pub(crate) fn forcing_config(
    raw: RawForcing,
    dim: Option<&Dimensional>,
    base: &Path,
) -> Result<ForcingConfig, Error> {
    let kind = raw.kind.as_str();
    let omega_n = dim.map_or(1.0, |d| d.scaling().omega_n());
    let force_scale = dim.map_or(1.0, |d| 1.0 / d.k());
    let freq_scale = dim.map_or(1.0, |_| 2.0 * std::f64::consts::PI / omega_n);
    let model = |field: &str, e: oham_model::ModelError| {
        Error::invalid(format!("forcing.{field}"), &e, "is rejected by the model")
    };
    let (forcing, given) = match kind {
        "harmonic" | "harmonics" => {
            unused(&raw.file, "forcing.file", kind)?;
            unused(&raw.units, "forcing.units", kind)?;
            unused(&raw.times, "forcing.times", kind)?;
            unused(&raw.values, "forcing.values", kind)?;
            let given: Vec<Harmonic> = if kind == "harmonic" {
                unused(&raw.amplitudes, "forcing.amplitudes", kind)?;
                unused(&raw.frequencies, "forcing.frequencies", kind)?;
                unused(&raw.phases, "forcing.phases", kind)?;
                vec![Harmonic {
                    amplitude: required(raw.amplitude, "forcing.amplitude", kind)?,
                    frequency: required(raw.frequency, "forcing.frequency", kind)?,
                    phase: raw.phase.unwrap_or(0.0),
                }]
            } else {
                unused(&raw.amplitude, "forcing.amplitude", kind)?;
                unused(&raw.frequency, "forcing.frequency", kind)?;
                unused(&raw.phase, "forcing.phase", kind)?;
                let a = required(raw.amplitudes, "forcing.amplitudes", kind)?;
                let f = required(raw.frequencies, "forcing.frequencies", kind)?;
                let p = raw.phases.unwrap_or_else(|| vec![0.0; a.len()]);
                if f.len() != a.len() || p.len() != a.len() {
                    return Err(Error::invalid(
                        "forcing.frequencies, forcing.phases",
                        format!(
                            "{} amplitudes, {} frequencies, {} phases",
                            a.len(),
                            f.len(),
                            p.len()
                        ),
                        "must have as many entries as forcing.amplitudes",
                    ));
                }
                (0..a.len())
                    .map(|i| Harmonic {
                        amplitude: a[i],
                        frequency: f[i],
                        phase: p[i],
                    })
                    .collect()
            };
            let scaled: Vec<Harmonic> = given
                .iter()
                .map(|h| Harmonic {
                    amplitude: h.amplitude * force_scale,
                    frequency: h.frequency * freq_scale,
                    phase: h.phase,
                })
                .collect();
            let forcing =
                Forcing::harmonics(&scaled).map_err(|e| model("amplitude/frequency/phase", e))?;
            (forcing, given)
        }
        "force-record" | "ground-acceleration" => {
            for (v, f) in [
                (&raw.amplitude, "forcing.amplitude"),
                (&raw.frequency, "forcing.frequency"),
                (&raw.phase, "forcing.phase"),
            ] {
                unused(v, f, kind)?;
            }
            for (v, f) in [
                (&raw.amplitudes, "forcing.amplitudes"),
                (&raw.frequencies, "forcing.frequencies"),
                (&raw.phases, "forcing.phases"),
            ] {
                unused(v, f, kind)?;
            }
            let (t, v) = match raw.file {
                Some(file) => {
                    unused(&raw.times, "forcing.times", kind)?;
                    unused(&raw.values, "forcing.values", kind)?;
                    read_record(&base.join(file))?
                }
                None => (
                    required(raw.times, "forcing.times", kind)?,
                    required(raw.values, "forcing.values", kind)?,
                ),
            };
            let (t_si, v_si) = record_units(raw.units.as_ref(), kind, dim.is_some())?;
            let t: Vec<f64> = t.iter().map(|t| t * t_si * omega_n).collect();
            let forcing = if kind == "force-record" {
                let v: Vec<f64> = v.iter().map(|v| v * v_si * force_scale).collect();
                Forcing::force_record(&t, &v)
            } else {
                let v: Vec<f64> = v.iter().map(|v| v * v_si / (omega_n * omega_n)).collect();
                Forcing::ground_acceleration(&t, &v, 1.0)
            }
            .map_err(|e| model("times/values", e))?;
            (forcing, Vec::new())
        }
        other => {
            return Err(Error::invalid(
                "forcing.kind",
                other,
                "must be one of \"harmonic\", \"harmonics\", \"force-record\", \"ground-acceleration\"",
            ));
        }
    };
    Ok(ForcingConfig {
        forcing,
        kind: kind.to_string(),
        given,
    })
}

/// The two columns `t, value` of a record file.
fn read_record(path: &Path) -> Result<(Vec<f64>, Vec<f64>), Error> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| Error::Read {
        path: shown.clone(),
        message: e.to_string(),
    })?;
    let parse = |message: String| Error::Parse {
        path: shown.clone(),
        message,
    };
    let rows = parse_table(path, &text).map_err(|e| parse(format!("forcing.file: {e}")))?;
    if let Some((line, fields)) = rows.first()
        && fields.len() != 2
    {
        return Err(parse(format!(
            "forcing.file: line {line}: {} columns: a record has two, t and value",
            fields.len()
        )));
    }
    let (t, mut cols) = si_columns(path, &rows, (0, 1.0), &[(1, 1.0)]).map_err(|e| match e {
        IdentifyError::TimeNotIncreasing {
            line,
            column,
            previous,
            value,
            ..
        } => parse(format!(
            "forcing.file: line {line}, column {column}: time {value} does not increase (previous {previous})"
        )),
        other => parse(format!("forcing.file: {other}")),
    })?;
    let v = cols.pop().unwrap_or_default();
    if t.len() < 2 {
        return Err(parse(format!(
            "forcing.file: {} samples: a record needs at least two",
            t.len()
        )));
    }
    Ok((t, v))
}

/// The SI values of a record's time and value units (`forcing.units`; a `[dimensional]`
/// config only).
fn record_units(
    units: Option<&BTreeMap<String, String>>,
    kind: &str,
    dimensional: bool,
) -> Result<(f64, f64), Error> {
    let Some(units) = units else {
        return Ok((1.0, 1.0));
    };
    if !dimensional {
        return Err(Error::invalid(
            "forcing.units",
            "given",
            "needs a [dimensional] config (a [model] config's record is in (29)'s scaling)",
        ));
    }
    let (quantity, known) = if kind == "force-record" {
        ("F", "N, kN")
    } else {
        ("a", "m/s^2, mm/s^2, g")
    };
    let (mut t_si, mut v_si) = (1.0, 1.0);
    for (key, name) in units {
        let (q, slot, list) = match key.as_str() {
            "t" => ("t", &mut t_si, "s, ms"),
            "value" => (quantity, &mut v_si, known),
            other => {
                return Err(Error::invalid(
                    format!("forcing.units.{other}"),
                    name,
                    "unknown key (t, value)",
                ));
            }
        };
        *slot = unit_value(q, name).ok_or_else(|| {
            Error::invalid(
                format!("forcing.units.{key}"),
                name,
                &format!("unknown unit (one of {list})"),
            )
        })?;
    }
    Ok((t_si, v_si))
}

#[cfg(test)]
mod tests {
    use crate::config::Config;
    use crate::error::Error;

    const MODEL: &str = "[model]\nc = 0.1\nmu = 2.0\nalpha = 0.0\nbeta = 0.3\nf0 = 0.0\nA = 0.0\nv0 = 0.0\n[time]\nt_end = 5.0\n";

    #[test]
    fn harmonic_table_parses_and_scales() {
        let cfg = Config::from_toml(
            &format!("{MODEL}[forcing]\nkind = \"harmonic\"\namplitude = 0.4\nfrequency = 0.8\n"),
            "t",
        )
        .unwrap();
        let f = cfg.forcing.unwrap();
        assert_eq!(f.forcing.eval(0.0), 0.4);
        assert_eq!(f.forcing.harmonic_terms()[0].frequency, 0.8);
        let dim = "[dimensional]\nm = 2.0\nc_bar = 0.0\nmu_bar = 1.0\nk = 8.0\nalpha = 0.0\nbeta = 0.1\nf0 = 0.0\nA = 0.0\nv0_bar = 0.0\n[time]\nt_end = 5.0\n[forcing]\nkind = \"harmonic\"\namplitude = 4.0\nfrequency = 1.0\n";
        let cfg = Config::from_toml(dim, "d").unwrap();
        let f = cfg.forcing.unwrap();
        let h = f.forcing.harmonic_terms()[0];
        // 4 N over k = 8 N/m; 1 Hz = 2π rad/s over ω_n = √(k/m) = 2 rad/s.
        assert_eq!(h.amplitude, 0.5);
        assert!((h.frequency - std::f64::consts::PI).abs() <= 1e-15);
        assert_eq!(f.given[0].amplitude, 4.0);
    }

    #[test]
    fn bad_tables_name_the_field() {
        let check = |table: &str, field: &str| match Config::from_toml(
            &format!("{MODEL}[forcing]\n{table}"),
            "t",
        ) {
            Err(Error::Invalid { field: f, .. }) => assert!(f.contains(field), "{f} vs {field}"),
            Err(Error::Parse { message, .. }) => assert!(message.contains(field), "{message}"),
            other => panic!("accepted {table}: {other:?}"),
        };
        check("kind = \"square\"\n", "forcing.kind");
        check(
            "kind = \"harmonic\"\nfrequency = 1.0\n",
            "forcing.amplitude",
        );
        check(
            "kind = \"harmonic\"\namplitude = 1.0\nfrequency = -1.0\n",
            "forcing.",
        );
        check(
            "kind = \"harmonics\"\namplitudes = [1.0]\nfrequencies = [1.0, 2.0]\n",
            "forcing.frequencies",
        );
        check(
            "kind = \"force-record\"\ntimes = [0.0, 0.0]\nvalues = [1.0, 2.0]\n",
            "forcing.times",
        );
        check(
            "kind = \"harmonic\"\namplitude = 1.0\nfrequency = 1.0\nbogus = 2\n",
            "bogus",
        );
    }

    #[test]
    fn simulate_runs_the_forced_reference_and_fit_follows_it() {
        use crate::run::{Method, simulate};
        let text =
            format!("{MODEL}[forcing]\nkind = \"harmonic\"\namplitude = 0.8\nfrequency = 0.5\n");
        let cfg = Config::from_toml(&text, "t").unwrap();
        let sim = simulate(&cfg, Method::Dop853 { rtol: 1e-10 }, 0.5).unwrap();
        let problem = oham_reference::Problem::new(cfg.case, 0.0, cfg.t_end)
            .unwrap()
            .with_forcing(cfg.forcing.as_ref().unwrap().forcing.clone());
        let sol = oham_reference::Dop853::new(1e-10, 1e-10)
            .unwrap()
            .solve(&problem)
            .unwrap();
        for (t, x) in sim.t.iter().zip(&sim.x) {
            assert_eq!(*x, sol.state_at(*t).unwrap().x);
        }
        // At rest at x = 0 the forcing 0.8 > β = 0.3 moves the mass: a forced motion.
        assert!(sim.x.iter().any(|x| x.abs() > 1e-3));
        // `oham fit` fits the forced transient (docs/forced.md, "OHAM under forcing"): complete,
        // within the issue's 1e-6 of the forced reference, the harmonics Ω, 3Ω appended.
        let rep = crate::run::fit(&cfg, &mut |_| std::ops::ControlFlow::Continue(())).unwrap();
        assert!(rep.complete && rep.t_reached == cfg.t_end);
        assert!(rep.max_abs_error <= 1e-6, "{:e}", rep.max_abs_error);
        let shapes = rep.settings.forcing_shapes.as_ref().map(Vec::len);
        assert_eq!(shapes, Some(4));
    }

    #[test]
    fn example_configs_parse() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
        for name in [
            "forced_stick_slip",
            "forced_stiff_cubic",
            "forced_ground_record",
        ] {
            let cfg = Config::load(&dir.join(format!("{name}.toml"))).unwrap();
            assert!(cfg.forcing.is_some(), "{name}");
        }
    }

    /// A scratch directory of this test's own.
    fn scratch(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("oham-forcing-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    const DIM: &str = "[dimensional]\nm = 2.0\nc_bar = 0.0\nmu_bar = 1.0\nk = 8.0\nalpha = 0.0\nbeta = 0.1\nf0 = 0.0\nA = 0.0\nv0_bar = 0.0\n[time]\nt_end = 5.0\n";

    /// A record file (header, comments, odd spacing, units) is the inline record in other
    /// units: the same forcing at every time, to rounding of the unit conversion.
    #[test]
    fn a_record_file_is_the_inline_record_in_its_units() {
        let d = scratch("file");
        std::fs::write(
            d.join("rec 1.csv"),
            "# a rig log\ntime [ms],  a [g]\n0, 0.0\n250,0.5  # mid\n\n500 , -0.25\n1000, 0.1\n",
        )
        .unwrap();
        let inline = Config::from_toml(
            &format!("{DIM}[forcing]\nkind = \"ground-acceleration\"\ntimes = [0.0, 0.25, 0.5, 1.0]\nvalues = [0.0, 4.903325, -2.4516625, 0.980665]\n"),
            "inline",
        )
        .unwrap();
        let filed = Config::from_toml_in(
            &format!("{DIM}[forcing]\nkind = \"ground-acceleration\"\nfile = \"rec 1.csv\"\nunits = {{ t = \"ms\", value = \"g\" }}\n"),
            "filed",
            &d,
        )
        .unwrap();
        let (a, b) = (
            inline.forcing.unwrap().forcing,
            filed.forcing.unwrap().forcing,
        );
        // ω_n = 2: the record spans (29)'s time [0, 2].
        for i in 0..=40 {
            let t = 0.05 * f64::from(i);
            let (fa, fb) = (a.eval(t), b.eval(t));
            assert!(
                (fa - fb).abs() <= 4.0 * f64::EPSILON * fa.abs().max(1.0),
                "{t}: {fa} vs {fb}"
            );
        }
    }

    #[test]
    fn bad_record_files_name_file_line_and_column() {
        let d = scratch("bad");
        let check = |body: &str, units: &str, expect: &[&str]| {
            std::fs::write(d.join("r.csv"), body).unwrap();
            let text =
                format!("{DIM}[forcing]\nkind = \"force-record\"\nfile = \"r.csv\"\n{units}");
            let e = Config::from_toml_in(&text, "c", &d).unwrap_err();
            let m = e.to_string();
            assert!(e.is_input(), "{m}");
            for w in expect {
                assert!(m.contains(w), "{m} lacks {w}");
            }
        };
        check("0, 1\n1, abc\n", "", &["r.csv", "2", "abc"]);
        check("0, 1\n1, NaN\n", "", &["r.csv", "2"]);
        check("0, 1\n1, 2\n1, 3\n", "", &["line 3", "does not increase"]);
        check("0, 1, 2\n1, 2, 3\n", "", &["line 1", "3 columns"]);
        check("0, 1\n", "", &["1 samples"]);
        check(
            "0, 1\n1, 2\n",
            "units = { value = \"g\" }\n",
            &["forcing.units.value", "N, kN"],
        );
        check(
            "0, 1\n1, 2\n",
            "units = { x = \"m\" }\n",
            &["forcing.units.x"],
        );
        check("0, 1\n1, 2\n", "times = [0.0, 1.0]\n", &["forcing.times"]);
        // A missing file is a read error naming it.
        let text = format!("{DIM}[forcing]\nkind = \"force-record\"\nfile = \"none.csv\"\n");
        let e = Config::from_toml_in(&text, "c", &d).unwrap_err();
        assert!(
            matches!(e, Error::Read { .. }) && e.to_string().contains("none.csv"),
            "{e}"
        );
        // Units need physical units to convert from.
        let text = format!(
            "{MODEL}[forcing]\nkind = \"force-record\"\ntimes = [0.0, 1.0]\nvalues = [1.0, 2.0]\nunits = {{ t = \"s\" }}\n"
        );
        match Config::from_toml(&text, "c") {
            Err(Error::Invalid { field, .. }) => assert_eq!(field, "forcing.units"),
            other => panic!("{other:?}"),
        }
    }
}

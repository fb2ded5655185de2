//! The `[forcing]` table: an external force on the mass (`oham_model::Forcing`).
//!
//! ```toml
//! [forcing]
//! kind = "harmonic"      # or "harmonics" (amplitudes, frequencies, phases = [...]),
//!                        # "force-record", "ground-acceleration" (times, values = [...])
//! amplitude = 0.5        # F, in (29)'s scaling ([dimensional] configs: newtons)
//! frequency = 1.3        # Ω, in (29)'s time ([dimensional] configs: hertz)
//! phase = 0.0            # radians (default 0)
//! ```
//!
//! With a `[dimensional]` table the values are physical: a force `F̄` in newtons is `F̄/k` in
//! (29)'s scaling (the friction force is `kβ`, the offset `k f0`), a frequency `f` in hertz
//! is `Ω = 2π f / ω_n` (`t = ω_n t̄`), record times in seconds are `ω_n t̄`, and a ground
//! acceleration `ā_g` in m/s² is `ā_g/ω_n²` (acting as `−m a_g` with the structural mass
//! `m = 1` of (29)'s scaling). Record files are not read yet: give `times` and `values`.

use oham_model::{Dimensional, Forcing, Harmonic};
use serde::Deserialize;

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

/// Validate a `[forcing]` table (scaled by `dim` for a `[dimensional]` config).
pub(crate) fn forcing_config(
    raw: RawForcing,
    dim: Option<&Dimensional>,
) -> Result<ForcingConfig, Error> {
    let kind = raw.kind.as_str();
    let omega_n = dim.map_or(1.0, |d| d.scaling().omega_n());
    let force_scale = dim.map_or(1.0, |d| 1.0 / d.k());
    let freq_scale = dim.map_or(1.0, |_| 2.0 * std::f64::consts::PI / omega_n);
    let model = |field: &str, e: oham_model::ModelError| {
        Error::invalid(format!("forcing.{field}"), &e, "is rejected by the model")
    };
    if let Some(f) = &raw.file {
        return Err(Error::invalid(
            "forcing.file",
            f,
            "record files are not read yet: give times = [...] and values = [...]",
        ));
    }
    let (forcing, given) = match kind {
        "harmonic" | "harmonics" => {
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
            let t = required(raw.times, "forcing.times", kind)?;
            let v = required(raw.values, "forcing.values", kind)?;
            let t: Vec<f64> = t.iter().map(|t| t * omega_n).collect();
            let forcing = if kind == "force-record" {
                let v: Vec<f64> = v.iter().map(|v| v * force_scale).collect();
                Forcing::force_record(&t, &v)
            } else {
                let v: Vec<f64> = v.iter().map(|v| v / (omega_n * omega_n)).collect();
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
    fn simulate_runs_the_forced_reference_and_fit_refuses() {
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
        match crate::run::fit(&cfg, &mut |_| std::ops::ControlFlow::Continue(())) {
            Err(Error::Invalid { field, .. }) => assert_eq!(field, "forcing"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn example_configs_parse() {
        for (name, text) in [
            (
                "forced_stick_slip",
                include_str!("../../examples/forced_stick_slip.toml"),
            ),
            (
                "forced_stiff_cubic",
                include_str!("../../examples/forced_stiff_cubic.toml"),
            ),
            (
                "forced_ground_record",
                include_str!("../../examples/forced_ground_record.toml"),
            ),
        ] {
            let cfg = Config::from_toml(text, name).unwrap();
            assert!(cfg.forcing.is_some(), "{name}");
        }
    }
}

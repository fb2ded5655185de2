//! `oham`: OHAM for your own Bingham damper, from a TOML configuration (`check`, `simulate`,
//! `fit`, `export`, built on the `oham` crate), and the project's studies (`reproduce`,
//! `sweep`, `convergence`, from the `oham-study` crate; the same code and flags as
//! `cargo xtask reproduce | sweep | convergence`).
//!
//! Exit codes: 0 success, 1 a computation failed, 2 bad input (arguments, file, key or value).
#![allow(clippy::print_stdout, clippy::print_stderr)] // A binary: it reports to the terminal.

use clap::{Parser, Subcommand, ValueEnum};
use oham::config::{Config, FitMode};
use oham::run::{self, Method};
use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "oham", version, about = "OHAM for Bingham (MR) damper models")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    Dop853,
    Rk4,
}

#[derive(Clone, Copy, ValueEnum)]
enum Language {
    Text,
    Latex,
    Python,
    Mathematica,
}

#[derive(Clone, Copy, ValueEnum)]
enum Format {
    Csv,
    Json,
}

#[derive(Subcommand)]
enum Command {
    /// A damper's law and parameters from test-rig measurements (oham::identify).
    Identify(IdentifyArgs),
    /// Validate a configuration and print the dimensionless parameters (and the scaling).
    Check {
        /// The TOML configuration.
        config: PathBuf,
    },
    /// The reference solution on [0, t_end], sampled every --dt (t_end included).
    Simulate {
        /// The TOML configuration.
        config: PathBuf,
        /// Reference method.
        #[arg(long, value_enum, default_value = "dop853")]
        method: MethodArg,
        /// DOP853's rtol = atol.
        #[arg(long, default_value_t = 1e-10)]
        rtol: f64,
        /// RK4's step.
        #[arg(long, default_value_t = 1e-3)]
        h: f64,
        /// Sampling interval of the output.
        #[arg(long, default_value_t = 0.25)]
        dt: f64,
        /// Output format: CSV (header t,x,v,y) or JSON (with events and solver stats).
        #[arg(long, value_enum, default_value = "csv")]
        format: Format,
        /// Write here instead of standard output.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also draw x(t), the phase portrait and the force loops into this SVG.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// The frequency response of a harmonic \[forcing\]: amplitude, phase, stuck fraction,
    /// peak force and stability against the forcing frequency, by pseudo-arclength
    /// continuation through folds (points in arclength order; JSON).
    Response {
        /// The TOML configuration (with a `[forcing]` table of kind "harmonic").
        config: PathBuf,
        /// FROM:TO:N — the frequency range and the density N (`W:W:1` is one frequency).
        #[arg(long)]
        omega: String,
        /// Write the JSON here (otherwise to standard output).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Draw the response curve into this SVG (amplitude, phase, stuck fraction and peak
        /// force against Ω; stable and unstable parts; turning points).
        #[arg(long)]
        plot: Option<PathBuf>,
        /// W1,W2,…: also draw the steady force–displacement and force–velocity loops at these
        /// frequencies into `<plot>_loops.svg` (needs --plot).
        #[arg(long, requires = "plot", value_delimiter = ',')]
        loops: Vec<f64>,
        /// Along a curve, also fit OHAM over one steady period at every point (`oham_error`,
        /// its estimate and the periodicity defect; 0.4–2 s per point). A single frequency
        /// always has them.
        #[arg(long)]
        oham: bool,
        /// No progress bar on standard error.
        #[arg(long)]
        quiet: bool,
    },
    /// The OHAM approximation per \[fit\] (through stick and slip), compared with the reference.
    Fit {
        /// The TOML configuration.
        config: PathBuf,
        /// Write the JSON report here (otherwise to standard output).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also draw the approximation, the reference and the error into this SVG.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// No progress line on standard error.
        #[arg(long)]
        quiet: bool,
    },
    /// The closed form of every piece of a fit report (the JSON of `oham fit`), as in eq. (41).
    Export {
        /// The fit report.
        report: PathBuf,
        /// Output language.
        #[arg(long, value_enum, default_value = "text")]
        format: Language,
        /// Decimals of every number (the paper prints 10).
        #[arg(long, default_value_t = 10)]
        digits: usize,
        /// Write here instead of standard output.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The paper's §4 and Fig. 5 recomputed: reference solutions (DOP853 and RK4), the
    /// published formulas (41)-(43) as printed, our own OHAM fits; prints the tables and writes
    /// fig5.svg, fig5.csv, fig5.json and report.md (the same code as `cargo xtask reproduce`).
    Reproduce(oham_study::reproduction::ReproduceOpts),
    /// The robustness sweep: random dampers refined by OHAM and compared with the reference;
    /// writes sweep.jsonl, robustness.md and robustness.svg (`--part K/N` for one share of a
    /// batch job, `--from` to write the page from the shares' lines).
    Sweep(oham_study::sweep::SweepOpts),
    /// The convergence study: refined OHAM over ansatz families x tolerances on four cases;
    /// writes convergence.md, three SVGs and convergence.jsonl.
    Convergence(oham_study::convergence::ConvergenceOpts),
}

/// What a command can fail with: the product layer's errors or a study's.
#[derive(Debug)]
enum Failure {
    Oham(oham::Error),
    Study(&'static str, oham_study::StudyError),
    /// `oham fit` wrote its report but stopped before `t_end` (the report's `error` says why).
    FitStopped {
        t_reached: f64,
        reason: String,
    },
}

impl From<oham::Error> for Failure {
    fn from(e: oham::Error) -> Self {
        Failure::Oham(e)
    }
}

impl Failure {
    fn study(task: &'static str) -> impl FnOnce(oham_study::StudyError) -> Self {
        move |e| Failure::Study(task, e)
    }

    fn is_input(&self) -> bool {
        match self {
            Failure::Oham(e) => e.is_input(),
            Failure::Study(_, e) => e.is_input(),
            Failure::FitStopped { .. } => false,
        }
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Oham(e) => write!(f, "{e}"),
            Failure::Study(task, e) => write!(f, "{task}: {e}"),
            Failure::FitStopped { t_reached, reason } => write!(
                f,
                "fit: stopped at t = {t_reached}: {reason} (the report holds the pieces up to there)"
            ),
        }
    }
}

fn write(path: &Path, text: &str) -> Result<(), oham::Error> {
    std::fs::write(path, text).map_err(|e| oham::Error::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// The law's own parameters in words (empty for the paper's law).
fn law_words(p: &oham::model::Params) -> String {
    let mut s = String::new();
    if p.c0() != 0.0 {
        s += &format!(", c0 = {}", p.c0());
    }
    if p.consistency() != 0.0 {
        s += &format!(", k = {}, m = {}", p.consistency(), p.flow_index());
    }
    if p.added_mass() != 0.0 {
        s += &format!(", added mass = {}", p.added_mass());
    }
    s
}

fn title(cfg: &Config) -> String {
    let p = cfg.case.params();
    let law = if p.is_paper_law() {
        String::new()
    } else {
        format!("{}: ", p.law_name())
    };
    format!(
        "{law}c = {}, μ = {}, α = {}, β = {}, f0 = {}{}, A = {}, v0 = {}",
        p.c(),
        p.mu(),
        p.alpha(),
        p.beta(),
        p.f0(),
        law_words(p),
        cfg.case.a(),
        cfg.case.v0()
    )
}

fn check(cfg: &Config) {
    let p = cfg.case.params();
    println!("dimensionless parameters (eq. (29)-(30)):");
    println!(
        "  c = {:?}\n  mu = {:?}\n  alpha = {:?}\n  beta = {:?}\n  f0 = {:?}\n  A = {:?}\n  v0 = {:?}",
        p.c(),
        p.mu(),
        p.alpha(),
        p.beta(),
        p.f0(),
        cfg.case.a(),
        cfg.case.v0()
    );
    println!("law: {}{}", p.law_name(), law_words(p));
    if let Some(d) = &cfg.dimensional {
        let s = d.scaling();
        println!(
            "scaling (corrected eq. (28), t = t_bar * sqrt(k/m)): omega_n = {:?}, so t_end = {} is {:?} in dimensional time",
            s.omega_n(),
            cfg.t_end,
            s.to_dimensional_time(cfg.t_end)
        );
    }
    println!("interval: [0, {}]", cfg.t_end);
    if let Some(f) = &cfg.forcing {
        println!("forcing: {}", f.kind);
        for (h, g) in f.forcing.harmonic_terms().iter().zip(&f.given) {
            if cfg.dimensional.is_some() {
                println!(
                    "  F = {:?} (given {:?} N), Omega = {:?} (given {:?} Hz), phase = {:?}",
                    h.amplitude, g.amplitude, h.frequency, g.frequency, h.phase
                );
            } else {
                println!(
                    "  F = {:?}, Omega = {:?}, phase = {:?}",
                    h.amplitude, h.frequency, h.phase
                );
            }
        }
        if !f.forcing.breaks().is_empty() {
            println!(
                "  {} samples on [{:?}, {:?}]",
                f.forcing.breaks().len(),
                f.forcing.breaks()[0],
                f.forcing.breaks()[f.forcing.breaks().len() - 1]
            );
        }
    }
    match &cfg.fit.mode {
        FitMode::Refine { tol } if cfg.fit.warm_accept > 0.0 => println!(
            "fit: refined mode, J/L <= {tol:e}, warm_accept = {}",
            cfg.fit.warm_accept
        ),
        FitMode::Refine { tol } => println!("fit: refined mode, J/L <= {tol:e}"),
        FitMode::Breakpoints(b) => println!("fit: breakpoints {b:?}"),
    }
    println!(
        "  starts = {}, criterion = {}, method = {}, ansatz = {}",
        cfg.fit.starts, cfg.fit.criterion, cfg.fit.method, cfg.fit.ansatz
    );
}

fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Identify(_) => unreachable!("main runs identify before run"),
        Command::Export {
            report,
            format,
            digits,
            out,
        } => {
            let json = std::fs::read_to_string(&report).map_err(|e| oham::Error::Read {
                path: report.display().to_string(),
                message: e.to_string(),
            })?;
            let language = match format {
                Language::Text => oham::export::Language::Text,
                Language::Latex => oham::export::Language::Latex,
                Language::Python => oham::export::Language::Python,
                Language::Mathematica => oham::export::Language::Mathematica,
            };
            if digits > 17 {
                return Err(oham::Error::Invalid {
                    field: "--digits".into(),
                    value: digits.to_string(),
                    rule: "must be at most 17".into(),
                }
                .into());
            }
            let text =
                oham::export::export(&json, &report.display().to_string(), language, digits)?;
            match &out {
                Some(path) => write(path, &text)?,
                None => print!("{text}"),
            }
            Ok(())
        }
        Command::Reproduce(opts) => {
            let outcome =
                oham_study::reproduction::run(&opts, &mut |line| eprintln!("reproduce: {line}"))
                    .map_err(Failure::study("reproduce"))?;
            print!("{}", outcome.text);
            Ok(())
        }
        Command::Sweep(opts) => {
            let start = std::time::Instant::now();
            let progress = |done: usize, total: usize, failed: usize| {
                eprint!(
                    "{}",
                    oham_study::sweep::progress_line(done, total, failed, start.elapsed())
                );
            };
            oham_study::sweep::run(&opts, &progress).map_err(Failure::study("sweep"))?;
            println!("sweep: wrote {}", opts.out_dir().display());
            Ok(())
        }
        Command::Convergence(opts) => {
            let start = std::time::Instant::now();
            let progress = |done: usize, total: usize| {
                eprint!(
                    "{}",
                    oham_study::convergence::progress_line(done, total, start.elapsed())
                );
            };
            oham_study::convergence::run(&opts, &progress)
                .map_err(Failure::study("convergence"))?;
            println!("convergence: wrote {}", opts.out_dir().display());
            Ok(())
        }
        Command::Check { config } => {
            check(&Config::load(&config)?);
            Ok(())
        }
        Command::Response {
            config,
            omega,
            out,
            plot,
            loops,
            oham,
            quiet,
        } => {
            let cfg = Config::load(&config)?;
            let parts: Vec<&str> = omega.split(':').collect();
            let bad = || oham::Error::Invalid {
                field: "--omega".into(),
                value: omega.clone(),
                rule: "must be FROM:TO:N (numbers, N a positive integer)".into(),
            };
            let [from, to, n] = parts[..] else {
                return Err(bad().into());
            };
            let from: f64 = from.parse().map_err(|_| bad())?;
            let to: f64 = to.parse().map_err(|_| bad())?;
            let n: usize = n.parse().map_err(|_| bad())?;
            let bar = progress_bar(quiet, 1, "response [{bar:40}] {pos} points ({elapsed})");
            let rep = oham::response::response(&cfg, from, to, n, oham, &mut |done, max| {
                bar.set_length(max as u64);
                bar.set_position(done as u64);
            });
            bar.finish_and_clear();
            let rep = rep?;
            let text = serde_json::to_string_pretty(&rep).unwrap_or_default() + "\n";
            match &out {
                Some(path) => {
                    write(path, &text)?;
                    println!(
                        "response: {} points, {} turning points{}; wrote {}",
                        rep.points.len(),
                        rep.points.iter().filter(|p| p.turning_point).count(),
                        if rep.complete {
                            ""
                        } else {
                            " (incomplete: the work bound ended it)"
                        },
                        path.display()
                    );
                }
                None => print!("{text}"),
            }
            if let Some(path) = &plot {
                oham::plot::response(path, &rep.points, &title(&cfg))?;
                eprintln!("response: drew {}", path.display());
                if !loops.is_empty() {
                    let steady = loops
                        .iter()
                        .map(|&w| oham::response::steady_loop(&cfg, w, 600))
                        .collect::<Result<Vec<_>, _>>()?;
                    let stem = path.file_stem().map_or_else(
                        || "response".to_string(),
                        |s| s.to_string_lossy().into_owned(),
                    );
                    let lp = path.with_file_name(format!("{stem}_loops.svg"));
                    oham::plot::loops(&lp, &steady, &title(&cfg))?;
                    eprintln!("response: drew {}", lp.display());
                }
            }
            Ok(())
        }
        Command::Simulate {
            config,
            method,
            rtol,
            h,
            dt,
            format,
            out,
            plot,
        } => {
            let cfg = Config::load(&config)?;
            let method = match method {
                MethodArg::Dop853 => Method::Dop853 { rtol },
                MethodArg::Rk4 => Method::Rk4 { h },
            };
            let sim = run::simulate(&cfg, method, dt)?;
            let text = match format {
                Format::Csv => sim.to_csv(),
                Format::Json => serde_json::to_string_pretty(&sim).unwrap_or_default() + "\n",
            };
            match &out {
                Some(path) => write(path, &text)?,
                None => print!("{text}"),
            }
            if let Some(path) = &plot {
                let none = oham::model::Forcing::default();
                let forcing = cfg.forcing.as_ref().map_or(&none, |f| &f.forcing);
                oham::plot::simulation(path, &sim, cfg.case.params(), forcing, &title(&cfg))?;
            }
            Ok(())
        }
        Command::Fit {
            config,
            out,
            plot,
            quiet,
        } => {
            let cfg = Config::load(&config)?;
            // A progress bar over [0, t_end] on a terminal; nothing otherwise or with --quiet.
            let bar = progress_bar(quiet, 1000, "fit [{bar:40}] {msg} ({elapsed})");
            let mut progress = |p: &oham::optim::RefineProgress| {
                let frac = ((p.t - p.t0) / (p.t1 - p.t0)).clamp(0.0, 1.0);
                bar.set_position((1000.0 * frac) as u64);
                bar.set_message(format!(
                    "t = {:.3} of {}, {} pieces, {} fits",
                    p.t, p.t1, p.pieces, p.fits
                ));
                ControlFlow::Continue(())
            };
            let rep = run::fit(&cfg, &mut progress);
            bar.finish_and_clear();
            let rep = rep?;
            let text = serde_json::to_string_pretty(&rep).unwrap_or_default() + "\n";
            match &out {
                Some(path) => {
                    write(path, &text)?;
                    let periodic = rep.period.as_ref().map_or(String::new(), |p| {
                        format!(
                            " (one period, T = {:.12} ({}), repeated)",
                            p.period, p.source
                        )
                    });
                    let screened = rep.settings.screen.map_or(String::new(), |s| {
                        let pruned: usize = rep.segments.iter().filter_map(|p| p.pruned).sum();
                        format!(
                            ", {pruned} starts pruned (below the {} best after {} steps)",
                            s.keep, s.iterations
                        )
                    });
                    println!(
                        "fit: {} pieces{periodic} on [0, {}], max |x - x_ref| = {:.3e} (estimated without the reference: {:.3e}), {} fits{screened}; wrote {}",
                        rep.segments.len(),
                        rep.t_reached,
                        rep.max_abs_error,
                        rep.estimated_max_abs_error,
                        rep.fits,
                        path.display()
                    );
                }
                None => print!("{text}"),
            }
            if let Some(path) = &plot {
                oham::plot::fit(path, &rep, &title(&cfg))?;
            }
            match rep.error {
                Some(reason) => Err(Failure::FitStopped {
                    t_reached: rep.t_reached,
                    reason,
                }),
                None => Ok(()),
            }
        }
    }
}

/// `oham identify`'s flags.
#[derive(clap::Args)]
struct IdentifyArgs {
    /// The identification config (TOML, see docs/identify.md).
    config: PathBuf,
    /// Laws: a name (`bingham+memory`, …) or `all`; replaces the config's list.
    #[arg(long)]
    law: Option<String>,
    /// The JSON report (the Markdown beside it, `.md`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Directory for the SVG figures.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Write an `oham simulate`/`fit` config: a mass on a spring with the identified damper
    /// (a rig config; needs --mass and --stiffness), or the identified case of eq. (29)
    /// (a [free_decay] config).
    #[arg(long)]
    emit_config: Option<PathBuf>,
    /// --emit-config: mass m [kg].
    #[arg(long)]
    mass: Option<f64>,
    /// --emit-config: spring stiffness k [N/m].
    #[arg(long)]
    stiffness: Option<f64>,
    /// --emit-config: cubic coefficient α of eq. (10) [1/m²].
    #[arg(long, default_value_t = 0.0)]
    cubic: f64,
    /// --emit-config: initial displacement [m].
    #[arg(long, default_value_t = 0.0)]
    x0: f64,
    /// --emit-config: initial velocity [m/s].
    #[arg(long, default_value_t = 0.0)]
    v0: f64,
    /// --emit-config: dimensionless end time [default: 10; a free decay: the record's length].
    #[arg(long)]
    t_end: Option<f64>,
    /// --emit-config: coil current [A] (nearest file; eq. (4) where fitted).
    #[arg(long)]
    current: Option<f64>,
    /// --emit-config: the law's label (default: the best simulable law by BIC).
    #[arg(long)]
    emit_law: Option<String>,
    /// No progress bar on standard error.
    #[arg(long)]
    quiet: bool,
}

/// A progress bar of `len` steps drawn with `template` on standard error when it is a
/// terminal and not `quiet`; a hidden one otherwise.
fn progress_bar(quiet: bool, len: u64, template: &str) -> indicatif::ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar
}

fn identify(a: IdentifyArgs) -> ExitCode {
    use oham::identify::{IdentifyError, emit::EmitOptions, run};
    let go = || -> Result<(), IdentifyError> {
        let emit = a.emit_config.as_ref().map(|_| run::EmitRequest {
            options: EmitOptions {
                mass: a.mass,
                stiffness: a.stiffness,
                alpha: a.cubic,
                x0: a.x0,
                v0: a.v0,
                t_end: a.t_end,
            },
            current: a.current,
            law: a.emit_law.clone(),
        });
        // A progress bar over the (file, law) fits on a terminal; nothing otherwise or with
        // --quiet.
        let bar = progress_bar(
            a.quiet,
            0,
            "identify [{bar:40}] {pos}/{len} fits ({elapsed})",
        );
        let ticker = bar.clone();
        let opts = run::IdentifyOptions {
            laws: a
                .law
                .as_deref()
                .map(oham::identify::config::parse_law_option)
                .transpose()?,
            plot: a.plot.is_some(),
            emit,
            // (Fits finish in any order on the worker threads: count them.)
            progress: run::Progress::new(move |_, total| {
                ticker.set_length(total as u64);
                ticker.inc(1);
            }),
            ..Default::default()
        };
        let out = run::identify(&a.config, &opts);
        bar.finish_and_clear();
        let out = out?;
        let write = |p: &Path, text: &str| {
            std::fs::write(p, text).map_err(|source| IdentifyError::Io {
                path: p.into(),
                source,
            })
        };
        if let Some(p) = &a.out {
            if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(|source| IdentifyError::Io {
                    path: dir.into(),
                    source,
                })?;
            }
            let json = serde_json::to_string_pretty(&out.report)
                .map_err(|source| IdentifyError::Json { source })?;
            write(p, &json)?;
            write(&p.with_extension("md"), &out.markdown)?;
        } else {
            println!("{}", out.markdown);
        }
        if let Some(dir) = &a.plot {
            std::fs::create_dir_all(dir).map_err(|source| IdentifyError::Io {
                path: dir.clone(),
                source,
            })?;
            for (name, svg) in &out.figures {
                write(&dir.join(name), svg)?;
            }
        }
        if let (Some(p), Some(text)) = (&a.emit_config, &out.emitted) {
            write(p, text)?;
        }
        for f in &out.report.files {
            println!("{}: best by BIC {}", f.file, f.best);
        }
        Ok(())
    };
    match go() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("oham identify: {e}");
            ExitCode::from(if e.is_input() { 2 } else { 1 })
        }
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion)
                || e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            {
                // Help and version are output, not errors.
                let _ = e.print();
                return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
            }
            // One line: clap's message up to its usage block, joined, without "error: ".
            let text = e.to_string();
            let message: Vec<&str> = text
                .lines()
                .take_while(|l| !l.starts_with("Usage:"))
                .map(str::trim)
                .filter(|l| {
                    !l.is_empty()
                        && !l.starts_with("tip:")
                        && !l.starts_with("For more information")
                })
                .collect();
            let message = message.join(" ");
            let message = message.strip_prefix("error: ").unwrap_or(&message);
            eprintln!("oham: {message} (try `oham --help`)");
            return ExitCode::from(2);
        }
    };
    if let Command::Identify(args) = cli.command {
        return identify(args);
    }
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("oham: {e}");
            ExitCode::from(if e.is_input() { 2 } else { 1 })
        }
    }
}

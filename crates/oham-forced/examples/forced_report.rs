//! Writes the forced-vibration report: `docs/performance/forced.md` (timings of the response
//! curves by the reference and shooting, measured in this run) and the figures under
//! `docs/forced/` (response curves with stable and unstable parts, force–displacement loops).
//!
//! `cargo run --release -p oham-forced --example forced_report -- [OUT_DIR]` (default: `docs`).
#![allow(clippy::print_stdout, reason = "an example reports what it wrote")]

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::time::Instant;

use oham_forced::{
    ContinuationSettings, ForcedSystem, ResponseCurve, ShootSettings, continue_response, settle,
    shoot,
};
use oham_model::{DamperLaw, Params, State};

struct Series {
    points: Vec<(f64, f64)>,
    color: &'static str,
    dashed: bool,
    label: String,
}

/// A minimal SVG line plot (no dependencies).
fn svg(title: &str, xl: &str, yl: &str, series: &[Series]) -> String {
    let (w, h, m) = (640.0, 420.0, 60.0);
    let all = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let pad = 0.05 * (y1 - y0).max(1e-12);
    let (y0, y1) = (y0 - pad, y1 + pad);
    let sx = |x: f64| m + (x - x0) / (x1 - x0) * (w - 1.5 * m);
    let sy = |y: f64| h - m - (y - y0) / (y1 - y0) * (h - 1.8 * m);
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{}\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">{title}</text>\n",
        w / 2.0
    );
    let _ = writeln!(
        out,
        "<rect x=\"{m}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>",
        0.8 * m,
        w - 1.5 * m,
        h - 1.8 * m
    );
    for k in 0..=4 {
        let xv = x0 + (x1 - x0) * k as f64 / 4.0;
        let yv = y0 + (y1 - y0) * k as f64 / 4.0;
        let _ = writeln!(
            out,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{xv:.3}</text>",
            sx(xv),
            h - m + 16.0
        );
        let _ = writeln!(
            out,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{yv:.3}</text>",
            m - 4.0,
            sy(yv) + 4.0
        );
    }
    let _ = writeln!(
        out,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{xl}</text>",
        w / 2.0,
        h - 12.0
    );
    let _ = writeln!(
        out,
        "<text x=\"14\" y=\"{}\" transform=\"rotate(-90 14 {})\" text-anchor=\"middle\">{yl}</text>",
        h / 2.0,
        h / 2.0
    );
    for (i, s) in series.iter().enumerate() {
        if s.points.is_empty() {
            continue;
        }
        let pts: Vec<String> = s
            .points
            .iter()
            .map(|&(x, y)| format!("{:.2},{:.2}", sx(x), sy(y)))
            .collect();
        let dash = if s.dashed {
            " stroke-dasharray=\"6 4\""
        } else {
            ""
        };
        let _ = writeln!(
            out,
            "<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"1.8\"{dash} points=\"{}\"/>",
            s.color,
            pts.join(" ")
        );
        let ly = 0.8 * m + 16.0 + 16.0 * i as f64;
        let _ = writeln!(
            out,
            "<text x=\"{}\" y=\"{ly}\" fill=\"{}\">{}</text>",
            w - 0.7 * m - 150.0,
            s.color,
            s.label
        );
    }
    out.push_str("</svg>\n");
    out
}

/// The curve split into runs of equal stability (stable solid, unstable dashed).
fn curve_series(sys: &ForcedSystem, curve: &ResponseCurve) -> Vec<Series> {
    let mut out: Vec<Series> = Vec::new();
    let mut prev: Option<(bool, (f64, f64))> = None;
    for p in &curve.points {
        let a = sys
            .measures(p.omega, p.state)
            .map_or(f64::NAN, |m| m.amplitude);
        let xy = (p.omega, a);
        if prev.is_none_or(|(s, _)| s != p.stable) {
            let mut pts = Vec::new();
            if let Some((_, last)) = prev {
                pts.push(last);
            }
            out.push(Series {
                points: pts,
                color: if p.stable { "#1f77b4" } else { "#d62728" },
                dashed: !p.stable,
                label: String::new(),
            });
        }
        if let Some(s) = out.last_mut() {
            s.points.push(xy);
        }
        prev = Some((p.stable, xy));
    }
    if let Some(s) = out.iter_mut().find(|s| !s.dashed) {
        s.label = "stable".into();
    }
    if let Some(s) = out.iter_mut().find(|s| s.dashed) {
        s.label = "unstable".into();
    }
    out
}

struct Run {
    name: &'static str,
    law: String,
    from: f64,
    to: f64,
    n: usize,
    points: usize,
    turning: usize,
    unstable: usize,
    seconds: f64,
    max_residual: f64,
    sweep_seconds: f64,
    sweep_failed: usize,
}

fn run(
    name: &'static str,
    params: Params,
    amp: f64,
    from: f64,
    to: f64,
    n: usize,
    out: &str,
) -> Run {
    let sys = ForcedSystem::new(params, amp, 0.0, 1e-10).expect("valid system");
    let mut set = ContinuationSettings::new(from, to, n).expect("valid settings");
    set.shoot.tol = 1e-9;
    let t = Instant::now();
    let start = settle(&sys, from, State::default(), 400, 1e-8).expect("settles");
    let curve = continue_response(&sys, &set, start.state, &mut |_, _| {}).expect("curve");
    let seconds = t.elapsed().as_secs_f64();
    // The same number of frequencies by shooting alone, warm-started (a sweep up).
    let t = Instant::now();
    let mut s = start.state;
    let mut failed = 0;
    for k in 0..n {
        let w = from + (to - from) * k as f64 / (n - 1) as f64;
        match shoot(
            &sys,
            w,
            s,
            &ShootSettings {
                tol: 1e-9,
                ..ShootSettings::default()
            },
        ) {
            Ok(sh) => s = sh.state,
            Err(_) => failed += 1,
        }
    }
    let sweep_seconds = t.elapsed().as_secs_f64();
    let svg_text = svg(
        &format!("{name}: amplitude against Ω (F = {amp})"),
        "Ω",
        "amplitude",
        &curve_series(&sys, &curve),
    );
    std::fs::write(format!("{out}/forced/response_{name}.svg"), svg_text).expect("write svg");
    Run {
        name,
        law: format!(
            "c = {}, μ = {}, α = {}, β = {}, F = {amp}",
            params.c(),
            params.mu(),
            params.alpha(),
            params.beta()
        ),
        from,
        to,
        n,
        points: curve.points.len(),
        turning: curve.points.iter().filter(|p| p.turning_point).count(),
        unstable: curve.points.iter().filter(|p| !p.stable).count(),
        seconds,
        max_residual: curve.points.iter().map(|p| p.residual).fold(0.0, f64::max),
        sweep_seconds,
        sweep_failed: failed,
    }
}

/// Force–displacement loops of the stick–slip case at three frequencies.
fn loops(out: &str) {
    let params = Params::new(0.1, 2.0, 0.0, 0.3, 0.0).expect("params");
    let sys = ForcedSystem::new(params, 0.4, 0.0, 1e-10).expect("system");
    let colors = ["#1f77b4", "#2ca02c", "#d62728"];
    let mut series = Vec::new();
    for (i, w) in [0.5, 0.8, 1.4].into_iter().enumerate() {
        let tr = settle(&sys, w, State::default(), 400, 1e-9).expect("settles");
        let sh = shoot(&sys, w, tr.state, &ShootSettings::default()).expect("shoots");
        let sol = sys.solve_periods(w, sh.state, 1).expect("period");
        let period = 2.0 * PI / w;
        let f = sys.forcing(w).expect("forcing");
        let pts = (0..=600)
            .map(|k| {
                let t = period * k as f64 / 600.0;
                let s = sol.state_at(t).expect("in range");
                let mode = sol.mode_at(t).expect("in range");
                let force = if s.v == 0.0 && mode == oham_model::Mode::Stick {
                    f.eval(t) - params.restoring(s.x)
                } else {
                    2.0 * params.c() * s.y + params.dissipative_force(s.v, mode.sign())
                };
                (s.x, force)
            })
            .collect();
        series.push(Series {
            points: pts,
            color: colors[i],
            dashed: false,
            label: format!("Ω = {w}"),
        });
    }
    let text = svg(
        "stick–slip case: damper force against displacement",
        "x",
        "damper force",
        &series,
    );
    std::fs::write(format!("{out}/forced/loops_stick_slip.svg"), text).expect("write svg");
}

fn main() {
    let out = std::env::args().nth(1).unwrap_or_else(|| "docs".into());
    std::fs::create_dir_all(format!("{out}/forced")).expect("mkdir");
    std::fs::create_dir_all(format!("{out}/performance")).expect("mkdir");
    let fold = Params::new(0.1, 5.0, 1.0, 0.0, 0.0).expect("params");
    let stick = Params::new(0.1, 2.0, 0.0, 0.3, 0.0).expect("params");
    let runs = [
        run("stiff_cubic", fold, 1.0, 0.6, 3.6, 200, &out),
        run("stick_slip", stick, 0.4, 0.4, 1.6, 200, &out),
    ];
    loops(&out);
    let mut md = String::from(
        "# Forced vibration: response-curve timings\n\n\
         Generated by `cargo run --release -p oham-forced --example forced_report` (this page is \
         overwritten on every run; the numbers are this machine's, measured in that run).\n\n\
         Each curve: the steady state at the first frequency after the transient (period-to-period \
         test 1e-8), then pseudo-arclength continuation with `N = 200` (the density: nominal step \
         `|to − from| / N` in `(Ω, x, v, y)`), reference DOP853 at rtol = atol = 1e-10, shooting \
         tolerance `‖P(s) − s‖∞ ≤ 1e-9`, central-difference Jacobians (8 period solves per Newton \
         iteration). Beside it, 200 frequencies by shooting alone, warm-started from the previous \
         frequency (a sweep up: it cannot pass a fold, it jumps).\n\n\
         | case | law | Ω range | N | points | turning points | unstable points | max residual | continuation (s) | 200-frequency shooting sweep (s) | sweep failures |\n\
         |:--|:--|:--|--:|--:|--:|--:|--:|--:|--:|--:|\n",
    );
    for r in &runs {
        let _ = writeln!(
            md,
            "| {} | {} | [{}, {}] | {} | {} | {} | {} | {:.1e} | {:.2} | {:.2} | {} |",
            r.name,
            r.law,
            r.from,
            r.to,
            r.n,
            r.points,
            r.turning,
            r.unstable,
            r.max_residual,
            r.seconds,
            r.sweep_seconds,
            r.sweep_failed
        );
    }
    md.push_str(
        "\nFigures: `docs/forced/response_stiff_cubic.svg`, `docs/forced/response_stick_slip.svg` \
         (stable solid, unstable dashed), `docs/forced/loops_stick_slip.svg`.\n\n\
         OHAM's per-frequency cost is not measured: OHAM under forcing is not implemented yet \
         (docs/forced.md, \"What is not handled\").\n",
    );
    std::fs::write(format!("{out}/performance/forced.md"), &md).expect("write md");
    println!("{md}");
}

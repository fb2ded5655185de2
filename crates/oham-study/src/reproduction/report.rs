//! Human-readable output: the stdout tables, `report.md` and `fig5.csv`, all rendered from
//! the one [`Fig5`] value (so they can never disagree with `fig5.json`).

use super::output::Fig5;
use std::fmt::Write as _;

/// The aim for the whole reproduction after the build, in seconds.
const TIME_AIM_S: f64 = 0.5;

/// A table rendered either aligned (stdout) or as Markdown.
struct Table {
    head: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    fn new(head: &[&str]) -> Self {
        Self {
            head: head.iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
        }
    }
    fn row(&mut self, r: Vec<String>) {
        self.rows.push(r);
    }
    fn widths(&self) -> Vec<usize> {
        let mut w: Vec<usize> = self.head.iter().map(|h| h.chars().count()).collect();
        for r in &self.rows {
            for (i, c) in r.iter().enumerate() {
                w[i] = w[i].max(c.chars().count());
            }
        }
        w
    }
    fn aligned(&self, indent: &str) -> String {
        let w = self.widths();
        let line = |cells: &[String]| {
            let mut s = indent.to_string();
            for (i, c) in cells.iter().enumerate() {
                let pad = w[i] - c.chars().count();
                if i == 0 {
                    s += c;
                    s += &" ".repeat(pad);
                } else {
                    s += "  ";
                    s += &" ".repeat(pad);
                    s += c;
                }
            }
            s.trim_end().to_string() + "\n"
        };
        let mut s = line(&self.head);
        for r in &self.rows {
            s += &line(r);
        }
        s
    }
    fn markdown(&self) -> String {
        let esc = |c: &String| c.replace('|', "\\|");
        let mut s = format!(
            "| {} |\n",
            self.head.iter().map(esc).collect::<Vec<_>>().join(" | ")
        );
        s += &format!(
            "|{}\n",
            self.head
                .iter()
                .enumerate()
                .map(|(i, _)| if i == 0 { ":--|" } else { "--:|" })
                .collect::<String>()
        );
        for r in &self.rows {
            s += &format!(
                "| {} |\n",
                r.iter().map(&esc).collect::<Vec<_>>().join(" | ")
            );
        }
        s
    }
}

fn e(v: f64) -> String {
    format!("{v:.2e}")
}
/// A time compactly: `0`, `3.5`, `7.70e-4`.
fn time(v: f64) -> String {
    if v == 0.0 {
        "0".to_string()
    } else if v.abs() >= 0.01 {
        format!("{v:.4}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        e(v)
    }
}
fn f(v: f64) -> String {
    format!("{v:.6}")
}
fn iv(i: [f64; 2]) -> String {
    format!("[{}, {}]", i[0], i[1])
}

fn reference_lines(d: &Fig5) -> String {
    let r = &d.reference;
    let mut s = format!(
        "reference: {} rtol = atol = {:e}; {} accepted / {} rejected steps, {} rhs evaluations\n",
        r.method.split(' ').next().unwrap_or(""),
        r.rtol,
        r.stats.get("accepted").copied().unwrap_or(0),
        r.stats.get("rejected").copied().unwrap_or(0),
        r.stats.get("rhs_evals").copied().unwrap_or(0),
    );
    let ev: Vec<String> = r
        .events
        .iter()
        .map(|e| format!("{} {:.6}", e.kind, e.t))
        .collect();
    s += &format!("  events ({}): {}\n", r.events.len(), ev.join(", "));
    s += &format!(
        "  RK4 h = {:e} beside it: max |x_RK4 − x_ref| = {} (plain, as the paper), {} (switch-aware) on {} points\n",
        d.rk4.h,
        e(d.rk4.max_abs_diff_vs_reference),
        e(d.rk4.switch_aware_max_abs_diff_vs_reference),
        d.fine_grid.n
    );
    s
}

fn published_table(d: &Fig5) -> Table {
    let mut t = Table::new(&["eq.", "interval", "max |err|", "RMS err", "J (printed)"]);
    for s in &d.published.steps {
        t.row(vec![
            format!("({})", s.equation),
            iv(s.interval),
            e(s.max_abs_error),
            e(s.rms_error),
            e(s.j),
        ]);
    }
    t
}

fn published_lines(d: &Fig5) -> String {
    let p = &d.published;
    let mut s = format!(
        "  x̄(0) = {}, x̄'(0) = {}  (30) asks x(0) = {}, x'(0) = {}\n",
        p.x_at_0,
        e(p.x_dot_at_0),
        d.parameters.a,
        d.parameters.v0
    );
    for j in &p.jumps {
        s += &format!(
            "  jump at t = {}: x̄ {} → {} (Δ = {}), x̄' {} → {} (Δ = {}); reference x = {}, x' = {}\n",
            j.t,
            f(j.x_left),
            f(j.x_right),
            e(j.x_right - j.x_left),
            f(j.dx_left),
            f(j.dx_right),
            e(j.dx_right - j.dx_left),
            f(j.x_reference),
            f(j.dx_reference)
        );
    }
    s
}

fn evidence_lines(d: &Fig5) -> String {
    let ev = &d.errata_evidence;
    let sc = &ev.scaling_28;
    let mut s = format!(
        "  (28): reference mapped to dimensional time (m = {}, k = {}) and put into (10): max |residual|/k = {} with t = t̄√(k/m), {} with the printed t = t̄√(m/k)\n",
        sc.m,
        sc.k,
        e(sc.residual_corrected),
        e(sc.residual_printed)
    );
    if let Some(q) = &ev.eq41_vs_eq40 {
        s += &format!(
            "  (41) vs (40) with the paper's C1..C7, λ, ω: max |diff| = {} with v0 dropped, {} with v0 = {}; (40) with v0 restored: J = {}, max |err| = {}\n",
            e(q.max_diff_vs_eq40_without_v0),
            e(q.max_diff_vs_eq40_with_v0),
            d.parameters.v0,
            e(q.j_with_v0),
            e(q.max_abs_error_with_v0)
        );
    }
    for l in &ev.local_time_reading {
        s += &format!(
            "  ({}) read in local time t − t_k instead: max |err| = {}, jump in x̄ at its start = {}\n",
            l.equation,
            e(l.max_abs_error),
            e(l.jump_x)
        );
    }
    s
}

fn fits_table(d: &Fig5) -> Table {
    let mut t = Table::new(&[
        "fit",
        "segments",
        "J total",
        "J of segment 1, on",
        "max |err|",
        "RMS err",
        "solved",
    ]);
    for g in &d.fits {
        let solved = g.segments.iter().filter(|s| s.solved).count();
        t.row(vec![
            g.name.clone(),
            g.segments.len().to_string(),
            e(g.segments.iter().map(|s| s.j_exact_sgn).sum()),
            g.segments
                .first()
                .map(|s| {
                    format!(
                        "{} [{}, {}]",
                        e(s.j_exact_sgn),
                        time(s.interval[0]),
                        time(s.interval[1])
                    )
                })
                .unwrap_or_default(),
            e(g.max_abs_error),
            e(g.rms_error),
            format!("{solved} of {}", g.segments.len()),
        ]);
    }
    t
}

fn step1_table(d: &Fig5) -> Table {
    let names: Vec<String> = d
        .step1_comparison
        .first()
        .map(|r| r.ours.keys().cloned().collect())
        .unwrap_or_default();
    let mut head = vec!["step 1".to_string(), "paper".to_string()];
    head.extend(names.iter().cloned());
    let mut t = Table {
        head,
        rows: Vec::new(),
    };
    for r in &d.step1_comparison {
        let fmt = |v: f64| {
            if r.name == "J" {
                e(v)
            } else {
                format!("{v:.10}")
            }
        };
        let mut row = vec![
            r.name.clone(),
            r.paper.map(fmt).unwrap_or_else(|| "—".into()),
        ];
        row.extend(
            names
                .iter()
                .map(|n| r.ours.get(n).map(|&v| fmt(v)).unwrap_or_else(|| "—".into())),
        );
        t.row(row);
    }
    t
}

fn fig5_table(d: &Fig5) -> Table {
    let mut head = vec![
        "t".to_string(),
        "x_ref".into(),
        "x_RK4".into(),
        "published".into(),
        "|err|".into(),
    ];
    for g in &d.fits {
        head.push(g.name.clone());
        head.push("|err|".into());
    }
    let mut t = Table {
        head,
        rows: Vec::new(),
    };
    for (i, &ti) in d.grid.iter().enumerate() {
        let r = d.reference.x[i];
        let mut row = vec![
            format!("{ti:.2}"),
            f(r),
            f(d.rk4.x[i]),
            f(d.published.x[i]),
            e((d.published.x[i] - r).abs()),
        ];
        for g in &d.fits {
            row.push(f(g.x[i]));
            row.push(e((g.x[i] - r).abs()));
        }
        t.row(row);
    }
    t
}

fn fit_segments_md(d: &Fig5) -> String {
    let mut s = String::new();
    for g in &d.fits {
        let _ = writeln!(s, "\n#### {} — {}\n", g.name, g.description);
        let names: Vec<String> = g
            .segments
            .first()
            .map(|x| x.params.keys().cloned().collect())
            .unwrap_or_default();
        let mut head = vec![
            "interval".to_string(),
            "J".into(),
            "criterion ‖r‖²".into(),
            "solved".into(),
            "max |err|".into(),
        ];
        head.extend(names.iter().cloned());
        let mut t = Table {
            head,
            rows: Vec::new(),
        };
        for seg in &g.segments {
            let mut row = vec![
                iv(seg.interval),
                e(seg.j),
                e(seg.criterion_cost),
                if seg.solved { "yes" } else { "no" }.to_string(),
                e(seg.max_abs_error),
            ];
            row.extend(names.iter().map(|n| {
                seg.params
                    .get(n)
                    .map(|v| format!("{v:.6}"))
                    .unwrap_or_else(|| "—".into())
            }));
            t.row(row);
        }
        s += &t.markdown();
    }
    s
}

/// What `cargo xtask reproduce` prints (timings included).
pub fn stdout_text(d: &Fig5) -> String {
    let p = &d.parameters;
    let mut s = format!(
        "reproduce: paper §4 case c = {}, μ = {}, α = {}, β = {}, f0 = {}, A = {}, v0 = {} on [{}, {}]\n",
        p.c, p.mu, p.alpha, p.beta, p.f0, p.a, p.v0, d.fine_grid.t0, d.fine_grid.t1
    );
    s += &reference_lines(d);
    s += &format!(
        "published (41)–(43) as printed (errors on {} points; {}):\n",
        d.fine_grid.n, d.published.functional
    );
    s += &published_table(d).aligned("  ");
    s += &published_lines(d);
    s += &evidence_lines(d);
    if d.fits.is_empty() {
        s += "fits: none (oham-optim not available in this build)\n";
    } else {
        s += "our OHAM fits (J = ∫R² of eq. (29) with the exact sgn, errors on the fine grid):\n";
        s += &fits_table(d).aligned("  ");
        s += "step 1 [0, 3.5] parameters, ours beside the paper's:\n";
        s += &step1_table(d).aligned("  ");
    }
    s += "Fig. 5 table:\n";
    s += &fig5_table(d).aligned("  ");
    let tm: Vec<String> = d
        .timing_s
        .iter()
        .map(|(k, v)| format!("{k} {v:.3} s"))
        .collect();
    s += &format!("timing: {}\n", tm.join(", "));
    if let Some(total) = d.timing_s.get("total").filter(|&&t| t > TIME_AIM_S) {
        let slowest = d
            .timing_s
            .iter()
            .filter(|(k, _)| k.starts_with("fit:"))
            .max_by(|a, b| a.1.total_cmp(b.1));
        if let (Some(fits), Some((name, secs))) = (d.timing_s.get("fits"), slowest) {
            s += &format!(
                "  over the {TIME_AIM_S} s aim ({total:.2} s): the fits take {fits:.2} s, most of it `{}` ({secs:.2} s)\n",
                name.trim_start_matches("fit:")
            );
        }
    }
    s
}

/// `report.md` (no timings: it must be identical run to run).
pub fn markdown(d: &Fig5) -> String {
    let p = &d.parameters;
    let mut s = String::from("# Reproduction of the paper's §4 and Fig. 5\n\n");
    s += "Generated by `cargo xtask reproduce`; every number below was computed by that run \
          (the only input is the paper's printed coefficients, `data/published.json`).\n\n";
    let _ = writeln!(
        s,
        "Case: c = {}, μ = {}, α = {}, β = {}, f0 = {}, A = {}, v0 = {}, t ∈ [{}, {}]. \
         Errors are measured against the reference on {} equally spaced points.\n",
        p.c, p.mu, p.alpha, p.beta, p.f0, p.a, p.v0, d.fine_grid.t0, d.fine_grid.t1, d.fine_grid.n
    );
    s += "## Reference\n\n";
    for l in reference_lines(d).lines() {
        let _ = writeln!(s, "- {}", l.trim());
    }
    s += "\n## The printed formulas (41)–(43)\n\n";
    let _ = writeln!(
        s,
        "Evaluated as printed, absolute time on every step. {}.\n",
        d.published.functional
    );
    s += &published_table(d).markdown();
    s += "\n";
    for l in published_lines(d).lines().chain(evidence_lines(d).lines()) {
        let _ = writeln!(s, "- {}", l.trim());
    }
    s += "\n## Our fits\n\n";
    if d.fits.is_empty() {
        s += "None: `oham-optim` was not available in this build.\n";
    } else {
        s += &fits_table(d).markdown();
        s += "\n### Step 1, ours beside the paper's\n\n";
        s += &step1_table(d).markdown();
        s += "\n### Per segment\n";
        s += &fit_segments_md(d);
    }
    s += "\n## Fig. 5 table\n\n";
    s += &fig5_table(d).markdown();
    s += "\n## Findings\n\n";
    s += &findings(d);
    s
}

/// Short findings, each sentence built from the run's numbers.
fn findings(d: &Fig5) -> String {
    let p = &d.published;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "- The printed (41) starts at x̄(0) = {} and x̄'(0) = {}, not v0 = {}: the v0 term of (40) is missing from (41).",
        p.x_at_0,
        e(p.x_dot_at_0),
        d.parameters.v0
    );
    for j in &p.jumps {
        let _ = writeln!(
            s,
            "- At t = {} the printed formulas jump by Δx̄ = {} and Δx̄' = {} (read in absolute time, as printed).",
            j.t,
            e(j.x_right - j.x_left),
            e(j.dx_right - j.dx_left)
        );
    }
    let _ = writeln!(
        s,
        "- Max |x̄ − x_ref| of the printed formulas over [{}, {}]: {}.",
        d.fine_grid.t0,
        d.fine_grid.t1,
        e(p.max_abs_error)
    );
    if let (Some(step1), Some(best)) = (
        p.steps.first(),
        d.fits
            .iter()
            .filter(|f| f.name.starts_with("paper-segments"))
            .filter_map(|f| f.segments.first().map(|g| (f.name.as_str(), g.j_exact_sgn)))
            .min_by(|a, b| a.1.total_cmp(&b.1)),
    ) {
        let _ = writeln!(
            s,
            "- On [0, 3.5] the printed (41) has J = {}; our paper-mode fit ({}) reaches J = {} with the same ansatz (40).",
            e(step1.j),
            best.0,
            e(best.1)
        );
    }
    for g in &d.fits {
        let solved = g.segments.iter().filter(|s| s.solved).count();
        let verdict = if solved == g.segments.len() {
            "every segment's criterion solved".to_string()
        } else {
            let worst = g
                .segments
                .iter()
                .filter(|s| !s.solved)
                .map(|s| s.criterion_cost)
                .fold(0.0, f64::max);
            if g.criterion == "least-squares" {
                format!(
                    "{} of {} segments' local fits stopped before their solver's convergence test held (iteration cap or stall; J is still the lowest the multistart found, but not a certified stationary point)",
                    g.segments.len() - solved,
                    g.segments.len()
                )
            } else {
                format!(
                    "**{} of {} segments unsolved** (largest criterion residual ‖r‖² = {}: what is shown is a local minimiser of the residual, not a solution of the criterion)",
                    g.segments.len() - solved,
                    g.segments.len(),
                    e(worst)
                )
            }
        };
        let _ = writeln!(
            s,
            "- {}: max error {} over the whole interval, J total {}; {verdict}.",
            g.name,
            e(g.max_abs_error),
            e(g.j_total)
        );
    }
    s
}

/// `fig5.csv` on the fine grid: t, reference x, RK4 x, published x̄, each fit's x̄.
pub fn csv(
    d: &Fig5,
    fine: &[f64],
    reference: &[f64],
    published: &[f64],
    fits: &[Vec<f64>],
) -> String {
    let mut s = String::from("t,x_reference,x_published");
    for g in &d.fits {
        s += &format!(",x_{}", g.name);
    }
    s += "\n";
    for i in 0..fine.len() {
        let _ = write!(s, "{},{:e},{:e}", fine[i], reference[i], published[i]);
        for x in fits {
            let _ = write!(s, ",{:e}", x[i]);
        }
        s += "\n";
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_align_and_escape() {
        let mut t = Table::new(&["name", "max |err|"]);
        t.row(vec!["a".into(), "1.00e-1".into()]);
        t.row(vec!["longer".into(), "2".into()]);
        let a = t.aligned("");
        let lines: Vec<&str> = a.lines().collect();
        assert_eq!(lines.len(), 3);
        // Right-aligned numbers end in the same column.
        assert_eq!(lines[1].chars().count(), lines[2].chars().count());
        let m = t.markdown();
        assert!(
            m.starts_with("| name | max \\|err\\| |\n|:--|--:|\n"),
            "{m}"
        );
    }

    #[test]
    fn number_formats() {
        assert_eq!(e(0.000123), "1.23e-4");
        assert_eq!(f(-1.5), "-1.500000");
        assert_eq!(iv([3.5, 7.0]), "[3.5, 7]");
    }
}

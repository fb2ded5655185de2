//! Closed forms out: a term sum printed in the expanded layout of eq. (41).
//!
//! ```text
//! x̄(t) = [(p2 t² + p0) cos ωt + (q2 t² + q1 t + q0) sin ωt] e^{−λt}
//!       + [(r2 t² + r1 t) cos 3ωt + (s2 t² + s1 t) sin 3ωt + k] e^{−3λt} + m cos ωt      (41)
//! ```
//!
//! Terms are grouped by exponential rate (decaying groups by increasing decay rate, then growing
//! ones, the undamped group last); inside a group by harmonic (`cos` then `sin` polynomial, in
//! descending powers of `t`), the pure exponential last. Every number is printed with a fixed
//! number of decimals (default 10, as in the paper). Frequencies that are integer multiples of the
//! given base `ω` (to a relative `1e-12`) are written `ω`, `3ω`, …; others numerically.

use crate::complex::C64;
use crate::terms::TermSum;
use std::fmt::Write;

/// The output language.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Plain ASCII: `[(...)*cos(w*t) + ...]*exp(-0.42*t)`, then a line `w = …`.
    Text,
    /// LaTeX: `\left[ (\dots) \cos \omega t + \dots \right] e^{-0.42 t}`.
    Latex,
    /// A Python/NumPy function `def x(t): return …` (vectorised over `t`).
    Numpy,
    /// Wolfram Language: `(…)*Cos[w*t]*Exp[-0.42*t]`, parentheses for grouping.
    Mathematica,
}

/// One polynomial `Σ a_n t^n` multiplying `cos`/`sin` of one frequency (or nothing).
struct Poly {
    /// `(power, coefficient)`, descending powers.
    coefs: Vec<(u32, f64)>,
}

struct Group {
    rate: f64,
    /// `(frequency, cos poly, sin poly)`; frequency 0 is the pure exponential.
    items: Vec<(f64, Poly, Poly)>,
}

fn collect(sum: &TermSum) -> Vec<Group> {
    let sum = sum.canonical();
    let mut groups: Vec<Group> = Vec::new();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-13 * a.abs().max(b.abs()).max(1.0);
    for t in sum.terms() {
        let (rate, freq) = (t.exponent.re, t.exponent.im);
        let gi = match groups.iter().position(|g| close(g.rate, rate)) {
            Some(i) => i,
            None => {
                groups.push(Group {
                    rate,
                    items: Vec::new(),
                });
                groups.len() - 1
            }
        };
        let g = &mut groups[gi];
        let ii = match g.items.iter().position(|it| close(it.0, freq)) {
            Some(i) => i,
            None => {
                g.items
                    .push((freq, Poly { coefs: Vec::new() }, Poly { coefs: Vec::new() }));
                g.items.len() - 1
            }
        };
        let it = &mut g.items[ii];
        let c: C64 = t.coef;
        if c.re != 0.0 {
            it.1.coefs.push((t.power, c.re));
        }
        if freq != 0.0 && c.im != 0.0 {
            it.2.coefs.push((t.power, -c.im));
        }
    }
    for g in &mut groups {
        for it in &mut g.items {
            it.1.coefs.sort_by_key(|c| std::cmp::Reverse(c.0));
            it.2.coefs.sort_by_key(|c| std::cmp::Reverse(c.0));
        }
        g.items
            .retain(|it| !(it.1.coefs.is_empty() && it.2.coefs.is_empty()));
        // harmonics ascending, the pure exponential (frequency 0) last
        g.items
            .sort_by(|a, b| (a.0 == 0.0).cmp(&(b.0 == 0.0)).then(a.0.total_cmp(&b.0)));
    }
    groups.retain(|g| !g.items.is_empty());
    // decaying groups by increasing decay rate, then growing ones, the undamped group last
    groups.sort_by(|a, b| {
        let key = |r: f64| {
            if r == 0.0 {
                2
            } else if r < 0.0 {
                0
            } else {
                1
            }
        };
        key(a.rate)
            .cmp(&key(b.rate))
            .then(a.rate.abs().total_cmp(&b.rate.abs()))
    });
    groups
}

struct Style<'a> {
    fmt: Format,
    digits: usize,
    omega: Option<f64>,
    /// The time variable as printed (`t`, or `(t - 3.5)` for a segment in local time).
    var: &'a str,
}

impl Style<'_> {
    fn num(&self, v: f64) -> String {
        format!("{:.*}", self.digits, v)
    }

    fn t_pow(&self, n: u32) -> String {
        let v = self.var;
        match (self.fmt, n) {
            (_, 0) => String::new(),
            (Format::Latex, 1) => format!(" {v}"),
            (Format::Latex, n) => format!(" {v}^{n}"),
            (_, 1) => format!("*{v}"),
            (Format::Numpy, n) => format!("*{v}**{n}"),
            (_, n) => format!("*{v}^{n}"),
        }
    }

    /// `a2 t² + a1 t − a0` with signs folded into the joins.
    fn poly(&self, p: &Poly) -> String {
        let mut s = String::new();
        for (k, &(n, c)) in p.coefs.iter().enumerate() {
            let mag = self.num(c.abs());
            if k == 0 {
                if c < 0.0 {
                    s.push('-');
                }
            } else {
                s.push_str(if c < 0.0 { " - " } else { " + " });
            }
            s.push_str(&mag);
            s.push_str(&self.t_pow(n));
        }
        s
    }

    fn arg(&self, freq: f64) -> String {
        let mult = self.omega.and_then(|w| {
            let h = (freq / w).round();
            ((freq - h * w).abs() <= 1e-12 * freq.abs() && h >= 1.0).then_some(h as u64)
        });
        let v = self.var;
        match (self.fmt, mult) {
            (Format::Latex, Some(1)) => format!(r"\omega {v}"),
            (Format::Latex, Some(h)) => format!(r"{h}\omega {v}"),
            (Format::Latex, None) => format!("{} {v}", self.num(freq)),
            (_, Some(1)) => format!("w*{v}"),
            (_, Some(h)) => format!("{h}*w*{v}"),
            (_, None) => format!("{}*{v}", self.num(freq)),
        }
    }

    fn trig(&self, name: &str, freq: f64) -> String {
        let a = self.arg(freq);
        match self.fmt {
            Format::Latex => format!(r"\{name} {a}"),
            Format::Text => format!("{name}({a})"),
            Format::Numpy => format!("np.{name}({a})"),
            Format::Mathematica => match name {
                "cos" => format!("Cos[{a}]"),
                _ => format!("Sin[{a}]"),
            },
        }
    }

    /// One `poly · trig` factor; a single-term polynomial needs no parentheses.
    fn factor(&self, p: &Poly, name: &str, freq: f64) -> (bool, String) {
        let neg_single = p.coefs.len() == 1 && p.coefs[0].1 < 0.0;
        let body = if p.coefs.len() == 1 {
            let (n, c) = p.coefs[0];
            format!("{}{}", self.num(c.abs()), self.t_pow(n))
        } else {
            format!("({})", self.poly(p))
        };
        let mul = if self.fmt == Format::Latex { " " } else { "*" };
        (neg_single, format!("{body}{mul}{}", self.trig(name, freq)))
    }

    fn group(&self, g: &Group) -> Vec<(bool, String)> {
        let mut parts = Vec::new();
        for (freq, c, s) in &g.items {
            if *freq == 0.0 {
                // pure exponential: the cos polynomial alone
                if c.coefs.len() == 1 {
                    let (n, v) = c.coefs[0];
                    parts.push((v < 0.0, format!("{}{}", self.num(v.abs()), self.t_pow(n))));
                } else {
                    parts.push((false, format!("({})", self.poly(c))));
                }
                continue;
            }
            if !c.coefs.is_empty() {
                parts.push(self.factor(c, "cos", *freq));
            }
            if !s.coefs.is_empty() {
                parts.push(self.factor(s, "sin", *freq));
            }
        }
        parts
    }

    fn join(parts: &[(bool, String)]) -> String {
        let mut s = String::new();
        for (k, (neg, p)) in parts.iter().enumerate() {
            if k == 0 {
                if *neg {
                    s.push('-');
                }
            } else {
                s.push_str(if *neg { " - " } else { " + " });
            }
            s.push_str(p);
        }
        s
    }

    fn exp(&self, rate: f64) -> String {
        match self.fmt {
            Format::Latex => format!("e^{{{} {}}}", self.num(rate), self.var),
            Format::Text => format!("exp({}*{})", self.num(rate), self.var),
            Format::Numpy => format!("np.exp({}*{})", self.num(rate), self.var),
            Format::Mathematica => format!("Exp[{}*{}]", self.num(rate), self.var),
        }
    }

    /// The expression alone, no `x(t) =` and no `ω` line.
    fn body(&self, sum: &TermSum) -> String {
        let groups = collect(sum);
        let (open, close, mul) = match self.fmt {
            Format::Latex => (r"\left[ ", r" \right]", " "),
            _ => ("[", "]", "*"),
        };
        let mut lines: Vec<(bool, String)> = Vec::new();
        for g in &groups {
            let parts = self.group(g);
            if g.rate == 0.0 {
                lines.extend(parts);
            } else if parts.len() == 1 {
                let (neg, p) = &parts[0];
                lines.push((*neg, format!("{p}{mul}{}", self.exp(g.rate))));
            } else {
                let inner = Self::join(&parts);
                let (o, c) = if matches!(self.fmt, Format::Numpy | Format::Mathematica) {
                    ("(", ")")
                } else {
                    (open, close)
                };
                lines.push((false, format!("{o}{inner}{c}{mul}{}", self.exp(g.rate))));
            }
        }
        if lines.is_empty() {
            self.num(0.0)
        } else {
            let sep = match self.fmt {
                Format::Latex => " \\nonumber \\\\\n  ",
                Format::Text => "\n      ",
                Format::Numpy => " \\\n        ",
                Format::Mathematica => "\n      ",
            };
            let mut s = String::new();
            for (k, (neg, p)) in lines.iter().enumerate() {
                if k == 0 {
                    if *neg {
                        s.push('-');
                    }
                } else {
                    s.push_str(sep);
                    s.push_str(if *neg { "- " } else { "+ " });
                }
                s.push_str(p);
            }
            s
        }
    }

    fn render(&self, sum: &TermSum) -> String {
        let body = self.body(sum);
        let mut out = String::new();
        match self.fmt {
            Format::Text => {
                let _ = writeln!(out, "x(t) = {body}");
                if let Some(w) = self.omega {
                    let _ = writeln!(out, "w = {}", self.num(w));
                }
            }
            Format::Latex => {
                let _ = writeln!(out, "\\bar{{x}}(t) = {body}");
                if let Some(w) = self.omega {
                    let _ = writeln!(out, "\\quad \\omega = {}", self.num(w));
                }
            }
            Format::Numpy => {
                let _ = writeln!(out, "import numpy as np");
                if let Some(w) = self.omega {
                    let _ = writeln!(out, "w = {}", self.num(w));
                }
                let _ = writeln!(out, "def x(t):\n    return {body}");
            }
            Format::Mathematica => {
                if let Some(w) = self.omega {
                    let _ = writeln!(out, "w = {};", self.num(w));
                }
                let _ = writeln!(out, "x[t_] := {body}");
            }
        }
        out
    }
}

/// Prints `sum` (a function of `t`) in the layout of (41), in the given format, with `digits`
/// decimals (the paper: 10); `omega` names the base frequency so harmonics print as `kω`.
pub fn closed_form(sum: &TermSum, omega: Option<f64>, format: Format, digits: usize) -> String {
    Style {
        fmt: format,
        digits,
        omega,
        var: "t",
    }
    .render(sum)
}

/// The expression of `sum` alone (no `x(t) =`, no `ω` line), with `var` printed for the time:
/// `"t"`, or e.g. `"(t - 3.5)"` to write a segment's local-time form in absolute time.
/// `omega` as in [`closed_form`] (`None` prints every frequency as a number).
pub fn expression(
    sum: &TermSum,
    omega: Option<f64>,
    format: Format,
    digits: usize,
    var: &str,
) -> String {
    Style {
        fmt: format,
        digits,
        omega,
        var,
    }
    .body(sum)
}

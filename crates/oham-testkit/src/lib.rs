//! # oham-testkit — reproducible property tests, and a soak run that explores
//!
//! (Also: [`nist`], NIST's certified regression problems for the solver tests and the
//! performance report.)
//!
//! Every `proptest!` block in the workspace takes its configuration from [`config`]:
//!
//! ```ignore
//! proptest! {
//!     #![proptest_config(oham_testkit::config(300, 100_000))]
//!     #[test]
//!     fn my_property(x in 0.0..1.0f64) { /* … */ }
//! }
//! ```
//!
//! * **Gate mode** (the default: `cargo test`, CI): the first count of cases, drawn from the
//!   fixed seed [`GATE_SEED`]. The same commit draws the same cases on every run and every
//!   machine, so the suite passes or fails as a function of the code, never by chance.
//!   Failures found earlier are replayed first from the committed `proptest-regressions/`
//!   files beside the tests.
//! * **Soak mode** (`OHAM_SOAK=1`, see the README's development section): the second count of
//!   cases (per property), from a fresh random seed unless `OHAM_PROPTEST_SEED` names one. The
//!   seed is printed to stderr, which `cargo test` shows for a failing test, beside proptest's
//!   minimal failing input: `OHAM_SOAK=1 OHAM_PROPTEST_SEED=<seed> cargo test …` reproduces it.
//!
//! Environment (all optional):
//!
//! | variable | effect |
//! |---|---|
//! | `OHAM_SOAK` | `1` selects soak mode |
//! | `OHAM_PROPTEST_SEED` | an integer seed (either mode), or `random` |
//! | `OHAM_PROPTEST_CASES` | overrides the case count of every property |
//!
//! A malformed value is a test-setup error and panics with a message naming the variable (this
//! crate is test support, not library code).
#![warn(missing_docs)]

pub mod nist;

use proptest::test_runner::{Config, RngSeed};
use std::hash::{BuildHasher, RandomState};

/// The seed every property runs with in gate mode.
pub const GATE_SEED: u64 = 0x0ba4_2024_d1ff_5eed;

/// True when `OHAM_SOAK` asks for the soak run.
pub fn soak() -> bool {
    matches!(
        std::env::var("OHAM_SOAK").as_deref(),
        Ok("1" | "true" | "yes")
    )
}

fn seed() -> u64 {
    match std::env::var("OHAM_PROPTEST_SEED").as_deref() {
        Err(_) if !soak() => GATE_SEED,
        Err(_) | Ok("random") => RandomState::new().hash_one(std::process::id()),
        Ok(v) => v.trim().parse().unwrap_or_else(|_| {
            panic!("OHAM_PROPTEST_SEED must be unset, \"random\" or an unsigned integer, not {v:?}")
        }),
    }
}

/// The configuration of one property: `gate_cases` cases from [`GATE_SEED`] in gate mode,
/// `soak_cases` from a random (printed) seed in soak mode. See the crate docs.
#[allow(clippy::print_stderr)]
pub fn config(gate_cases: u32, soak_cases: u32) -> Config {
    let seed = seed();
    let cases = match std::env::var("OHAM_PROPTEST_CASES") {
        Ok(v) => v.trim().parse().unwrap_or_else(|_| {
            panic!("OHAM_PROPTEST_CASES must be an unsigned integer, not {v:?}")
        }),
        Err(_) if soak() => soak_cases,
        Err(_) => gate_cases,
    };
    if soak() || std::env::var_os("OHAM_PROPTEST_SEED").is_some() {
        eprintln!("proptest: OHAM_PROPTEST_SEED={seed} cases={cases}");
    }
    Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        // Shrinking a soak failure must end: bounded, not proptest's unbounded default.
        max_shrink_iters: 10_000,
        ..Config::default()
    }
}

/// The error of a central difference `D(h) = (f(x+h) − f(x−h))/(2h)` as a test tolerance:
/// the truncation part `O(h²)`, estimated a posteriori by `|D(h) − D(2h)|` (which is about
/// three times it), plus the rounding part `8ε·max|f|/h` (each of the four values of `f` is
/// known to a few ulps at best). `f_max` is the largest `|f|` among `f(x ± h)`, `f(x ± 2h)`.
pub fn central_difference_error(d_h: f64, d_2h: f64, f_max: f64, h: f64) -> f64 {
    (d_h - d_2h).abs() + 8.0 * f64::EPSILON * f_max / h
}

/// Evaluates an expression in the plain-text layout of `oham_ansatz::print` (`Format::Text`) at
/// time `t`, with `w` for the base frequency: numbers, `t`, `w`, `+ - * ^` (integer powers),
/// `( )` and `[ ]` for grouping, `cos sin exp`. Test support: panics on malformed input.
pub fn eval_text(expr: &str, t: f64, w: f64) -> f64 {
    let mut r = Reader {
        s: expr.as_bytes(),
        i: 0,
        t,
        w,
    };
    let v = r.expr();
    assert_eq!(r.peek(), None, "trailing input at {}", r.i);
    v
}

/// A tiny reader for the plain-text layout: numbers, `t`, `w`, `+ - * ^`, `( ) [ ]`,
/// `cos sin exp`.
struct Reader<'a> {
    s: &'a [u8],
    i: usize,
    t: f64,
    w: f64,
}

impl Reader<'_> {
    fn ws(&mut self) {
        while self.i < self.s.len() && (self.s[self.i] as char).is_whitespace() {
            self.i += 1;
        }
    }
    fn peek(&mut self) -> Option<u8> {
        self.ws();
        self.s.get(self.i).copied()
    }
    fn eat(&mut self, c: u8) -> bool {
        if self.peek() == Some(c) {
            self.i += 1;
            true
        } else {
            false
        }
    }
    fn expr(&mut self) -> f64 {
        let mut v = self.term();
        loop {
            if self.eat(b'+') {
                v += self.term();
            } else if self.eat(b'-') {
                v -= self.term();
            } else {
                return v;
            }
        }
    }
    fn term(&mut self) -> f64 {
        let mut v = self.unary();
        while self.eat(b'*') {
            v *= self.unary();
        }
        v
    }
    fn unary(&mut self) -> f64 {
        if self.eat(b'-') {
            -self.unary()
        } else {
            let b = self.atom();
            if self.eat(b'^') {
                b.powf(self.unary())
            } else {
                b
            }
        }
    }
    fn atom(&mut self) -> f64 {
        if self.eat(b'(') {
            let v = self.expr();
            assert!(self.eat(b')'), "missing ) at {}", self.i);
            return v;
        }
        if self.eat(b'[') {
            let v = self.expr();
            assert!(self.eat(b']'), "missing ] at {}", self.i);
            return v;
        }
        let c = self.peek().expect("unexpected end");
        if c.is_ascii_digit() || c == b'.' {
            let st = self.i;
            while self.i < self.s.len()
                && (self.s[self.i].is_ascii_digit() || self.s[self.i] == b'.')
            {
                self.i += 1;
            }
            return std::str::from_utf8(&self.s[st..self.i])
                .unwrap()
                .parse()
                .unwrap();
        }
        let st = self.i;
        while self.i < self.s.len() && self.s[self.i].is_ascii_alphabetic() {
            self.i += 1;
        }
        let name = std::str::from_utf8(&self.s[st..self.i]).unwrap();
        match name {
            "t" => self.t,
            "w" => self.w,
            "cos" | "sin" | "exp" => {
                assert!(self.eat(b'('));
                let a = self.expr();
                assert!(self.eat(b')'));
                match name {
                    "cos" => a.cos(),
                    "sin" => a.sin(),
                    _ => a.exp(),
                }
            }
            _ => panic!("unknown name {name:?} at {st}"),
        }
    }
}

/// 8-point Gauss–Legendre nodes and weights on `[−1, 1]` (exact to degree 15), for the tests
/// that integrate a dissipation rate along a dense solution.
pub const GL8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
];

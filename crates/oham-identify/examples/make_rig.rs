//! Writes the example rig data `examples/rig/` of `oham identify` (the committed files are its
//! output; rerun with `cargo run -p oham-identify --example make_rig`).
//!
//! Truth: the Bingham body (eq. (5)) `F = u + f0`, spring `k = 5·10⁵ N/m`, offset
//! `f0 = 10 N`, yield force and viscosity following eq. (4) over the coil current
//! (`fc`: 50 N at 0 A to 800 N saturated, `c0`: 800 to 6000 N s/m, rate 1.2 /A), at six
//! currents; drive 10 mm at 1 Hz, 5 cycles with a start-up ramp (τ = 0.3 cycles), 200 samples
//! per cycle. Noise (Gaussian, seeded): σ = 2 N on F, 0.005 mm on x, 0.2 mm/s on v.
//! One file has a header line, one is CSV.
#![allow(clippy::print_stdout)]

use oham_identify::laws::{LawKind, LawSpec};
use oham_identify::synth::{Gaussian, drive, record};
use oham_model::field_dependent;
use std::fmt::Write as _;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/rig");
    std::fs::create_dir_all(&dir)?;
    let law = LawSpec::new(LawKind::BinghamBody);
    let (amp, freq) = (0.010, 1.0);
    let currents = [0.0, 0.25, 0.5, 1.0, 1.5, 2.0];
    for (i, &current) in currents.iter().enumerate() {
        let fc = field_dependent(current, 1.2, 50.0, 800.0);
        let c0 = field_dependent(current, 1.2, 800.0, 6000.0);
        let m = record(
            &law,
            &[5e5, fc, c0],
            &[10.0],
            drive(amp, freq, 5.0, 200, 0.3),
            freq,
            0.0,
        )?;
        let mut g = Gaussian::new(0x5eed_0000 + i as u64);
        let cur = format!("{current}").replace('.', "x");
        let csv = i == 4;
        let name = format!("10mm1Hz{cur}A.{}", if csv { "csv" } else { "txt" });
        let mut text = String::new();
        writeln!(
            text,
            "# synthetic rig record (make_rig): Bingham body, I = {current} A"
        )?;
        if i == 2 {
            writeln!(text, "time_s  disp_mm  vel_mm_s  force_N")?;
        }
        if csv {
            writeln!(text, "t,x,v,F")?;
        }
        for k in 0..m.t.len() {
            let x = m.x[k] * 1e3 + 0.005 * g.draw();
            let v = m.v[k] * 1e3 + 0.2 * g.draw();
            let f = m.f[k] + 2.0 * g.draw();
            if csv {
                writeln!(text, "{:.6},{x:.6},{v:.5},{f:.4}", m.t[k])?;
            } else {
                writeln!(text, "{:.6} {x:.6} {v:.5} {f:.4}", m.t[k])?;
            }
        }
        std::fs::write(dir.join(&name), text)?;
        println!("wrote {}", dir.join(&name).display());
    }
    Ok(())
}

//! The studies against their committed results in `docs/`: one convergence cell and the
//! sweep's first cases give the committed JSON lines bit for bit (wall times aside), and the
//! committed performance page is what its committed data gives. (Not shipped with the
//! package: it reads the repository's `docs/`.)

use oham_study::convergence::{Run, run_cell};
use oham_study::sweep::{CaseResult, SweepLaw, run_case};
use serde_json::Value;

/// A committed line without its wall time.
fn without_seconds(line: &str) -> Value {
    let mut v: Value = serde_json::from_str(line).unwrap();
    v.as_object_mut().unwrap().remove("seconds");
    v
}

#[test]
fn a_convergence_cell_gives_its_committed_line() {
    // The cheapest cell: the paper's case, eq. (40), the loosest tolerance.
    let run: Run = run_cell(0, 0, 1e-5).unwrap();
    let committed = include_str!("../../../docs/convergence.jsonl")
        .lines()
        .next()
        .unwrap();
    assert_eq!(
        without_seconds(&serde_json::to_string(&run).unwrap()),
        without_seconds(committed)
    );
}

#[test]
fn a_convergence_cell_out_of_range_is_named() {
    let e = run_cell(4, 0, 1e-5).unwrap_err();
    assert!(e.to_string().contains("case = 4"), "{e}");
    assert!(e.is_input());
}

#[test]
fn the_sweep_s_first_cases_give_their_committed_lines() {
    let eq40 = oham::config::AnsatzChoice::Eq40;
    for (i, committed) in include_str!("../../../docs/sweep.jsonl")
        .lines()
        .take(2)
        .enumerate()
    {
        let r: CaseResult = run_case(1, i, Some(1e-7), Some(5000), SweepLaw::Paper, &eq40).unwrap();
        let mut now = without_seconds(&serde_json::to_string(&r).unwrap());
        // Fields added after the page was made, at their defaults.
        for k in ["law", "ansatz", "c0", "consistency", "flow_index"] {
            now.as_object_mut().unwrap().remove(k);
        }
        assert_eq!(now, without_seconds(committed), "case {i}");
    }
}

/// The committed page is what its committed data gives.
#[test]
fn the_committed_perf_page_follows_from_the_committed_data() {
    let json = include_str!("../../../docs/performance/perf.json");
    let md = include_str!("../../../docs/performance/perf.md");
    let r: Value = serde_json::from_str(json).unwrap();
    assert_eq!(oham_study::perf::markdown(&r), md);
}

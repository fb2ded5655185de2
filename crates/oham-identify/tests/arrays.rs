//! Records in memory (`Arrays`): the measurement of a data file's columns is the file's, bit
//! for bit; every bad-data rule is a typed error naming the array and the index.

use oham_identify::data::{
    Column, DataSpec, Differentiator, SignRule, Skip, Unit, Units, measurement_from_text,
};
use oham_identify::laws::{LawKind, LawSpec};
use oham_identify::run::{IdentifyOptions, identify_arrays, identify_measurements};
use oham_identify::{Arrays, IdentifyError};
use std::collections::BTreeMap;
use std::path::Path;

fn mm_units() -> Units {
    let u = |n: &str, si: f64| Unit { name: n.into(), si };
    Units {
        t: u("ms", 1e-3),
        x: u("mm", 1e-3),
        v: u("mm/s", 1e-3),
        f: u("kN", 1e3),
    }
}

/// Three cycles of a 2 Hz Bingham test in ms, mm, mm/s, kN: columns and text.
fn columns() -> [Vec<f64>; 4] {
    let (mut t, mut x, mut v, mut f) = (vec![], vec![], vec![], vec![]);
    let w = 2.0 * std::f64::consts::PI * 2.0;
    for i in 0..=600 {
        let ts = i as f64 * 0.0025;
        t.push(ts * 1e3);
        x.push(5.0 * (w * ts).sin());
        let vi = 5.0 * w * (w * ts).cos();
        v.push(vi);
        f.push(0.001 * vi + 0.2 * vi.signum() + 0.01 * (7.0 * ts).sin());
    }
    [t, x, v, f]
}

fn text(c: &[Vec<f64>; 4], with_v: bool) -> String {
    (0..c[0].len())
        .map(|i| {
            if with_v {
                format!("{:?} {:?} {:?} {:?}\n", c[0][i], c[1][i], c[2][i], c[3][i])
            } else {
                format!("{:?} {:?} {:?}\n", c[0][i], c[1][i], c[3][i])
            }
        })
        .collect()
}

fn arrays(c: &[Vec<f64>; 4], with_v: bool, skip: Skip) -> Arrays {
    Arrays {
        units: mm_units(),
        skip,
        conditions: BTreeMap::from([("current".to_string(), 0.5)]),
        ..Arrays::new(
            "rig.txt",
            c[0].clone(),
            c[1].clone(),
            with_v.then(|| c[2].clone()),
            c[3].clone(),
        )
    }
}

fn spec(with_v: bool, skip: Skip) -> DataSpec {
    DataSpec {
        columns: if with_v {
            vec![Column::T, Column::X, Column::V, Column::F]
        } else {
            vec![Column::T, Column::X, Column::F]
        },
        units: mm_units(),
        skip,
        differentiator: Differentiator::default(),
        sign: SignRule::default(),
        smooth_x: true,
        from_name: None,
        table: BTreeMap::from([(
            "rig.txt".to_string(),
            BTreeMap::from([("current".to_string(), 0.5)]),
        )]),
    }
}

#[test]
fn arrays_of_a_files_columns_are_that_file() {
    let c = columns();
    for (with_v, need_a, skip) in [
        (true, false, Skip::Cycles(1.0)),
        (false, true, Skip::Seconds(0.3)),
    ] {
        let from_file = measurement_from_text(
            Path::new("rig.txt"),
            &text(&c, with_v),
            &spec(with_v, skip),
            need_a,
        )
        .unwrap();
        let from_arrays = arrays(&c, with_v, skip).measurement(need_a).unwrap();
        assert_eq!(from_arrays, from_file);
        assert!(from_arrays.scored_from > 0);
        assert_eq!(from_arrays.a.is_empty(), !need_a);
    }
    // And the whole identification: identify_arrays is identify_measurements on them.
    let laws = [LawSpec::new(LawKind::Bingham)];
    let opts = IdentifyOptions::default();
    let a = arrays(&c, true, Skip::Cycles(1.0));
    let m = a.measurement(false).unwrap();
    let via_arrays = identify_arrays(&[a], &laws, None, &opts).unwrap();
    let direct = identify_measurements(vec![m], &laws, None, &opts).unwrap();
    assert_eq!(via_arrays.report, direct.report);
}

fn expect(a: Arrays, check: impl Fn(&IdentifyError) -> bool) {
    match a.measurement(false) {
        Err(e) => assert!(check(&e), "{e:?}"),
        Ok(_) => panic!("accepted"),
    }
}

#[test]
fn bad_arrays_name_the_array_and_the_index() {
    let c = columns();
    let base = || arrays(&c, true, Skip::Cycles(0.0));
    let mut a = base();
    a.x[17] = f64::NAN;
    expect(
        a,
        |e| matches!(e, IdentifyError::ArrayNotFinite { array: "x", index: 17, name, .. } if name == "rig.txt"),
    );
    let mut a = base();
    a.v.as_mut().unwrap()[3] = f64::INFINITY;
    expect(a, |e| {
        matches!(
            e,
            IdentifyError::ArrayNotFinite {
                array: "v",
                index: 3,
                ..
            }
        )
    });
    let mut a = base();
    a.t[40] = a.t[39];
    expect(a, |e| {
        matches!(e, IdentifyError::ArrayTimeNotIncreasing { index: 40, previous, value, .. }
            if previous == value)
    });
    let mut a = base();
    a.f.pop();
    expect(a, |e| {
        matches!(
            e,
            IdentifyError::ArrayLength {
                array: "F",
                len: 600,
                expected: 601,
                ..
            }
        )
    });
    // Less than one cycle: 0.4 s of a 2 Hz test (its frequency given: none can be estimated).
    let mut a = base();
    a.conditions.insert("frequency".into(), 2.0);
    for v in [&mut a.t, &mut a.x, &mut a.f] {
        v.truncate(160);
    }
    a.v.as_mut().unwrap().truncate(160);
    expect(a, |e| matches!(e, IdentifyError::TooFewCycles { .. }));
    // Settings and conditions.
    let mut a = base();
    a.skip = Skip::Cycles(-1.0);
    expect(
        a,
        |e| matches!(e, IdentifyError::ArraySetting { field, .. } if field == "skip_cycles"),
    );
    let mut a = base();
    a.differentiator = Differentiator {
        half_width: Some(0),
    };
    expect(
        a,
        |e| matches!(e, IdentifyError::ArraySetting { field, .. } if field == "half_width"),
    );
    let mut a = base();
    a.conditions.insert("frequency".into(), -2.0);
    expect(
        a,
        |e| matches!(e, IdentifyError::ArraySetting { field, .. } if field == "frequency"),
    );
    // Every one of them is bad input.
    let mut a = base();
    a.t[0] = f64::NAN;
    assert!(a.measurement(false).unwrap_err().is_input());
}

#[test]
fn too_few_samples_per_parameter_names_the_record() {
    let c = columns();
    let mut a = arrays(&c, true, Skip::Cycles(0.0));
    let keep: Vec<usize> = (0..601).step_by(12).collect(); // 51 samples, 3 cycles
    for v in [&mut a.t, &mut a.x, &mut a.f, a.v.as_mut().unwrap()] {
        *v = keep.iter().map(|&i| v[i]).collect();
    }
    match identify_arrays(
        &[a],
        &[LawSpec::new(LawKind::Bingham)],
        None,
        &Default::default(),
    ) {
        Err(IdentifyError::TooFewSamples {
            path,
            samples: 51,
            needed: 60,
            ..
        }) => assert_eq!(path, Path::new("rig.txt")),
        other => panic!("{other:?}"),
    }
}

/// The (file, law) fits run in parallel: the outcome is the same bit for bit on one thread and
/// on four, and the progress callback hears of every fit once, with the total.
#[test]
fn parallel_fits_are_the_sequential_ones() {
    use std::sync::{Arc, Mutex};
    let rig = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/rig.toml");
    let calls: Arc<Mutex<Vec<(usize, usize)>>> = Arc::default();
    let log = Arc::clone(&calls);
    let opts = IdentifyOptions {
        progress: oham_identify::Progress::new(move |done, total| {
            log.lock().unwrap().push((done, total));
        }),
        ..IdentifyOptions::default()
    };
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool")
            .install(|| oham_identify::run::identify(&rig, &opts))
            .expect("the example rig identifies")
    };
    let (one, four) = (on(1), on(4));
    // Six files, six laws, twice.
    let mut heard = calls.lock().unwrap().clone();
    heard.sort_unstable();
    let want: Vec<(usize, usize)> = (1..=36).flat_map(|k| [(k, 36), (k, 36)]).collect();
    assert_eq!(heard, want);
    assert_eq!(one.report, four.report);
    assert_eq!(one.fits, four.fits);
    assert_eq!(one.markdown, four.markdown);
}

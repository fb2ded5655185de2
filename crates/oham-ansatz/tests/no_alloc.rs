//! The hot path allocates nothing: `eval` and `eval_grad` of `Eq40` and of a builder ansatz make
//! no heap allocation, counted by a global allocator that forwards to the system one.
#![allow(unsafe_code)] // `GlobalAlloc` is an unsafe trait; this impl only counts and forwards.

use oham_ansatz::{Ansatz, AnsatzBuilder, Eq40, InitialState};
use oham_model::Jet;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded unchanged to `System`, which upholds the contract.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: same layout, forwarded.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: forwarded unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` (the test binary runs this file's one test alone in its thread, and
/// nothing else in the process allocates meanwhile).
fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    f();
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

fn exercise(a: &dyn Ansatz, p: &[f64], grad: &mut [Jet]) -> f64 {
    let start = InitialState { x0: 5.0, v0: 0.1 };
    let mut acc = 0.0;
    for i in 0..200 {
        let s = 3.5 * i as f64 / 199.0;
        let j = a.eval(&start, p, s).unwrap();
        let g = a.eval_grad(&start, p, s, grad).unwrap();
        acc += j.x + g.memory + grad[0].ddx;
    }
    acc
}

#[test]
fn eval_and_eval_grad_do_not_allocate() {
    let p = [-8.38, 0.41, 9.81, 12.73, -8.36, -14.69, -15.28, 0.422, 1.17];
    let eq40 = Eq40::new(20.0).unwrap();
    let built = AnsatzBuilder::eq40(20.0).build().unwrap();
    // Buffers are the caller's, made before counting.
    let mut grad = vec![Jet::default(); 9];
    let mut sink = 0.0;
    let n = allocations_in(|| sink += exercise(&eq40, &p, &mut grad));
    assert_eq!(n, 0, "Eq40 allocated {n} times in 400 evaluations");
    let n = allocations_in(|| sink += exercise(&built, &p, &mut grad));
    assert_eq!(n, 0, "BuiltAnsatz allocated {n} times in 400 evaluations");
    // and the batch forms, into the caller's buffers
    let pts: Vec<f64> = (0..200).map(|i| 3.5 * f64::from(i) / 199.0).collect();
    let (mut jets, mut grads) = (vec![Jet::default(); 200], vec![Jet::default(); 200 * 9]);
    let start = InitialState { x0: 5.0, v0: 0.1 };
    for a in [&eq40 as &dyn Ansatz, &built] {
        let n = allocations_in(|| {
            a.eval_many(&start, &p, &pts, &mut jets).unwrap();
            a.eval_grad_many(&start, &p, &pts, &mut jets, &mut grads)
                .unwrap();
        });
        assert_eq!(n, 0, "a batch evaluation allocated {n} times");
        sink += jets[7].x + grads[100].memory;
    }
    assert!(sink.is_finite());
}

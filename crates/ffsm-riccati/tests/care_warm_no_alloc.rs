//! Proves that warm CARE solves back to back allocate nothing once their `CareWorkspace` exists and a cold solve has run: a counting global allocator (this test binary only) counts heap allocations on the test thread while `care_warm_in_place` solves a walk of nearby 14-state SDRE problems, each closed loop proved stable by the Lyapunov certificate.
// A global allocator must implement the `unsafe` trait `GlobalAlloc`; the workspace denies
// unsafe code, so it is allowed in this one test file only.
#![allow(unsafe_code)]

mod common;

use common::{ffsm_problem, synthetic_hstar};
use faer::Mat;
use ffsm_riccati::{CareOptions, CareWorkspace, care_in_place, care_warm_in_place};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    static ON: Cell<bool> = const { Cell::new(false) };
}

// SAFETY: every call is forwarded unchanged to the system allocator; the only addition is a
// counter increment, which cannot violate its contract.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ON.try_with(|c| c.get()).unwrap_or(false) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded with the caller's layout.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if ON.try_with(|c| c.get()).unwrap_or(false) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn count<R>(f: impl FnOnce() -> R) -> (R, usize) {
    let before = ALLOCS.load(Ordering::Relaxed);
    ON.with(|c| c.set(true));
    let r = f();
    ON.with(|c| c.set(false));
    (r, ALLOCS.load(Ordering::Relaxed) - before)
}

/// The synthetic H* with its first row and column scaled by `1 + δ` (a step along a path).
fn problem(delta: f64) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let mut h = synthetic_hstar();
    let k = h.nrows();
    for j in 0..k {
        h[(0, j)] *= 1.0 + delta;
        h[(j, 0)] *= 1.0 + delta;
    }
    ffsm_problem(h.as_ref(), 1e10, 1e8)
}

#[test]
fn a_certified_warm_solve_allocates_nothing() {
    let opts = CareOptions {
        stability_certificate: true,
        ..CareOptions::default()
    };
    let (a, b, q, r) = problem(0.0);
    let n = a.nrows();
    let mut ws = CareWorkspace::new(n, b.ncols());
    let mut x = Mat::<f64>::zeros(n, n);
    care_in_place(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        &opts,
        x.as_mut(),
        &mut ws,
    )
    .unwrap();
    // a walk of nearby problems, each warm-started from the last solution
    let problems: Vec<_> = (1..=20).map(|i| problem(1e-6 * i as f64)).collect();
    let mut total = 0;
    for (a, b, q, r) in &problems {
        let (info, allocs) = count(|| {
            care_warm_in_place(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                &opts,
                x.as_mut(),
                &mut ws,
            )
        });
        let info = info.unwrap();
        assert!(
            info.closed_loop_max_real < 0.0 && info.relative_residual < 1e-12,
            "{info:?}"
        );
        total += allocs;
    }
    assert_eq!(total, 0, "allocations in 20 certified warm solves");
}

#[test]
fn the_counter_sees_allocations() {
    // the same solve without the certificate computes the closed-loop eigenvalues, which
    // allocate: the counter is live
    let opts = CareOptions::default();
    let (a, b, q, r) = problem(0.0);
    let n = a.nrows();
    let mut ws = CareWorkspace::new(n, b.ncols());
    let mut x = Mat::<f64>::zeros(n, n);
    care_in_place(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        &opts,
        x.as_mut(),
        &mut ws,
    )
    .unwrap();
    let (a, b, q, r) = problem(1e-6);
    let (info, allocs) = count(|| {
        care_warm_in_place(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            &opts,
            x.as_mut(),
            &mut ws,
        )
    });
    info.unwrap();
    assert!(allocs > 0);
}

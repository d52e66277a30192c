//! `FuzzySystem::evaluate` does not allocate: counted by this binary's global
//! allocator, on the evaluating thread only.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use control::fuzzy::formation::{leader_obstacle_avoidance, leader_position};
use control::fuzzy::pd::{PdRanges, fuzzy_pd};

thread_local! {
    static ALLOCATIONS: Cell<Option<usize>> = const { Cell::new(None) };
}

struct Counting;

// SAFETY: forwards to `System`; only bumps a const-initialised thread-local counter.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|count| count.set(count.get().map(|n| n + 1)));
        // SAFETY: the caller upholds `GlobalAlloc::alloc`'s contract.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller upholds `GlobalAlloc::dealloc`'s contract.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    ALLOCATIONS.with(|count| count.set(Some(0)));
    f();
    ALLOCATIONS.with(|count| count.replace(None)).unwrap()
}

#[test]
fn evaluate_does_not_allocate() {
    let mut pd = fuzzy_pd(PdRanges::XY).unwrap();
    let mut leader = leader_position();
    let mut avoidance = leader_obstacle_avoidance();
    let (mut command, mut velocities, mut dodge) = ([0.0], [0.0; 3], [0.0; 2]);
    let count = allocations(|| {
        for step in 0..1000 {
            let s = f64::from(step) / 1000.0;
            pd.evaluate(&[s - 0.5, 0.8 - 1.6 * s], &mut command)
                .unwrap();
            leader
                .evaluate(
                    &[20.0 * s, 360.0 * s - 180.0, 10.0 - 20.0 * s],
                    &mut velocities,
                )
                .unwrap();
            avoidance
                .evaluate(&[5.0 * s, 2.0 - 4.0 * s, 4.0 * s - 2.0], &mut dodge)
                .unwrap();
            assert!(pd.evaluate(&[f64::NAN, 0.0], &mut command).is_err());
        }
    });
    assert_eq!(count, 0);
    // The counter works.
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8]))) > 0);
}

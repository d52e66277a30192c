//! The formation controllers' updates do not allocate: counted by this
//! binary's global allocator, on the updating thread only.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use control::formation::self_preservation::{SelfPreservation, SelfPreservationConfig};
use control::formation::worker::{Place, WorkerController};
use control::fuzzy::formation::{
    formation_deviation, self_preservation_angular, self_preservation_linear, worker_climb_rate,
    worker_forward_speed, worker_turn_rate,
};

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
fn formation_updates_do_not_allocate() {
    let mut systems = [
        worker_forward_speed(),
        worker_climb_rate(),
        worker_turn_rate(),
        self_preservation_linear(),
        self_preservation_angular(),
        formation_deviation(),
    ];
    let mut preservation = SelfPreservation::new(SelfPreservationConfig::default()).unwrap();
    let mut worker = WorkerController::new(SelfPreservationConfig::default()).unwrap();
    let mut outputs = [0.0; 2];
    let mut detours = 0;
    let count = allocations(|| {
        for step in 0..200 {
            let s = f64::from(step) / 200.0;
            for system in &mut systems {
                let inputs = [5.0 * s, 360.0 * s - 180.0, 2.0 - 4.0 * s];
                let (n, m) = (system.inputs().len(), system.outputs().len());
                system.evaluate(&inputs[..n], &mut outputs[..m]).unwrap();
            }
            let neighbours = [[0.8 * s, 0.3, 1.0], [-0.5, -0.6 + s, 1.2]];
            let position = [0.0, 0.0, 1.0];
            let velocity = (2.0 * s - 1.0, 1.0 - 2.0 * s);
            let place = Place {
                position_m: [2.0, 1.0, 2.0],
                velocity_mps: [0.5 * s, -0.2, 0.1],
            };
            detours += usize::from(
                preservation
                    .assess(position, 6.0 * s, velocity, &neighbours)
                    .unwrap()
                    .is_some(),
            );
            let command = worker
                .update(position, 6.0 * s, velocity, &place, &neighbours)
                .unwrap();
            detours += usize::from(command.detour.is_some());
            assert!(
                worker
                    .update(position, f64::NAN, velocity, &place, &[])
                    .is_err()
            );
        }
    });
    assert_eq!(count, 0);
    assert!(detours > 100, "{detours}: the detour path is exercised");
    // The counter works.
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8]))) > 0);
}

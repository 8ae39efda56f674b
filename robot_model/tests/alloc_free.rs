//! The per-tick queries allocate nothing once the model is built.
//!
//! A counting global allocator wraps the system one; it counts only on the thread that armed
//! it, so the test harness's own threads cannot disturb the count. This file holds a single
//! test on purpose.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;

use common::{SeededJoints, xmate};

struct CountingAllocator;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
    static BYTES: Cell<usize> = const { Cell::new(0) };
}

fn record(size: usize) {
    // `try_with`: the thread-local may already be gone while a thread shuts down.
    let _ = ARMED.try_with(|armed| {
        if armed.get() {
            let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
            let _ = BYTES.try_with(|b| b.set(b.get() + size));
        }
    });
}

// SAFETY: every call is forwarded unchanged to `System`; we only count.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        record(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn ten_thousand_ticks_allocate_nothing() {
    let model = xmate(Some("tool_tip"));
    let camera = model.frame_id("wrist_camera").expect("camera frame");
    let mut rng = SeededJoints::new(42);
    let inputs: Vec<_> = (0..10_000)
        .map(|_| (rng.joints(2.0), rng.joints(1.0), rng.joints(3.0)))
        .collect();

    // The counter works: a Vec allocates.
    ARMED.with(|a| a.set(true));
    black_box(vec![1u8; 16]);
    ARMED.with(|a| a.set(false));
    assert_eq!(
        ALLOCATIONS.with(Cell::get),
        1,
        "the counting allocator counts"
    );
    ALLOCATIONS.with(|n| n.set(0));
    BYTES.with(|b| b.set(0));

    ARMED.with(|a| a.set(true));
    for (q, qd, qdd) in &inputs {
        let poses = model.link_poses(black_box(q));
        let jac = model.jacobian(&poses);
        black_box(&jac);
        black_box(model.gravity_torques(&poses));
        black_box(model.inverse_dynamics(&poses, qd, qdd));
        let m = model.mass_matrix(&poses);
        black_box(model.cartesian_mass_matrix(&m, &jac));
        black_box(model.frame_pose(&poses, camera));
        black_box(model.frame_jacobian(&poses, camera));
        black_box(model.limits().clamp_position(q));
    }
    ARMED.with(|a| a.set(false));
    let (count, bytes) = (ALLOCATIONS.with(Cell::get), BYTES.with(Cell::get));
    assert_eq!(
        (count, bytes),
        (0, 0),
        "{count} allocations, {bytes} bytes in the loop"
    );
}

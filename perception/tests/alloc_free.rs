//! The belief of a frame, geometry included, allocates nothing once the estimator is built.
//!
//! A counting global allocator wraps the system one; it counts only on the thread that armed
//! it, so the test harness's own threads cannot disturb the count. This file holds a single
//! test on purpose.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

use perception::frame_loop::belief_for_frame;
use perception::geometry::{CameraMount, GeometryConfig, WristGeometry};
use shared_types::{CameraId, DepthFrame, belief_flags};
use sim::obstacles::ObstacleKind;
use sim::{Scenario, World};

struct CountingAllocator;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn record() {
    // `try_with`: the thread-local may already be gone while a thread shuts down.
    let _ = ARMED.try_with(|armed| {
        if armed.get() {
            let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        }
    });
}

// SAFETY: every call is forwarded unchanged to `System`; we only count.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        record();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        record();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        record();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn the_belief_of_a_frame_allocates_nothing() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut frames = Vec::new();
    for (kind, offset) in [
        (ObstacleKind::WoodenBlock, [0.0, -0.03]),
        (ObstacleKind::Nut, [0.015, 0.005]),
        (ObstacleKind::Bolt, [0.003, 0.0]),
    ] {
        let mut s = Scenario::from_file(&root.join("sim/scenarios/obstacle.toml")).unwrap();
        s.obstacles[0].kind = kind;
        s.obstacles[0].offset_m = offset;
        let mut w = World::from_scenario(&s, 3).unwrap();
        for (hover, dx) in [(0.03, 0.0), (0.06, 0.008)] {
            w.place_tool_tip(w.hover_pose(hover, [dx, 0.0], 0.3))
                .unwrap();
            let mut f = Box::new(DepthFrame::empty(CameraId::Wrist, 1, 1).unwrap());
            w.render(CameraId::Wrist, &mut f);
            frames.push(f);
        }
    }
    let mount = CameraMount::from_urdf(
        &root.join("sim/assets/xmate7.urdf"),
        "wrist_camera",
        "tool_tip",
    )
    .unwrap();
    let mut est = WristGeometry::new(mount, GeometryConfig::default());
    ARMED.with(|a| a.set(true));
    let mut heads = 0;
    for _ in 0..3 {
        for f in &frames {
            // What the process does with every frame.
            let out = belief_for_frame(f, &mut est);
            heads += usize::from(out.belief.flags & belief_flags::NO_BOLT == 0);
        }
    }
    ARMED.with(|a| a.set(false));
    let n = ALLOCATIONS.with(Cell::get);
    assert_eq!(n, 0, "{n} allocations in {} estimates", 3 * frames.len());
    assert!(heads >= 12, "{heads} heads found");
}

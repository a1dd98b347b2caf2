//! Stepping (auto-resets included) allocates nothing once warmed up.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use agir_core::VecEnv;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn vector_steps_and_resets_do_not_allocate() {
    for id in [
        "MiniGrid-DoorKey-8x8-v0",
        "MiniGrid-MultiRoom-N7-S4-v0",
        "MiniGrid-KeyCorridorS4R3-v0",
        "MiniGrid-ObstructedMaze-Full-v1",
    ] {
        let envs = (0..4).map(|_| agir_grid::make(id).unwrap()).collect();
        let mut v = VecEnv::new(envs).unwrap();
        v.reset(0);
        let mut t = 0u32;
        let mut run = |v: &mut VecEnv<agir_grid::GridEnv>, n: u32| {
            let mut resets = 0;
            for _ in 0..n {
                t = t.wrapping_mul(1_103_515_245).wrapping_add(12345);
                let a = [(t >> 16) % 7, (t >> 18) % 7, (t >> 20) % 7, (t >> 22) % 7];
                v.step(&a).unwrap();
                resets += v
                    .terminated()
                    .iter()
                    .zip(v.truncated())
                    .filter(|(a, b)| **a || **b)
                    .count();
            }
            resets
        };
        // Warm-up: buffers reach their final capacity (e.g. the longest mission string).
        run(&mut v, 20_000);
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        let resets = run(&mut v, 20_000);
        let allocated = ALLOCATIONS.load(Ordering::Relaxed) - before;
        assert!(resets > 0, "{id}: resets happened during measurement");
        assert_eq!(
            allocated, 0,
            "{id}: {allocated} allocations in 20k steps and {resets} resets"
        );
    }
}

//! Criterion benchmarks of the grid world: one step (dynamics + observation), one observation
//! alone, one reset (generation + observation), for the workloads of the speed goal.

use std::hint::black_box;

use agir_core::Env;
use agir_grid::world::GridAction;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};

const ENVS: [&str; 5] = [
    "MiniGrid-DoorKey-8x8-v0",
    "MiniGrid-MultiRoom-N7-S4-v0",
    "MiniGrid-MultiRoom-N12-S10-v0",
    "MiniGrid-KeyCorridorS4R3-v0",
    "MiniGrid-ObstructedMaze-2Dlh-v0",
];

fn step(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    for id in ENVS {
        let mut env = agir_grid::make(id).unwrap();
        let mut obs = [0u8; 147];
        env.reset(0, &mut obs);
        let mut t = 0u32;
        let mut seed = 0;
        g.bench_function(id, |b| {
            b.iter(|| {
                t = t.wrapping_mul(1_103_515_245).wrapping_add(12345);
                let st = env.step(&((t >> 16) % 7), &mut obs).unwrap();
                if st.done() {
                    seed += 1;
                    env.reset(seed, &mut obs);
                }
                black_box(&obs);
            })
        });
    }
    g.finish();
}

fn observe(c: &mut Criterion) {
    let mut g = c.benchmark_group("observe");
    for id in ENVS {
        let mut env = agir_grid::make(id).unwrap();
        let mut obs = [0u8; 147];
        env.reset(0, &mut obs);
        // Face the open part of the level rather than a wall.
        env.step_action(GridAction::Left, &mut obs);
        g.bench_function(id, |b| b.iter(|| env.observe(black_box(&mut obs))));
    }
    g.finish();
}

fn reset(c: &mut Criterion) {
    let mut g = c.benchmark_group("reset");
    for id in ENVS {
        let mut env = agir_grid::make(id).unwrap();
        let mut obs = [0u8; 147];
        let mut seed = 0u64;
        g.bench_function(id, |b| {
            b.iter_batched(
                || {
                    seed += 1;
                    seed
                },
                |s| env.reset(s, black_box(&mut obs)),
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, step, observe, reset);
criterion_main!(benches);

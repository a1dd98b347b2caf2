#!/usr/bin/env python3
"""Steps per second of agir's environments from Python against MiniGrid's, in one run.

Workloads (uniform random actions, episodes reset as they end):
  - one environment through `gymnasium.make` (agir/ID against ID);
  - vectors of 16 and 256: agir's native vector (`make_vec(..., "vector_entry_point")`)
    against Gymnasium's SyncVectorEnv and AsyncVectorEnv over MiniGrid.
Prints one line per workload with both speeds and the ratio. Needs agir (pip install
./crates/agir-py) and minigrid in the same environment.

    python scripts/python/bench_envs.py --env MiniGrid-DoorKey-8x8-v0 --seconds 3
"""

import argparse
import os
import time

import gymnasium as gym
import minigrid  # noqa: F401  (registers MiniGrid's ids)
import numpy as np

import agir  # noqa: F401  (registers agir/...)


def single(env_id, seconds):
    env = gym.make(env_id)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.integers(0, 7, 1 << 16).tolist()
    steps, start = 0, time.perf_counter()
    while True:
        for a in actions[: 1 << 12]:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        steps += 1 << 12
        if time.perf_counter() - start > seconds:
            return steps / (time.perf_counter() - start)


def vector(make, n, seconds):
    envs = make(n)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    batches = [rng.integers(0, 7, n) for _ in range(64)]
    steps, start = 0, time.perf_counter()
    try:
        while True:
            for a in batches:
                envs.step(a)
            steps += 64 * n
            if time.perf_counter() - start > seconds:
                return steps / (time.perf_counter() - start)
    finally:
        envs.close()


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="MiniGrid-DoorKey-8x8-v0")
    p.add_argument("--seconds", type=float, default=3.0)
    p.add_argument("--sizes", default="16,256")
    args = p.parse_args()
    print(f"# {args.env}, {os.cpu_count()} cores, {args.seconds:.0f} s per measurement")
    theirs = single(args.env, args.seconds)
    ours = single(f"agir/{args.env}", args.seconds)
    print(f"single      agir {ours:12,.0f} steps/s   minigrid {theirs:10,.0f}   ratio {ours / theirs:7.1f}x")
    for n in [int(s) for s in args.sizes.split(",")]:
        ours = vector(
            lambda k: gym.make_vec(f"agir/{args.env}", num_envs=k, vectorization_mode="vector_entry_point"),
            n,
            args.seconds,
        )
        sync = vector(
            lambda k: gym.make_vec(args.env, num_envs=k, vectorization_mode="sync"), n, args.seconds
        )
        asyn = vector(
            lambda k: gym.make_vec(
                args.env, num_envs=k, vectorization_mode="async",
                # MiniGrid's MissionSpace has no shared-memory layout.
                vector_kwargs={"shared_memory": False},
            ),
            n,
            args.seconds,
        )
        best = max(sync, asyn)
        print(
            f"vector {n:4d} agir {ours:12,.0f} steps/s   sync {sync:10,.0f}   async {asyn:10,.0f}"
            f"   ratio {ours / best:7.1f}x (against the faster)"
        )


if __name__ == "__main__":
    main()

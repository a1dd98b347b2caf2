#!/usr/bin/env python3
"""Throughput benchmark of the Python MiniGrid reference, same workload as `agir bench envs`.

Workload per env id: uniform random policy over the 7 actions (seeded numpy Generator),
the observation computed on every step (plain env.step), reset on terminated or truncated
(resets are inside the timed window), timed for --seconds of wall clock after a warm-up.

Modes:
  single  one gymnasium.make(id) env stepped in a loop
  vec16   gymnasium.vector.SyncVectorEnv of 16 copies on one thread (same-step autoreset),
          counted as 16 steps per vector step

Usage (inside the venv made by scripts/bench-vs-minigrid.sh):
  python scripts/bench_minigrid.py [--env ID ...] [--seconds 5] [--json]
  python scripts/bench_minigrid.py --resets 20 --env MiniGrid-MultiRoom-N12-S10-v0
Output with --json: one object per line,
  {"env", "mode", "steps_per_sec", "resets_per_sec"}  or  {"env", "mean_reset_ms"}.
"""
import argparse
import json
import time

import gymnasium as gym
import minigrid  # noqa: F401  (registers the MiniGrid-* ids)
import numpy as np

DEFAULT_ENVS = [
    "MiniGrid-MultiRoom-N7-S4-v0",
    "MiniGrid-KeyCorridorS4R3-v0",
    "MiniGrid-ObstructedMaze-2Dlh-v0",
    "MiniGrid-DoorKey-8x8-v0",
]
# MultiRoom sizes that minigrid does not register itself: (min rooms, max rooms, max room size).
EXTRA_MULTIROOM = {"N7-S4": (7, 7, 4), "N12-S10": (12, 12, 10), "N4-S6": (4, 4, 6)}
N_ACTIONS = 7
WARMUP_S = 0.5
SEED = 0


def register_extra():
    for name, (lo, hi, size) in EXTRA_MULTIROOM.items():
        env_id = f"MiniGrid-MultiRoom-{name}-v0"
        if env_id not in gym.registry:
            gym.register(env_id, entry_point="minigrid.envs:MultiRoomEnv",
                         kwargs={"minNumRooms": lo, "maxNumRooms": hi, "maxRoomSize": size})


def run_single(env_id, seconds):
    env = gym.make(env_id)
    rng = np.random.default_rng(SEED)
    env.reset(seed=SEED)

    def loop(duration):
        steps = resets = 0
        start = time.perf_counter()
        end = start + duration
        while True:
            for a in rng.integers(0, N_ACTIONS, size=256).tolist():
                _, _, term, trunc, _ = env.step(a)
                steps += 1
                if term or trunc:
                    env.reset()
                    resets += 1
            now = time.perf_counter()
            if now >= end:
                return steps, resets, now - start

    loop(WARMUP_S)
    steps, resets, elapsed = loop(seconds)
    env.close()
    return steps / elapsed, resets / elapsed


def run_vec16(env_id, seconds, n=16):
    envs = gym.vector.SyncVectorEnv([lambda: gym.make(env_id) for _ in range(n)],
                                    autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    rng = np.random.default_rng(SEED)
    envs.reset(seed=SEED)

    def loop(duration):
        steps = resets = 0
        start = time.perf_counter()
        end = start + duration
        while True:
            for _ in range(16):
                _, _, term, trunc, _ = envs.step(rng.integers(0, N_ACTIONS, size=n))
                steps += n
                resets += int(np.count_nonzero(term | trunc))
            now = time.perf_counter()
            if now >= end:
                return steps, resets, now - start

    loop(WARMUP_S)
    steps, resets, elapsed = loop(seconds)
    envs.close()
    return steps / elapsed, resets / elapsed


def mean_reset_ms(env_id, n):
    env = gym.make(env_id)
    env.reset(seed=SEED)  # warm-up
    start = time.perf_counter()
    for i in range(n):
        env.reset(seed=SEED + 1 + i)
    env.close()
    return (time.perf_counter() - start) / n * 1e3


def emit(record, as_json):
    if as_json:
        print(json.dumps(record), flush=True)
    else:
        print("  ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                        for k, v in record.items()), flush=True)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", action="append", help="env id (repeatable); default: the 4 bench envs")
    p.add_argument("--seconds", type=float, default=5.0, help="timed seconds per env and mode")
    p.add_argument("--json", action="store_true", help="one JSON object per line")
    p.add_argument("--resets", type=int, metavar="N", help="instead: mean reset time over N resets")
    args = p.parse_args()
    register_extra()
    env_ids = args.env or DEFAULT_ENVS

    if args.resets:
        for env_id in env_ids:
            emit({"env": env_id, "mean_reset_ms": round(mean_reset_ms(env_id, args.resets), 3)},
                 args.json)
        return
    for env_id in env_ids:
        for mode, fn in (("single", run_single), ("vec16", run_vec16)):
            sps, rps = fn(env_id, args.seconds)
            emit({"env": env_id, "mode": mode, "steps_per_sec": round(sps, 1),
                  "resets_per_sec": round(rps, 2)}, args.json)


if __name__ == "__main__":
    main()

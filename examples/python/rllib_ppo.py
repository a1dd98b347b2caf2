#!/usr/bin/env python3
"""RLlib's PPO on an agir environment, through the Gymnasium registration.

The environment is `agir/MiniGrid-DoorKey-5x5-v0` behind MiniGrid's own `FlatObsWrapper`
(RLlib's default MLP encoder takes the flat vector, as float32). Prints one line per training iteration
(environment steps, mean episode return) and writes them as CSV to --log.

    pip install ./crates/agir-py "ray[rllib]" torch minigrid
    python examples/python/rllib_ppo.py --steps 400000 --log runs/rllib-doorkey5.csv
"""

import argparse
import csv
import os


def make_env(config):
    import gymnasium as gym
    import numpy as np
    from minigrid.wrappers import FlatObsWrapper

    import agir  # noqa: F401  (registers agir/... in every RLlib worker)

    flat = FlatObsWrapper(gym.make(config.get("id", "agir/MiniGrid-DoorKey-5x5-v0")))
    space = gym.spaces.Box(0.0, 255.0, flat.observation_space.shape, np.float32)
    # RLlib's torch encoders take float inputs.
    return gym.wrappers.TransformObservation(flat, lambda o: o.astype(np.float32), space)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="agir/MiniGrid-DoorKey-5x5-v0")
    p.add_argument("--steps", type=int, default=400_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--log", default="runs/rllib-doorkey5.csv")
    args = p.parse_args()

    import ray
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.tune.registry import register_env

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    register_env("agir", make_env)
    config = (
        PPOConfig()
        .environment("agir", env_config={"id": args.env})
        .env_runners(num_env_runners=1, num_envs_per_env_runner=8, rollout_fragment_length=128)
        .training(
            lr=3e-4,
            train_batch_size_per_learner=1024,
            minibatch_size=256,
            num_epochs=4,
            gamma=0.99,
            lambda_=0.95,
            entropy_coeff=0.01,
        )
        .debugging(seed=args.seed)
    )
    algo = config.build_algo()
    os.makedirs(os.path.dirname(args.log) or ".", exist_ok=True)
    with open(args.log, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["env_steps", "return_mean"])
        steps = 0
        while steps < args.steps:
            result = algo.train()
            steps = result["num_env_steps_sampled_lifetime"]
            ret = result["env_runners"].get("episode_return_mean", float("nan"))
            writer.writerow([steps, ret])
            f.flush()
            print(f"env steps {steps:>8} | return {ret:.3f}", flush=True)
    algo.stop()
    ray.shutdown()


if __name__ == "__main__":
    main()

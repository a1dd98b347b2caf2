#!/usr/bin/env python3
"""PPO on agir's native vector environment, in one file (in the manner of CleanRL's ppo.py).

Trains an actor-critic on MiniGrid-DoorKey-8x8 from the egocentric image, the 256 copies
stepped in Rust by `gymnasium.make_vec(..., vectorization_mode="vector_entry_point")`.
Hyper-parameters are rl-starter-files' for MiniGrid (lr 1e-3 Adam, 128 steps per copy,
4 epochs, GAE 0.95, clip 0.2, entropy 0.01) with more copies. Writes one CSV row per update
(frames, mean return and length of the episodes ended in it, frames/s) to --log.

    pip install ./crates/agir-py torch numpy
    python examples/python/ppo_doorkey.py --frames 2000000 --log runs/ppo-doorkey.csv

Needs torch (not a dependency of agir).
"""

import argparse
import csv
import os
import time

import gymnasium as gym
import numpy as np
import torch
import torch.nn as nn

import agir  # noqa: F401  (registers agir/...)


def layer(module, gain=np.sqrt(2)):
    nn.init.orthogonal_(module.weight, gain)
    nn.init.zeros_(module.bias)
    return module


class Agent(nn.Module):
    """rl-starter-files' MiniGrid network: three small convolutions on the 7x7x3 image, then an
    actor and a critic head."""

    def __init__(self, actions):
        super().__init__()
        self.body = nn.Sequential(
            nn.Conv2d(3, 16, 2), nn.ReLU(), nn.MaxPool2d(2),
            nn.Conv2d(16, 32, 2), nn.ReLU(),
            nn.Conv2d(32, 64, 2), nn.ReLU(),
            nn.Flatten(),
        )
        self.actor = nn.Sequential(layer(nn.Linear(64, 64)), nn.Tanh(), layer(nn.Linear(64, actions), 0.01))
        self.critic = nn.Sequential(layer(nn.Linear(64, 64)), nn.Tanh(), layer(nn.Linear(64, 1), 1.0))

    def forward(self, image):
        x = image.permute(0, 3, 1, 2).float()
        h = self.body(x)
        return torch.distributions.Categorical(logits=self.actor(h)), self.critic(h).squeeze(-1)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="MiniGrid-DoorKey-8x8-v0")
    p.add_argument("--frames", type=int, default=2_000_000)
    p.add_argument("--envs", type=int, default=64)
    p.add_argument("--steps", type=int, default=128)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--epochs", type=int, default=4)
    p.add_argument("--minibatch", type=int, default=1024)
    p.add_argument("--gamma", type=float, default=0.99)
    p.add_argument("--gae", type=float, default=0.95)
    p.add_argument("--clip", type=float, default=0.2)
    p.add_argument("--entropy", type=float, default=0.01)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=1, help="torch threads")
    p.add_argument("--log", default="runs/ppo-doorkey.csv")
    args = p.parse_args()
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(args.seed)

    envs = gym.make_vec(f"agir/{args.env}", num_envs=args.envs, vectorization_mode="vector_entry_point")
    agent = Agent(envs.single_action_space.n)
    optim = torch.optim.Adam(agent.parameters(), lr=args.lr, eps=1e-8)
    n, t_max = args.envs, args.steps
    obs_buf = torch.zeros((t_max, n, 7, 7, 3), dtype=torch.uint8)
    act_buf = torch.zeros((t_max, n), dtype=torch.long)
    logp_buf = torch.zeros((t_max, n))
    val_buf = torch.zeros((t_max, n))
    rew_buf = torch.zeros((t_max, n))
    done_buf = torch.zeros((t_max, n))  # the step ended its episode
    skip_buf = torch.zeros((t_max, n))  # next-step autoreset: the step only reset the copy

    obs, _ = envs.reset(seed=args.seed)
    image = torch.from_numpy(obs["image"])
    just_ended = np.zeros(n, dtype=bool)
    ep_return, ep_length = np.zeros(n), np.zeros(n, dtype=int)
    os.makedirs(os.path.dirname(args.log) or ".", exist_ok=True)
    log = open(args.log, "w", newline="")
    writer = csv.writer(log)
    writer.writerow(["frames", "return_mean", "length_mean", "episodes", "fps"])
    frames, start = 0, time.perf_counter()
    while frames < args.frames:
        returns, lengths = [], []
        for t in range(t_max):
            obs_buf[t] = image
            with torch.no_grad():
                dist, value = agent(image)
                action = dist.sample()
            act_buf[t], logp_buf[t], val_buf[t] = action, dist.log_prob(action), value
            skip_buf[t] = torch.from_numpy(just_ended.astype(np.float32))
            obs, reward, terminated, truncated, _ = envs.step(action.numpy())
            ended = terminated | truncated
            live = ~just_ended
            ep_return[live] += reward[live]
            ep_length[live] += 1
            for i in np.flatnonzero(ended):
                returns.append(ep_return[i])
                lengths.append(ep_length[i])
                ep_return[i], ep_length[i] = 0.0, 0
            rew_buf[t] = torch.from_numpy(reward.astype(np.float32))
            done_buf[t] = torch.from_numpy(ended.astype(np.float32))
            just_ended = ended
            image = torch.from_numpy(obs["image"])
        frames += n * t_max
        # GAE over the rollout; a reset-only step (skip) carries no transition.
        with torch.no_grad():
            _, next_value = agent(image)
        adv = torch.zeros((t_max, n))
        last = torch.zeros(n)
        for t in reversed(range(t_max)):
            nv = next_value if t == t_max - 1 else val_buf[t + 1]
            delta = rew_buf[t] + args.gamma * nv * (1 - done_buf[t]) - val_buf[t]
            last = delta + args.gamma * args.gae * (1 - done_buf[t]) * last
            last = last * (1 - skip_buf[t])
            adv[t] = last
        ret = adv + val_buf
        keep = skip_buf.reshape(-1) == 0
        b_obs = obs_buf.reshape(-1, 7, 7, 3)[keep]
        b_act, b_logp = act_buf.reshape(-1)[keep], logp_buf.reshape(-1)[keep]
        b_adv, b_ret = adv.reshape(-1)[keep], ret.reshape(-1)[keep]
        size = b_obs.shape[0]
        for _ in range(args.epochs):
            order = torch.from_numpy(rng.permutation(size))
            for k in range(0, size, args.minibatch):
                idx = order[k : k + args.minibatch]
                dist, value = agent(b_obs[idx])
                ratio = (dist.log_prob(b_act[idx]) - b_logp[idx]).exp()
                a = b_adv[idx]
                a = (a - a.mean()) / (a.std() + 1e-8)
                policy_loss = -torch.min(ratio * a, ratio.clamp(1 - args.clip, 1 + args.clip) * a).mean()
                value_loss = 0.5 * (value - b_ret[idx]).pow(2).mean()
                loss = policy_loss + 0.5 * value_loss - args.entropy * dist.entropy().mean()
                optim.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), 0.5)
                optim.step()
        fps = frames / (time.perf_counter() - start)
        row = [frames, np.mean(returns) if returns else "", np.mean(lengths) if lengths else "", len(returns), round(fps)]
        writer.writerow(row)
        log.flush()
        if (frames // (n * t_max)) % 10 == 0:
            print(f"frames {frames:>9} | return {row[1] if returns else float('nan'):.3f} | episodes {len(returns)} | {fps:,.0f} frames/s", flush=True)
    log.close()


if __name__ == "__main__":
    main()

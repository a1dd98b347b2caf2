#!/usr/bin/env python3
"""PyTorch reference for `agir bench dqn`: agir's DQN-F training loop (preset
experiments/dqn-f-grid.toml) on the Python MiniGrid-DoorKey-8x8-v0, on the CPU.

Same work as agir: image observation only, 3 stacked frames (reset frame repeated), converted
[k,7,7,3] uint8 [x][y][c] -> [3k,7,7] float (frame-major channels) / 10; QNetwork
conv(3k,16,2) ReLU maxpool 2 conv(16,32,2) ReLU conv(32,64,2) ReLU flatten Linear(64,256) ReLU
Linear(256,7), a target copy and a validity classifier of the same shape; RMSprop (alpha 0.99,
eps 1e-8) lr 5e-4 (Q) and 1e-3 with weight decay 1e-5 (classifier); per-tensor grad norm clip 10;
uniform replay of single frames (capacity 40000, stacks rebuilt at sampling, never across
episodes), batch 64, a learner step every 4 frames after 1000, target copy every 250 steps,
epsilon 1.0 -> 0.04 over 30000 frames, Double DQN, Huber; DQN-F frontier loss (weight 0.5,
margin 0.1, valid = sigmoid > 0.9) and class-balanced BCE on the taken action. MiniGrid gives
no rejection feedback, so rejected = 0 always, but both extra losses are computed every step.

  python scripts/bench_dqn_torch.py [--frames 20000] [--threads 1] [--seed 0] [--json]

frames_per_sec and grad_steps_per_sec: end to end over the frames after learning starts;
learner_step_ms: mean of 200 learner steps (sample + both forward/backward + optimiser steps)
timed separately after training.
"""
import argparse
import collections
import json
import time

import gymnasium as gym
import minigrid  # noqa: F401  (registers the MiniGrid-* ids)
import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

ENV_ID = "MiniGrid-DoorKey-8x8-v0"
K, VIEW, ACTIONS, HIDDEN = 3, 7, 7, 256
BUFFER, BATCH, GAMMA, LR = 40_000, 64, 0.99, 5e-4
EPS_START, EPS_END, EPS_DECAY = 1.0, 0.04, 30_000
LEARNING_STARTS, TRAIN_EVERY, TARGET_UPDATE, CLIP = 1_000, 4, 250, 10.0
FR_WEIGHT, FR_MARGIN, FR_THRESHOLD, CLF_LR, CLF_WD = 0.5, 0.1, 0.9, 1e-3, 1e-5
LEARNER_BENCH_STEPS = 200


def q_network():
    return nn.Sequential(
        nn.Conv2d(3 * K, 16, 2), nn.ReLU(), nn.MaxPool2d(2, 2),
        nn.Conv2d(16, 32, 2), nn.ReLU(), nn.Conv2d(32, 64, 2), nn.ReLU(), nn.Flatten(),
        nn.Linear(64, HIDDEN), nn.ReLU(), nn.Linear(HIDDEN, ACTIONS))


def grid_batch(stacks):
    """[B, k, 7, 7, 3] uint8 ([x][y][c]) -> [B, 3k, 7, 7] float32, channel f*3+c, scaled 1/10."""
    t = torch.from_numpy(stacks).permute(0, 1, 4, 2, 3).reshape(len(stacks), 3 * K, VIEW, VIEW)
    return t.float().mul_(0.1)


class Replay:
    """Ring of single frames: frame at position p in slot p % capacity with its index in its
    episode; the transition leaving p exists when p + 1 continues the episode, and its stack
    p-k+1..p is clamped to the episode's first frame and must still be in the ring."""

    def __init__(self, capacity, frame_shape, rng):
        self.cap, self.rng, self.written = capacity, rng, 0
        self.frames = np.zeros((capacity, *frame_shape), np.uint8)
        self.step = np.zeros(capacity, np.int64)
        self.actions = np.zeros(capacity, np.int64)
        self.rewards = np.zeros(capacity, np.float32)
        self.terminated = np.zeros(capacity, bool)
        self.rejected = np.zeros(capacity, bool)
        self.back = np.arange(K - 1, -1, -1)  # oldest frame first

    def _write(self, frame, step):
        s = self.written % self.cap
        self.frames[s], self.step[s] = frame, step
        self.actions[s], self.rewards[s], self.terminated[s], self.rejected[s] = 0, 0.0, False, False
        self.written += 1

    def start_episode(self, frame):
        self._write(frame, 0)

    def push(self, action, reward, terminated, rejected, next_frame):
        h = (self.written - 1) % self.cap
        self.actions[h], self.rewards[h] = action, reward
        self.terminated[h], self.rejected[h] = terminated, rejected
        self._write(next_frame, self.step[h] + 1)

    def _stacks(self, pos):
        back = np.minimum(self.back[None, :], self.step[pos % self.cap][:, None])
        return self.frames[(pos[:, None] - back) % self.cap]

    def sample(self, b):
        oldest = max(0, self.written - self.cap)
        pos = np.empty(b, np.int64)
        todo = np.arange(b)
        while len(todo):  # rejection sampling, as agir: almost always one round
            p = oldest + self.rng.integers(0, self.written - 1 - oldest, size=len(todo))
            ok = (self.step[(p + 1) % self.cap] != 0) & (
                p - np.minimum(K - 1, self.step[p % self.cap]) >= oldest)
            pos[todo[ok]] = p[ok]
            todo = todo[~ok]
        s = pos % self.cap
        disc = np.where(self.terminated[s], 0.0, GAMMA).astype(np.float32)
        return (self._stacks(pos), self._stacks(pos + 1), self.actions[s], self.rewards[s],
                disc, self.rejected[s].astype(np.float32))


class Agent:
    def __init__(self, rng):
        self.q, self.target, self.clf = q_network(), q_network(), q_network()
        self.target.load_state_dict(self.q.state_dict())
        rms = dict(alpha=0.99, eps=1e-8, momentum=0.0)
        self.q_opt = torch.optim.RMSprop(self.q.parameters(), lr=LR, **rms)
        self.c_opt = torch.optim.RMSprop(self.clf.parameters(), lr=CLF_LR, weight_decay=CLF_WD, **rms)
        self.replay = Replay(BUFFER, (VIEW, VIEW, 3), rng)
        self.rng, self.grad_steps = rng, 0

    def act(self, stack, eps):
        if self.rng.random() < eps:
            return int(self.rng.integers(ACTIONS))
        with torch.inference_mode():
            return int(self.q(grid_batch(stack[None])).argmax(1))

    @staticmethod
    def _clip_and_step(net, opt):
        for p in net.parameters():  # per tensor, like burn's GradientClippingConfig::Norm
            torch.nn.utils.clip_grad_norm_(p, CLIP)
        opt.step()

    def learn(self):
        obs, nxt, a, r, disc, rej_np = self.replay.sample(BATCH)
        x, xn = grid_batch(obs), grid_batch(nxt)
        a = torch.from_numpy(a)[:, None]
        rej = torch.from_numpy(rej_np)
        with torch.no_grad():  # Double DQN: argmax by the online net, value by the target
            best = self.q(xn).argmax(1, keepdim=True)
            nv = self.target(xn).gather(1, best).squeeze(1)
            tgt = torch.from_numpy(r) + torch.from_numpy(disc) * nv
        q_all = self.q(x)
        q_taken = q_all.gather(1, a).squeeze(1)
        td = F.huber_loss(q_taken, tgt, delta=1.0)
        stats = [td.item(), q_taken.detach().mean().item()]
        # DQN-F frontier loss: rejected Q at least margin below the smallest confidently valid Q.
        logits_all = self.clf(x)
        valid = torch.sigmoid(logits_all.detach()) > FR_THRESHOLD
        min_valid = q_all.masked_fill(~valid, 1e9).min(1).values
        fr = (F.relu(q_taken - min_valid + FR_MARGIN).pow(2) * rej).mean()
        loss = td + FR_WEIGHT * fr
        # Class-balanced BCE of the classifier on the taken action, label = 1 - rejected.
        n_rej = float(rej_np.sum())
        n_val = BATCH - n_rej
        w_rej = 0.5 * BATCH / n_rej if n_rej else 0.0
        w_val = 0.5 * BATCH / n_val if n_val else 0.0
        logits = logits_all.gather(1, a).squeeze(1)
        bce = (F.binary_cross_entropy_with_logits(logits, 1.0 - rej, reduction="none")
               * (rej * (w_rej - w_val) + w_val)).mean()
        stats += [fr.item(), bce.item()]
        self.c_opt.zero_grad()
        bce.backward()
        self._clip_and_step(self.clf, self.c_opt)
        self.q_opt.zero_grad()
        loss.backward()
        self._clip_and_step(self.q, self.q_opt)
        self.grad_steps += 1
        if self.grad_steps % TARGET_UPDATE == 0:
            self.target.load_state_dict(self.q.state_dict())
        return stats


def epsilon(frame):
    return EPS_END if frame >= EPS_DECAY else EPS_START + frame / EPS_DECAY * (EPS_END - EPS_START)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frames", type=int, default=20_000)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    if args.frames <= LEARNING_STARTS:
        ap.error(f"--frames must exceed the {LEARNING_STARTS} warm-up frames")
    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    env = gym.make(ENV_ID)
    agent = Agent(rng)

    episode = 0
    frame0 = env.reset(seed=args.seed * 1_000_003)[0]["image"]
    stack = collections.deque([frame0] * K, maxlen=K)
    agent.replay.start_episode(frame0)
    start = None
    for frame in range(1, args.frames + 1):
        if frame == LEARNING_STARTS + 1:
            start, steps0 = time.perf_counter(), agent.grad_steps
        a = agent.act(np.stack(stack), epsilon(frame - 1))
        obs, reward, terminated, truncated, _ = env.step(a)
        img = obs["image"]
        agent.replay.push(a, reward, terminated, False, img)
        stack.append(img)
        if terminated or truncated:
            episode += 1
            img = env.reset(seed=args.seed * 1_000_003 + episode)[0]["image"]
            stack = collections.deque([img] * K, maxlen=K)
            agent.replay.start_episode(img)
        if frame > LEARNING_STARTS and frame % TRAIN_EVERY == 0:
            agent.learn()
    elapsed = time.perf_counter() - start
    timed_frames, timed_steps = args.frames - LEARNING_STARTS, agent.grad_steps - steps0

    t = time.perf_counter()
    for _ in range(LEARNER_BENCH_STEPS):
        agent.learn()
    learner_ms = (time.perf_counter() - t) / LEARNER_BENCH_STEPS * 1e3

    row = {"impl": "pytorch", "env": ENV_ID, "frames_per_sec": timed_frames / elapsed,
           "grad_steps_per_sec": timed_steps / elapsed, "learner_step_ms": learner_ms,
           "threads": args.threads, "frames": args.frames, "episodes": episode,
           "torch": torch.__version__}
    if args.json:
        print(json.dumps(row))
    else:
        print(f"pytorch {torch.__version__} on {ENV_ID}, {args.threads} thread(s), "
              f"{args.frames} frames ({episode} episodes), {agent.grad_steps} grad steps")
        print(f"  end to end: {row['frames_per_sec']:,.0f} frames/s, "
              f"{row['grad_steps_per_sec']:,.1f} grad steps/s (after {LEARNING_STARTS} warm-up frames)")
        print(f"  learner step: {learner_ms:.3f} ms (mean of {LEARNER_BENCH_STEPS})")


if __name__ == "__main__":
    main()

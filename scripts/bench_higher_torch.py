#!/usr/bin/env python3
"""HIGhER's learner step in PyTorch: the goal-conditioned dueling double DQN of agir's
`higher` preset (conv 16->32->64->128 with kernel 2 and a max-pool, embedding 32 + GRU 128 +
linear 32 for the instruction, concatenation, dueling head 128), double-DQN targets, Huber loss
weighted by importance weights, RMSprop 1e-5 with each gradient element clamped to [-1, 1], on
random stacked 7x7x4 views and 10-token instructions.

    bench_higher_torch.py [--batch 128] [--steps 200] [--threads 1] [--json]

Prints the mean learner step in ms (after 20 warm-up steps)."""

import argparse
import json
import time

import torch
from torch import nn
from torch.nn import functional as F


class GoalNet(nn.Module):
    def __init__(self, channels=16, vocab=27, actions=4, hidden=128):
        super().__init__()
        self.conv1 = nn.Conv2d(channels, 32, 2)
        self.conv2 = nn.Conv2d(32, 64, 2)
        self.conv3 = nn.Conv2d(64, 128, 2)
        self.embedding = nn.Embedding(vocab, 32)
        self.gru = nn.GRU(32, 128, batch_first=True)
        self.project = nn.Linear(128, 32)
        self.value = nn.Sequential(nn.Linear(160, hidden), nn.ReLU(), nn.Linear(hidden, 1))
        self.advantage = nn.Sequential(nn.Linear(160, hidden), nn.ReLU(), nn.Linear(hidden, actions))

    def forward(self, views, tokens, lengths):
        x = F.relu(self.conv1(views))
        x = F.max_pool2d(x, 2)
        x = F.relu(self.conv2(x))
        x = F.relu(self.conv3(x)).flatten(1)
        out, _ = self.gru(self.embedding(tokens))
        h = out[torch.arange(out.shape[0]), lengths - 1]
        i = F.relu(self.project(h))
        f = torch.cat([x, i], 1)
        a = self.advantage(f)
        return self.value(f) + a - a.mean(1, keepdim=True)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--batch", type=int, default=128)
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    b = args.batch
    online, target = GoalNet(), GoalNet()
    target.load_state_dict(online.state_dict())
    opt = torch.optim.RMSprop(online.parameters(), lr=1e-5, alpha=0.99, eps=1e-8)

    def batch():
        views = torch.randint(0, 11, (b, 16, 7, 7)).float()
        tokens = torch.randint(1, 27, (b, 10))
        lengths = torch.randint(8, 11, (b,))
        return views, tokens, lengths

    def step():
        v, t, l = batch()
        nv, nt, nl = batch()
        actions = torch.randint(0, 4, (b, 1))
        rewards = torch.rand(b)
        discounts = torch.full((b,), 0.99)
        weights = torch.rand(b)
        with torch.no_grad():
            best = online(nv, nt, nl).argmax(1, keepdim=True)
            nextv = target(nv, nt, nl).gather(1, best).squeeze(1)
            y = rewards + discounts * nextv
        q = online(v, t, l).gather(1, actions).squeeze(1)
        loss = (F.huber_loss(q, y, reduction="none", delta=1.0) * weights).mean()
        opt.zero_grad()
        loss.backward()
        for prm in online.parameters():
            prm.grad.clamp_(-1.0, 1.0)
        opt.step()

    for _ in range(20):
        step()
    start = time.perf_counter()
    for _ in range(args.steps):
        step()
    ms = (time.perf_counter() - start) / args.steps * 1000
    out = {"impl": "torch", "batch": b, "threads": args.threads, "learner_ms": ms,
           "torch": torch.__version__}
    print(json.dumps(out) if args.json else f"torch learner step: {ms:.2f} ms (batch {b})")


if __name__ == "__main__":
    main()

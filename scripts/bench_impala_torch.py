#!/usr/bin/env python3
"""PyTorch reference for `agir bench impala`: IMPALA (Espeholt et al. 2018) training throughput
on the Python MiniGrid, on the CPU, doing the same work as agir's IMPALA with its defaults.

  python scripts/bench_impala_torch.py [--env MiniGrid-MultiRoom-N7-S4-v0] [--frames 200000]
      [--threads 2] [--width 128] [--envs 32] [--unroll 100] [--batch 32] [--seed 1] [--json]

The work, matching agir-learn's `impala` module (defaults of ImpalaConfig):
- Environments: N (`--envs`, 32) `gymnasium.make(env)` instances in a plain Python list (no
  vector-env subprocesses), stepped in a loop by ONE actor with ONE batched inference per step;
  env i's first reset uses seed `seed*1000+i`, later resets continue its own random stream; an
  episode that terminates or is truncated is reset at once (auto-reset). The observation is
  `obs["image"]`, 7x7x3 uint8 indexed [x][y][channel]; 7 discrete actions.
- Network (the RIDE / TorchBeast MiniGrid net, one LSTM layer as agir): float = uint8 * 0.1,
  permuted to [B, 3, 7, 7] ([c][x][y]); 3 x [Conv2d 3x3 stride 2 padding 1, 32 channels, ELU]
  (7 -> 4 -> 2 -> 1); flatten (32); Linear(32, W) ReLU; Linear(W, W) ReLU; LSTMCell(W, W) whose
  (h, c) is zeroed before an observation that starts an episode; policy Linear(W, 7) and value
  Linear(W, 1). W = `--width` (agir's CPU default 128; the papers 1024).
- Actor: unrolls of T (`--unroll`, 100) steps per environment: observations x_0..x_T (x_T is the
  next unroll's x_0), actions sampled from the softmax, rewards, done flags (terminated or
  truncated), the behaviour log-probabilities, the "episode starts at x_t" flags, and the LSTM
  state before x_0.
- Learner: one step per batch of B (`--batch`, 32) unrolls; with N = B = 32 one actor unroll is
  exactly one learner batch. It re-runs the network over the [T+1, B] observations (the torso on
  all (T+1)*B views at once, then the LSTM step by step from the stored initial state, with the
  resets), computes V-trace (rho-bar = c-bar = 1, discount 0.99, zero discount after a done step,
  bootstrap from V(x_T), rewards clipped to [-1, 1]) and takes one gradient step on
      loss = pg + 0.5 * baseline - 5e-4 * entropy
  with TorchBeast-style sums over time and batch: pg = -sum rho_t A_t log pi(a_t|x_t),
  baseline = 0.5 * sum (v_t - V(x_t))^2, entropy = -sum_t sum_a pi log pi. RMSprop (lr 1e-4,
  alpha 0.99, eps 1e-5, no momentum), global gradient-norm clipping at 40.
  Not implemented: the linear learning-rate decay to 0 (agir's and TorchBeast's schedule); it
  changes no timing, only the value of one scalar per step.
- Synchronous: actor unroll, then learner step, in turn, on one Python process (agir's
  `actors = 0` mode; with one actor and one learner on a 2-core machine this is what a user can
  run: TorchBeast's design of many actor processes plus a learner needs more cores than that).
  The policy that acts is therefore always the current one (no policy lag).

What is measured (all after a warm-up of ONE batch that is run in addition to --frames and
excluded: it pays for the first allocations and the first resets):
- sps: end-to-end environment frames per second over the timed batches (actor + learner);
  --frames is rounded up to whole batches of T * N frames.
- learner_ms: the mean wall time of a learner step (building the batch tensors, forward over
  the [T+1, B] batch, V-trace, backward, clipping, optimiser step).
- actor_env_s: the mean seconds per unroll spent stepping the environments (resets included)
  and filling the unroll buffers; actor_inference_s: the mean seconds per unroll in the batched
  policy inference, action sampling included (one batched torch op here; agir samples per
  environment and counts it under environment time, a small part either way).
--json prints one JSON line with these and the settings; otherwise a readable summary.
"""
import argparse
import importlib.metadata
import json
import math
import time

import gymnasium as gym
import minigrid  # noqa: F401  (registers the MiniGrid-* ids)
import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

ACTIONS, VIEW, FILTERS = 7, 7, 32
DISCOUNT, BASELINE_COST, ENTROPY_COST = 0.99, 0.5, 5e-4
LR, RMS_ALPHA, RMS_EPS, GRAD_CLIP = 1e-4, 0.99, 1e-5, 40.0
RHO_BAR = C_BAR = 1.0
# MultiRoom sizes that minigrid does not register itself: (min rooms, max rooms, max room size),
# as scripts/bench_minigrid.py registers them.
EXTRA_MULTIROOM = {"N7-S4": (7, 7, 4), "N12-S10": (12, 12, 10), "N4-S6": (4, 4, 6)}


def register_extra_envs():
    for name, (lo, hi, size) in EXTRA_MULTIROOM.items():
        env_id = f"MiniGrid-MultiRoom-{name}-v0"
        if env_id not in gym.registry:
            gym.register(env_id, entry_point="minigrid.envs:MultiRoomEnv",
                         kwargs={"minNumRooms": lo, "maxNumRooms": hi, "maxRoomSize": size})


class PolicyNet(nn.Module):
    """The MiniGrid actor-critic: conv torso, two FC layers, an LSTM cell, policy/value heads."""

    def __init__(self, width):
        super().__init__()
        layers, channels = [], 3
        for _ in range(3):
            layers += [nn.Conv2d(channels, FILTERS, 3, stride=2, padding=1), nn.ELU()]
            channels = FILTERS
        self.conv = nn.Sequential(*layers, nn.Flatten())
        side = VIEW
        for _ in range(3):
            side = (side + 1) // 2  # 7 -> 4 -> 2 -> 1
        self.fc = nn.Sequential(nn.Linear(FILTERS * side * side, width), nn.ReLU(),
                                nn.Linear(width, width), nn.ReLU())
        self.core = nn.LSTMCell(width, width)
        self.policy = nn.Linear(width, ACTIONS)
        self.baseline = nn.Linear(width, 1)
        self.width = width

    def zero_state(self, n):
        return torch.zeros(n, self.width), torch.zeros(n, self.width)

    def torso(self, obs_u8):
        """[n, 7, 7, 3] uint8 ([x][y][c]) -> [n, W] features."""
        x = obs_u8.permute(0, 3, 1, 2).float().mul_(0.1)  # [n, c, x, y], scaled 1/10
        return self.fc(self.conv(x))

    def core_step(self, x, state, reset):
        """One LSTM step; `reset` [n] bool zeroes a row's state before it."""
        keep = (~reset).float().unsqueeze(1)
        h, c = state
        return self.core(x, (h * keep, c * keep))

    def step(self, obs_u8, state, reset):
        """The actor's step for n environments: logits [n, A], values [n], next state."""
        h, c = self.core_step(self.torso(obs_u8), state, reset)
        return self.policy(h), self.baseline(h).squeeze(1), (h, c)

    def unroll(self, obs_u8, state, reset):
        """The learner's pass: obs [T+1, B, 7, 7, 3], reset [T+1, B], state before x_0.
        Logits [T+1, B, A] and values [T+1, B]."""
        steps, b = obs_u8.shape[:2]
        x = self.torso(obs_u8.reshape(steps * b, *obs_u8.shape[2:])).view(steps, b, -1)
        hs = []
        for t in range(steps):
            state = self.core_step(x[t], state, reset[t])
            hs.append(state[0])
        h = torch.stack(hs)
        return self.policy(h), self.baseline(h).squeeze(-1)


class Actor:
    """N environments stepped together with one batched inference per step."""

    def __init__(self, env_id, n, seed, net):
        self.envs = [gym.make(env_id) for _ in range(n)]
        self.obs = np.stack([e.reset(seed=seed * 1000 + i)[0]["image"]
                             for i, e in enumerate(self.envs)])
        self.reset = np.ones(n, dtype=bool)  # x_t starts an episode
        self.state = net.zero_state(n)
        self.returns = np.zeros(n)
        self.finished = []  # undiscounted returns of finished episodes
        self.env_s = self.inference_s = 0.0

    def unroll(self, net, t_len):
        n = len(self.envs)
        u = {
            "obs": np.empty((t_len + 1, n, VIEW, VIEW, 3), np.uint8),
            "reset": np.empty((t_len + 1, n), bool),
            "actions": np.empty((t_len, n), np.int64),
            "rewards": np.empty((t_len, n), np.float32),
            "done": np.empty((t_len, n), bool),
            "logp": np.empty((t_len, n), np.float32),
            "h0": self.state[0].clone(),
            "c0": self.state[1].clone(),
        }
        for t in range(t_len):
            clock = time.perf_counter()
            with torch.inference_mode():
                logits, _, self.state = net.step(torch.from_numpy(self.obs), self.state,
                                                 torch.from_numpy(self.reset))
                log_pi = F.log_softmax(logits, 1)
                a = torch.multinomial(log_pi.exp(), 1)
                logp = log_pi.gather(1, a).squeeze(1).numpy()
                a = a.squeeze(1).numpy()
            now = time.perf_counter()
            self.inference_s += now - clock
            clock = now
            u["obs"][t] = self.obs
            u["reset"][t] = self.reset
            u["actions"][t] = a
            u["logp"][t] = logp
            rewards, done = u["rewards"][t], u["done"][t]
            for i, env in enumerate(self.envs):
                obs, r, terminated, truncated, _ = env.step(int(a[i]))
                rewards[i] = r
                done[i] = d = terminated or truncated
                self.returns[i] += r
                if d:
                    self.finished.append(self.returns[i])
                    self.returns[i] = 0.0
                    obs = env.reset()[0]
                self.obs[i] = obs["image"]
                self.reset[i] = d
            self.env_s += time.perf_counter() - clock
        u["obs"][t_len] = self.obs
        u["reset"][t_len] = self.reset
        return u


@torch.no_grad()
def vtrace(log_rho, discounts, rewards, values, bootstrap):
    """V-trace targets vs and policy-gradient advantages, all [T, B] (time-major)."""
    ratio = log_rho.exp()
    rho, c = ratio.clamp(max=RHO_BAR), ratio.clamp(max=C_BAR)
    v_next = torch.cat([values[1:], bootstrap.unsqueeze(0)])
    deltas = rho * (rewards + discounts * v_next - values)
    acc = torch.zeros_like(bootstrap)  # vs_{t+1} - V(x_{t+1}), zero past the unroll
    corrections = torch.empty_like(values)
    for t in range(values.shape[0] - 1, -1, -1):
        acc = deltas[t] + discounts[t] * c[t] * acc
        corrections[t] = acc
    vs = values + corrections
    vs_next = torch.cat([vs[1:], bootstrap.unsqueeze(0)])
    pg_adv = rho * (rewards + discounts * vs_next - values)  # pg rho-bar = rho-bar
    return vs, pg_adv


class Learner:
    def __init__(self, net):
        self.net = net
        self.opt = torch.optim.RMSprop(net.parameters(), lr=LR, alpha=RMS_ALPHA, eps=RMS_EPS,
                                       momentum=0.0)

    def learn(self, u):
        """One gradient step on a batch (here one actor unroll of N = B environments)."""
        obs = torch.from_numpy(u["obs"])
        reset = torch.from_numpy(u["reset"])
        actions = torch.from_numpy(u["actions"])
        rewards = torch.from_numpy(u["rewards"]).clamp(-1.0, 1.0)
        discounts = (~torch.from_numpy(u["done"])).float() * DISCOUNT
        behaviour_logp = torch.from_numpy(u["logp"])
        t_len = actions.shape[0]

        logits, values = self.net.unroll(obs, (u["h0"], u["c0"]), reset)
        logits, bootstrap, values = logits[:t_len], values[t_len].detach(), values[:t_len]
        log_pi = F.log_softmax(logits, -1)
        log_pi_a = log_pi.gather(-1, actions.unsqueeze(-1)).squeeze(-1)
        vs, pg_adv = vtrace(log_pi_a.detach() - behaviour_logp, discounts, rewards,
                            values.detach(), bootstrap)

        pg = -(log_pi_a * pg_adv).sum()
        baseline = 0.5 * (vs - values).pow(2).sum()
        entropy = -(log_pi.exp() * log_pi).sum()
        loss = pg + BASELINE_COST * baseline - ENTROPY_COST * entropy
        self.opt.zero_grad()
        loss.backward()
        grad_norm = nn.utils.clip_grad_norm_(self.net.parameters(), GRAD_CLIP)
        self.opt.step()
        return {"loss": loss.item(), "pg": pg.item(), "baseline": baseline.item(),
                "entropy": entropy.item() / actions.numel(), "grad_norm": grad_norm.item()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--env", default="MiniGrid-MultiRoom-N7-S4-v0")
    ap.add_argument("--frames", type=int, default=200_000, help="timed frames (after warm-up)")
    ap.add_argument("--threads", type=int, default=2, help="torch.set_num_threads")
    ap.add_argument("--width", type=int, default=128)
    ap.add_argument("--envs", type=int, default=32)
    ap.add_argument("--unroll", type=int, default=100)
    ap.add_argument("--batch", type=int, default=32)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    if args.envs != args.batch:
        # One actor unroll of N environments is one learner batch only when N = B, as in agir's
        # default; other shapes would need a queue of unrolls, which this benchmark does not do.
        ap.error("--envs must equal --batch (one actor unroll is one learner batch)")
    if min(args.frames, args.width, args.envs, args.unroll, args.threads) <= 0:
        ap.error("--frames, --width, --envs, --unroll and --threads must be > 0")

    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    register_extra_envs()
    net = PolicyNet(args.width)
    learner = Learner(net)
    actor = Actor(args.env, args.envs, args.seed, net)
    per_batch = args.unroll * args.envs
    batches = math.ceil(args.frames / per_batch)

    def run_batch():
        u = actor.unroll(net, args.unroll)
        clock = time.perf_counter()
        stats = learner.learn(u)
        elapsed = time.perf_counter() - clock
        if not all(math.isfinite(v) for v in stats.values()):
            raise SystemExit(f"non-finite learner statistics: {stats}")
        return stats, elapsed

    run_batch()  # warm-up, not timed
    actor.env_s = actor.inference_s = 0.0
    episodes0 = len(actor.finished)
    learner_s = 0.0
    start = time.perf_counter()
    for _ in range(batches):
        stats, elapsed = run_batch()
        learner_s += elapsed
    total = time.perf_counter() - start

    timed_frames = batches * per_batch
    returns = actor.finished[episodes0:]
    row = {
        "impl": "torch", "env": args.env, "width": args.width, "threads": args.threads,
        "frames": timed_frames, "sps": timed_frames / total,
        "learner_ms": learner_s / batches * 1e3,
        "actor_env_s": actor.env_s / batches, "actor_inference_s": actor.inference_s / batches,
        "torch": torch.__version__, "minigrid": importlib.metadata.version("minigrid"),
        # Extras: the shape of the run and the last learner step, to check the run was sane.
        "envs": args.envs, "unroll": args.unroll, "batch": args.batch,
        "warmup_frames": per_batch, "seconds": total, "episodes": len(returns),
        "mean_return": float(np.mean(returns)) if returns else None,
        "loss": stats["loss"], "entropy": stats["entropy"], "grad_norm": stats["grad_norm"],
    }
    if args.json:
        print(json.dumps(row))
        return
    print(f"torch {torch.__version__} IMPALA on {args.env} (minigrid {row['minigrid']}), "
          f"width {args.width}, {args.threads} thread(s)")
    print(f"  {args.envs} envs x T={args.unroll} per batch; {batches} timed batches = "
          f"{timed_frames} frames in {total:.1f} s, after 1 warm-up batch ({per_batch} frames)")
    print(f"  end to end:   {row['sps']:,.0f} frames/s")
    print(f"  learner step: {row['learner_ms']:.1f} ms (mean of {batches}, "
          f"[T+1={args.unroll + 1}, B={args.batch}])")
    print(f"  actor unroll: {row['actor_env_s']:.3f} s environments + "
          f"{row['actor_inference_s']:.3f} s inference (mean per unroll)")
    mean_ret = f"{row['mean_return']:.3f}" if returns else "n/a"
    print(f"  {len(returns)} episodes finished (mean return {mean_ret}); last step: loss "
          f"{stats['loss']:.3f}, pg {stats['pg']:.3f}, baseline {stats['baseline']:.4f}, "
          f"entropy {stats['entropy']:.3f} nats/step, grad norm {stats['grad_norm']:.3f}")


if __name__ == "__main__":
    main()

"""RIDE's embedding, forward and inverse models in PyTorch, trained on transitions that agir
dumps, to compare the learning dynamics of agir's RIDE with the reference's settings.

The models are written from the RIDE paper's description and its code's documented behaviour
(Raileanu & Rocktaschel 2020; `models.py`, `losses.py`, `algos/ride.py` of
facebookresearch/impact-driven-exploration): a state embedding of three 3x3 stride-2
convolutions (32, 32, 128 channels, ELU) over the 7x7x3 view divided by 255; forward and
inverse models with one hidden layer of 256 (ReLU); orthogonal weights (ReLU's gain, 1 for
output layers), zero biases; losses summed over an unroll's steps and averaged over unrolls,
forward x 10 (the L2 norm of the error, no detach) and inverse x 0.1; one RMSprop per model
(lr 1e-4, alpha 0.99, eps 1e-5), each model clipped at a gradient norm of 40.

    DUMP=/tmp/ride-batches.json cargo test --workspace --lib ride_losses_on_multiroom -- --ignored
    python3 scripts/ride/inverse_reference.py /tmp/ride-batches.json [--steps 1500] [--fc 10]

Prints the inverse and forward losses and the mean impact ||phi(s') - phi(s)|| every 100
updates, the lines agir's diagnostic prints.
"""

import argparse
import json
import math

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F


def orthogonal(module, gain):
    nn.init.orthogonal_(module.weight.data, gain=gain)
    nn.init.constant_(module.bias.data, 0)
    return module


def embedding_net():
    g = nn.init.calculate_gain("relu")
    return nn.Sequential(
        orthogonal(nn.Conv2d(3, 32, 3, stride=2, padding=1), g),
        nn.ELU(),
        orthogonal(nn.Conv2d(32, 32, 3, stride=2, padding=1), g),
        nn.ELU(),
        orthogonal(nn.Conv2d(32, 128, 3, stride=2, padding=1), g),
        nn.ELU(),
    )


def head(inputs, outputs):
    g = nn.init.calculate_gain("relu")
    return nn.Sequential(
        orthogonal(nn.Linear(inputs, 256), g), nn.ReLU(), orthogonal(nn.Linear(256, outputs), 1.0)
    )


def embed(net, views):
    # [N, 7, 7, 3] u8 -> [N, 3, 7, 7] as RIDE's x.transpose(1, 3), scaled by 1/255.
    x = torch.from_numpy(views).float() / 255.0
    return net(x.transpose(1, 3)).flatten(1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("batches")
    ap.add_argument("--steps", type=int, default=1500)
    ap.add_argument("--fc", type=float, default=10.0)
    ap.add_argument("--ic", type=float, default=0.1)
    ap.add_argument("--lr", type=float, default=1e-4)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    torch.manual_seed(a.seed)
    torch.set_num_threads(1)
    data = json.load(open(a.batches))
    b_unrolls, t_len = data["unrolls"], data["len"]
    batches = []
    for b in data["batches"]:
        n = len(b["actions"])
        batches.append(
            (
                np.array(b["obs"], dtype=np.uint8).reshape(n, 7, 7, 3),
                np.array(b["next_obs"], dtype=np.uint8).reshape(n, 7, 7, 3),
                torch.tensor(b["actions"], dtype=torch.long),
            )
        )
    actions = 7
    phi, fwd, inv = embedding_net(), head(128 + actions, 128), head(256, actions)
    opts = [
        torch.optim.RMSprop(m.parameters(), lr=a.lr, alpha=0.99, eps=1e-5, momentum=0)
        for m in (phi, fwd, inv)
    ]
    for step in range(a.steps):
        obs, nxt, act = batches[step % len(batches)]
        now, after = embed(phi, obs), embed(phi, nxt)
        pred = fwd(torch.cat([now, F.one_hot(act, actions).float()], 1))
        # [T, B] as RIDE's losses: the dump's transitions are unroll after unroll.
        f_err = torch.norm(pred - after, dim=1, p=2).view(b_unrolls, t_len).t()
        i_err = F.nll_loss(F.log_softmax(inv(torch.cat([now, after], 1)), -1), act, reduction="none")
        i_err = i_err.view(b_unrolls, t_len).t()
        forward = torch.sum(torch.mean(f_err, dim=1))
        inverse = torch.sum(torch.mean(i_err, dim=1))
        loss = a.fc * forward + a.ic * inverse
        for o in opts:
            o.zero_grad()
        loss.backward()
        for m in (phi, fwd, inv):
            nn.utils.clip_grad_norm_(m.parameters(), 40.0)
        for o in opts:
            o.step()
        if step % 100 == 0:
            with torch.no_grad():
                o0, n0, _ = batches[0]
                impact = torch.norm(embed(phi, n0) - embed(phi, o0), dim=1).mean().item()
            print(
                f"{step} inverse {inverse.item() / t_len:.4f} forward {forward.item() / t_len:.5f} "
                f"impact {impact:.5f} (chance {math.log(actions):.4f})",
                flush=True,
            )


if __name__ == "__main__":
    main()

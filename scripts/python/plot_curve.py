#!/usr/bin/env python3
"""Draws a learning curve from a CSV with a step column and a return column (the examples'
logs): the return of each row and its running mean over --smooth rows.

    python scripts/python/plot_curve.py runs/ppo-doorkey/seed0.csv --x frames --y return_mean \
        --title "PPO on agir's vector env, DoorKey-8x8" --out docs/python-ppo-doorkey8x8.png
"""

import argparse
import csv

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("csv")
    p.add_argument("--x", default="frames")
    p.add_argument("--y", default="return_mean")
    p.add_argument("--smooth", type=int, default=5)
    p.add_argument("--title", default="")
    p.add_argument("--out", required=True)
    args = p.parse_args()
    xs, ys = [], []
    with open(args.csv) as f:
        for row in csv.DictReader(f):
            if row[args.y] not in ("", "nan"):
                xs.append(float(row[args.x]))
                ys.append(float(row[args.y]))
    smooth = [sum(ys[max(0, i - args.smooth + 1) : i + 1]) / len(ys[max(0, i - args.smooth + 1) : i + 1]) for i in range(len(ys))]
    fig, ax = plt.subplots(figsize=(6, 3.6), dpi=110)
    ax.plot(xs, ys, color="#9ecae1", linewidth=0.8, label="per update")
    ax.plot(xs, smooth, color="#08519c", linewidth=1.8, label=f"mean of {args.smooth}")
    ax.set_xlabel(args.x.replace("_", " "))
    ax.set_ylabel("episode return")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    ax.set_title(args.title, fontsize=10)
    fig.tight_layout()
    fig.savefig(args.out)


if __name__ == "__main__":
    main()

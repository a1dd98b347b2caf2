#!/usr/bin/env bash
# Compare agir's stepping throughput with the Python MiniGrid reference on the same workloads
# (random policy, observation every step, resets included; one env and 16 envs on one thread)
# for MultiRoom-N7-S4, KeyCorridorS4R3, ObstructedMaze-2Dlh and DoorKey-8x8.
#
#   scripts/bench-vs-minigrid.sh [--seconds S]     # S: timed seconds per env and mode (default 5)
#
# Creates .venv-bench (minigrid==3.2.0, gymnasium from PyPI) on first use, builds
# `cargo build --release -p agir`, runs `agir bench envs --json` and scripts/bench_minigrid.py,
# then prints a table with the agir/minigrid ratio.
set -euo pipefail

SECONDS_PER=5
while [[ $# -gt 0 ]]; do
    case "$1" in
        --seconds) SECONDS_PER="$2"; shift 2 ;;
        -h|--help) sed -n '2,10p' "$0"; exit 0 ;;
        *) echo "unknown argument: $1 (see --help)" >&2; exit 2 ;;
    esac
done

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
VENV="$ROOT/.venv-bench"
AGIR="${CARGO_TARGET_DIR:-$ROOT/target}/release/agir"

if [[ ! -x "$VENV/bin/python" ]]; then
    echo ">> creating $VENV" >&2
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install --quiet "minigrid==3.2.0" gymnasium
fi

echo ">> cargo build --release -p agir" >&2
cargo build --release -p agir

if ! "$AGIR" bench envs --help >/dev/null 2>&1; then
    echo "error: '$AGIR bench envs' is not available (the Rust side of this benchmark is not built in yet)" >&2
    exit 1
fi

OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT

echo ">> agir bench envs --seconds $SECONDS_PER" >&2
"$AGIR" bench envs --json --seconds "$SECONDS_PER" > "$OUT/agir.jsonl"

echo ">> scripts/bench_minigrid.py --seconds $SECONDS_PER" >&2
# OpenBLAS tuning variables set on this machine slow numpy down: drop them for Python only.
env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \
    "$VENV/bin/python" scripts/bench_minigrid.py --json --seconds "$SECONDS_PER" > "$OUT/minigrid.jsonl"

python3 - "$OUT/agir.jsonl" "$OUT/minigrid.jsonl" <<'EOF'
import json, sys

def load(path):
    rows = [json.loads(l) for l in open(path) if l.strip().startswith("{")]
    return {(r["env"], r["mode"]): r["steps_per_sec"] for r in rows}

agir, mg = load(sys.argv[1]), load(sys.argv[2])
print(f"\n{'env':34} {'mode':>6} {'agir steps/s':>14} {'minigrid steps/s':>17} {'ratio':>8}")
for key in list(agir) + [k for k in mg if k not in agir]:
    a, m = agir.get(key), mg.get(key)
    ratio = f"{a / m:7.1f}x" if a and m else "-"
    fmt = lambda v: f"{v:,.0f}" if v else "-"
    print(f"{key[0]:34} {key[1]:>6} {fmt(a):>14} {fmt(m):>17} {ratio:>8}")
print("\nReference figures (measured earlier on this machine kind, not in this run):")
print("  navix           MiniGrid-DoorKey-8x8, CPU, 1024 batched envs    ~91,000 steps/s")
print("  xland-minigrid  MiniGrid-DoorKey-8x8, CPU, 1024 batched envs  ~195,000 steps/s")
EOF

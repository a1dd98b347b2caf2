#!/usr/bin/env bash
# DQN-F training throughput, agir vs a PyTorch reference doing the same work: the DQN-F preset's
# network, batch, replay and losses on DoorKey-8x8 with 3 stacked frames (agir's grid world vs
# the Python MiniGrid), on the same number of CPU threads.
#
#   scripts/bench-dqn-vs-torch.sh [--frames N] [--threads T]   # defaults: 20000 frames, 1 thread
#
# Runs `agir bench dqn --json` (${CARGO_TARGET_DIR:-target}/release/agir, not built here) and
# scripts/bench_dqn_torch.py, then prints frames/s, grad steps/s and learner step ms side by side
# with two ratios: end to end (agir fps / torch fps) and learner (torch ms / agir ms).
# Creates .venv-bench (minigrid==3.2.0, gymnasium, torch from PyPI) on first use, adds torch to it.
set -euo pipefail

FRAMES=20000
THREADS=1
while [[ $# -gt 0 ]]; do
    case "$1" in
        --frames) FRAMES="$2"; shift 2 ;;
        --threads) THREADS="$2"; shift 2 ;;
        -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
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
if ! "$VENV/bin/python" -c "import torch" 2>/dev/null; then
    echo ">> installing torch into $VENV (PyPI wheel, a few minutes)" >&2
    "$VENV/bin/pip" install --quiet torch
fi

OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
: > "$OUT/agir.json"

if [[ -x "$AGIR" ]] && "$AGIR" bench dqn --help >/dev/null 2>&1; then
    echo ">> agir bench dqn --frames $FRAMES --threads $THREADS" >&2
    "$AGIR" bench dqn --frames "$FRAMES" --threads "$THREADS" --json > "$OUT/agir.json"
else
    echo "warning: '$AGIR bench dqn' is not available (build agir with 'cargo build --release -p agir';" \
         "the command may not exist yet): running the PyTorch side only" >&2
fi

echo ">> scripts/bench_dqn_torch.py --frames $FRAMES --threads $THREADS" >&2
# OpenBLAS tuning variables set on this machine slow numpy down: drop them for Python only.
env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \
    "$VENV/bin/python" scripts/bench_dqn_torch.py --frames "$FRAMES" --threads "$THREADS" --json \
    > "$OUT/torch.json"

python3 - "$OUT/agir.json" "$OUT/torch.json" <<'EOF'
import json, sys

def load(path):
    rows = [json.loads(l) for l in open(path) if l.strip().startswith("{")]
    return rows[-1] if rows else None

agir, torch = load(sys.argv[1]), load(sys.argv[2])
print(f"\n{'impl':8} {'env':26} {'threads':>7} {'frames/s':>10} {'grad steps/s':>13} {'learner ms':>11}")
for r in (agir, torch):
    if r:
        print(f"{r['impl']:8} {r['env']:26} {r['threads']:>7} {r['frames_per_sec']:>10,.0f} "
              f"{r['grad_steps_per_sec']:>13,.1f} {r['learner_step_ms']:>11.3f}")
if agir and torch:
    e2e = agir["frames_per_sec"] / torch["frames_per_sec"]
    learner = torch["learner_step_ms"] / agir["learner_step_ms"]
    print(f"\nend to end (agir fps / torch fps): {e2e:.2f}x   (goal >= 2x)")
    print(f"learner    (torch ms / agir ms):   {learner:.2f}x   (goal >= 1x)")
else:
    print("\nno agir result: ratios not computed")
EOF

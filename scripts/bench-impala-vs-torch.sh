#!/usr/bin/env bash
# IMPALA training throughput, agir vs a PyTorch reference doing the same work: the RIDE/TorchBeast
# MiniGrid net (LSTM of width W), 32 environments stepped by one actor with one batched
# inference per step, unrolls of T = 100, learner batches of B = 32, V-trace, RMSprop, on
# MultiRoom-N7-S4 (agir's grid world vs the Python MiniGrid), actor and learner in turn on one
# process, on the same number of CPU threads.
#
#   scripts/bench-impala-vs-torch.sh [--frames N] [--threads T] [--width W] [--actors A]
#   (--actors: agir's actor threads; 0 = actor and learner in turn, as the Python script)
#   # defaults: 200000 frames, 2 threads, width 128 (the papers' width is 1024)
#
# Runs `agir bench impala --json` (${CARGO_TARGET_DIR:-target}/release/agir, not built here) and
# scripts/bench_impala_torch.py, then prints frames/s, the learner step in ms and the actor's
# environment and inference seconds per unroll side by side, with two ratios: end to end
# (agir frames/s / torch frames/s) and learner (torch ms / agir ms).
# Creates .venv-bench (minigrid==3.2.0, gymnasium) on first use and adds torch to it (the CPU
# wheel where its index is reachable, else the plain PyPI wheel, ~5 GB with unused CUDA libraries).
# Timings are only meaningful on an otherwise idle machine: with T threads on T busy cores,
# torch's OpenMP threads wait on each other and a run can be several times slower.
set -euo pipefail

FRAMES=200000
THREADS=2
WIDTH=128
ACTORS=1
while [[ $# -gt 0 ]]; do
    case "$1" in
        --frames) FRAMES="$2"; shift 2 ;;
        --threads) THREADS="$2"; shift 2 ;;
        --width) WIDTH="$2"; shift 2 ;;
        --actors) ACTORS="$2"; shift 2 ;;
        -h|--help) sed -n '2,19p' "$0"; exit 0 ;;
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
    echo ">> installing torch into $VENV (CPU wheel if its index is reachable, else PyPI's)" >&2
    "$VENV/bin/pip" install --quiet --retries 0 --timeout 30 \
        --index-url https://download.pytorch.org/whl/cpu torch 2>/dev/null \
        || "$VENV/bin/pip" install --quiet torch
fi

OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
: > "$OUT/agir.json"

if [[ -x "$AGIR" ]] && "$AGIR" bench impala --help >/dev/null 2>&1; then
    echo ">> agir bench impala --frames $FRAMES --threads $THREADS --width $WIDTH --actors $ACTORS" >&2
    "$AGIR" bench impala --frames "$FRAMES" --threads "$THREADS" --width "$WIDTH" --actors "$ACTORS" --json \
        > "$OUT/agir.json"
else
    echo "warning: '$AGIR bench impala' is not available (build agir with" \
         "'cargo build --release -p agir'; the command may not exist yet): running the PyTorch" \
         "side only" >&2
fi

echo ">> scripts/bench_impala_torch.py --frames $FRAMES --threads $THREADS --width $WIDTH" >&2
# OpenBLAS tuning variables set on this machine slow numpy down: drop them for Python only.
env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \
    "$VENV/bin/python" scripts/bench_impala_torch.py --frames "$FRAMES" --threads "$THREADS" \
    --width "$WIDTH" --json > "$OUT/torch.json"

python3 - "$OUT/agir.json" "$OUT/torch.json" <<'EOF'
import json, sys

def load(path):
    rows = [json.loads(l) for l in open(path) if l.strip().startswith("{")]
    return rows[-1] if rows else None

def num(r, key, fmt):
    v = r.get(key)
    return format(v, fmt) if isinstance(v, (int, float)) else "-"

agir, torch = load(sys.argv[1]), load(sys.argv[2])
print(f"\n{'impl':6} {'env':28} {'width':>5} {'threads':>7} {'frames/s':>9} {'learner ms':>11} "
      f"{'actor env s':>12} {'actor inf s':>12}")
for r in (agir, torch):
    if r:
        print(f"{r.get('impl', '?'):6} {r.get('env', '?'):28} {r.get('width', '?'):>5} "
              f"{r.get('threads', '?'):>7} {num(r, 'sps', ',.0f'):>9} "
              f"{num(r, 'learner_ms', '.1f'):>11} {num(r, 'actor_env_s', '.3f'):>12} "
              f"{num(r, 'actor_inference_s', '.3f'):>12}")
print("(actor seconds: mean per unroll of 32 environments x 100 steps)")
if agir and torch:
    e2e = agir["sps"] / torch["sps"]
    learner = torch["learner_ms"] / agir["learner_ms"]
    print(f"\nend to end (agir frames/s / torch frames/s): {e2e:.2f}x")
    print(f"learner    (torch ms / agir ms):             {learner:.2f}x")
    for key in ("env", "width", "threads"):
        if key in agir and agir[key] != torch.get(key):
            print(f"warning: the two runs differ in {key}: agir {agir[key]}, torch {torch.get(key)}")
else:
    print("\nno agir result: ratios not computed")
EOF

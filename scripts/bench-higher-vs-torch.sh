#!/usr/bin/env bash
# HIGhER's learner step, agir vs PyTorch on the same network and batch: agir trains the
# `higher` preset acting at random (so acting costs nothing) for --frames steps with one
# gradient step each and reports gradient steps/s; scripts/bench_higher_torch.py times the same
# learner step (double-DQN targets, Huber x IS weights, RMSprop with clamped gradients).
#
#   scripts/bench-higher-vs-torch.sh [--frames N] [--batch B] [--threads T]   # 1500, 128, 1
#
# Uses ${CARGO_TARGET_DIR:-target}/release/agir (not built here) and .venv-bench's torch
# (installed from PyPI on first use). Prints both step times and the ratio torch / agir
# (above 1: agir is faster).
set -euo pipefail

FRAMES=1500
BATCH=128
THREADS=1
while [[ $# -gt 0 ]]; do
    case "$1" in
        --frames) FRAMES="$2"; shift 2 ;;
        --batch) BATCH="$2"; shift 2 ;;
        --threads) THREADS="$2"; shift 2 ;;
        -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
        *) echo "unknown argument: $1 (see --help)" >&2; exit 2 ;;
    esac
done

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
VENV="$ROOT/.venv-bench"
AGIR="${CARGO_TARGET_DIR:-$ROOT/target}/release/agir"
[[ -x "$AGIR" ]] || { echo "build agir first: cargo build --release -p agir" >&2; exit 1; }
if [[ ! -x "$VENV/bin/python" ]]; then
    python3 -m venv "$VENV"
fi
if ! "$VENV/bin/python" -c "import torch" 2>/dev/null; then
    echo ">> installing torch into $VENV (PyPI wheel, a few minutes)" >&2
    "$VENV/bin/pip" install --quiet torch numpy
fi

OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
echo ">> agir train higher: $FRAMES steps at batch $BATCH, acting at random" >&2
RAYON_NUM_THREADS="$THREADS" "$AGIR" train higher --out "$OUT/run" \
    --set total_frames="$FRAMES" --set batch_size="$BATCH" --set learning_starts="$BATCH" \
    --set eps_start=1.0 --set eps_end=1.0 --set eval_episodes=1 --set checkpoint_every=0 \
    > "$OUT/agir.txt" 2>/dev/null
echo ">> scripts/bench_higher_torch.py --batch $BATCH --threads $THREADS" >&2
env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE \
    "$VENV/bin/python" scripts/bench_higher_torch.py --batch "$BATCH" --threads "$THREADS" --json \
    > "$OUT/torch.json"
python3 - "$OUT/agir.txt" "$OUT/torch.json" "$FRAMES" <<'PY'
import json, sys
lines = dict(l.split(None, 1) for l in open(sys.argv[1]) if len(l.split(None, 1)) == 2)
frames, sps, grad = float(sys.argv[3]), float(lines["sps"]), float(lines["grad_steps"])
agir_ms = (frames / sps) / grad * 1000
torch = json.load(open(sys.argv[2]))
print(f"agir  learner step {agir_ms:8.2f} ms  (batch {torch['batch']}, acting and environment included)")
print(f"torch learner step {torch['learner_ms']:8.2f} ms  (torch {torch['torch']}, {torch['threads']} thread(s))")
print(f"ratio torch / agir: {torch['learner_ms'] / agir_ms:.2f}x")
PY

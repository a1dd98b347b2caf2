#!/usr/bin/env bash
# Compare agir's text-game stepping with the real TextWorld 1.7.0 on the same game, in the same
# run: a game made by `tw-make ARGS --seed S` (by default `custom --world-size 3 --nb-objects 7
# --quest-length 4`, the thesis' game size), random commands from the 46 verb-object actions,
# 100-step episodes, with the feedback, description and inventory texts and the admissible
# commands every step. TextWorld is measured twice: as asked for those infos only, and with the
# intermediate reward too (it then tracks the winning policy, as agir always does).
#
#   scripts/bench-text-vs-textworld.sh [--seconds S] [--seed N] [--tw-make 'ARGS']
#   e.g. --tw-make 'tw-coin_collector --level 150' (100 rooms)
#
# Creates .venv-textworld (textworld==1.7.0 from PyPI; jericho needs a C compiler) on first use,
# or uses $TEXTWORLD_VENV; builds `cargo build --release -p agir`; runs `agir bench text GAME.json
# --json` and scripts/bench_textworld.py on the game's .z8, then prints both rates and the ratio.
set -euo pipefail

SECS=5
SEED=1
TWMAKE="custom --world-size 3 --nb-objects 7 --quest-length 4"
while [[ $# -gt 0 ]]; do
    case "$1" in
        --seconds) SECS="$2"; shift 2 ;;
        --seed) SEED="$2"; shift 2 ;;
        --tw-make) TWMAKE="$2"; shift 2 ;;
        -h|--help) sed -n '2,14p' "$0"; exit 0 ;;
        *) echo "unknown argument: $1 (see --help)" >&2; exit 2 ;;
    esac
done

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
VENV="${TEXTWORLD_VENV:-$ROOT/.venv-textworld}"
AGIR="${CARGO_TARGET_DIR:-$ROOT/target}/release/agir"

if [[ ! -x "$VENV/bin/tw-make" ]]; then
    echo ">> creating $VENV" >&2
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install --quiet "textworld==1.7.0"
fi
cargo build --release -p agir >&2

WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
# shellcheck disable=SC2086
PATH="$VENV/bin:$PATH" PYTHONHASHSEED=0 tw-make $TWMAKE --seed "$SEED" --output "$WORK/game.z8" \
    -f --silent >&2
A="$("$AGIR" bench text "$WORK/game.json" --seconds "$SECS" --json)"
T="$("$VENV/bin/python" scripts/bench_textworld.py "$WORK/game.z8" "$WORK/game.json" --seconds "$SECS")"
P="$("$VENV/bin/python" scripts/bench_textworld.py "$WORK/game.z8" "$WORK/game.json" --seconds "$SECS" --policy)"
python3 - "$A" "$T" "$P" "$SEED" "$TWMAKE" <<'PY'
import json, sys
a, t, p = (json.loads(x) for x in sys.argv[1:4])
seed, twmake = sys.argv[4], sys.argv[5]
print(f"tw-make {twmake} --seed {seed}: "
      f"{a['commands']} commands, random policy, 100-step episodes, 1 thread")
print(f"{'':52}{'steps/s':>12}{'vs TextWorld':>14}{'vs TW + policy':>16}")
tw, twp = t["steps_per_sec"], p["steps_per_sec"]
print(f"{'TextWorld 1.7.0 (3 texts + admissible)':<52}{tw:>12.0f}{1.0:>13.1f}x{tw / twp:>15.1f}x")
print(f"{'TextWorld 1.7.0 (+ intermediate reward: policy)':<52}{twp:>12.0f}{twp / tw:>13.2f}x{1.0:>15.1f}x")
for key, label in [("text_steps_per_sec", "agir Session (3 texts + admissible + policy)"),
                   ("env_steps_per_sec", "agir TextEnv (token observations + policy)")]:
    print(f"{label:<52}{a[key]:>12.0f}{a[key] / tw:>13.0f}x{a[key] / twp:>15.0f}x")
PY

#!/usr/bin/env bash
# Records TextWorld conformance traces for agir-text: makes a virtual environment with
# textworld 1.7.0 (jericho is built from source: a C compiler is needed), then runs
# scripts/record_textworld_traces.py for the seeds given, with any tw-make command line.
#
#   scripts/record-textworld-traces.sh [--out DIR] [--tw-make 'ARGS'] [--steps N] [--prefix P]
#                                      [--end win|lose] [--no-probes] SEED...
#   agir conformance textworld DIR
#
# e.g. --tw-make 'custom --world-size 8 --nb-objects 20 --quest-length 10 --nb-parallel-quests 2'
#      --tw-make 'tw-simple --rewards dense --goal detailed' --end lose
# (ARGS are tw-make's arguments before --seed; the default is the thesis' games,
# 'custom --world-size 3 --nb-objects 7 --quest-length 4'.)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="${TEXTWORLD_VENV:-$root/.venv-textworld}"
out="$root/runs/textworld-traces"
if [[ "${1:-}" == "--out" ]]; then out="$2"; shift 2; fi
if [[ $# -eq 0 ]]; then
  echo "usage: $0 [--out DIR] [--tw-make 'ARGS'] [--steps N] [--prefix P] [--end win|lose] [--no-probes] SEED..." >&2
  exit 2
fi
if [[ ! -x "$venv/bin/tw-make" ]]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet textworld==1.7.0
fi
PYTHONHASHSEED=0 PATH="$venv/bin:$PATH" "$venv/bin/python" "$root/scripts/record_textworld_traces.py" --out "$out" "$@"
echo "traces in $out; replay with: agir conformance textworld $out" >&2

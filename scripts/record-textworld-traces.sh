#!/usr/bin/env bash
# Records TextWorld conformance traces for agir-text: makes a virtual environment with
# textworld 1.7.0 (jericho is built from source: a C compiler is needed), then runs
# scripts/record_textworld_traces.py for the seeds given.
#
#   scripts/record-textworld-traces.sh [--out DIR] SEED...
#   agir conformance textworld DIR
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="${TEXTWORLD_VENV:-$root/.venv-textworld}"
out="$root/runs/textworld-traces"
if [[ "${1:-}" == "--out" ]]; then out="$2"; shift 2; fi
if [[ $# -eq 0 ]]; then echo "usage: $0 [--out DIR] SEED..." >&2; exit 2; fi
if [[ ! -x "$venv/bin/tw-make" ]]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet textworld==1.7.0
fi
PATH="$venv/bin:$PATH" "$venv/bin/python" "$root/scripts/record_textworld_traces.py" --out "$out" "$@"
echo "traces in $out; replay with: agir conformance textworld $out" >&2

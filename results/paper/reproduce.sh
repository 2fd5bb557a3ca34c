#!/usr/bin/env bash
# The committed paper campaign (results/paper/README.md says what was run and why): 5 seeds of
# IL-TD3, TD3 and DDPG on task 1 and task 2 at the configs/paper presets with one critic update
# per env step, evaluated with the PID on the six paper scenarios; then the report and the
# committed copy. Resumable: run it again after an interruption (finished runs are skipped).
set -euo pipefail
cd "$(dirname "$0")/../.."
UUVRL="${UUVRL:-.venv/bin/uuvrl}"
OUT="${OUT:-out/reproduce}"
start=$(date +%s)
"$UUVRL" reproduce --set algo.updates_per_step=1 --out "$OUT"
echo "campaign wall time: $(( $(date +%s) - start )) s"
"$UUVRL" report "$OUT" --export results/paper

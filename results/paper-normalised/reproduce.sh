#!/usr/bin/env bash
# The paper campaign at the other reward reading (issue 17, item 3): as results/paper/reproduce.sh
# (5 seeds of IL-TD3, TD3 and DDPG on task 1 and task 2 at the configs/paper presets, one critic
# update per env step) with F normalised to [-1, 1] in eq. 27/30, evaluated with the paper's PID
# (the claims compare the learners with the PID only). Resumable: run it again after an
# interruption. Then results/readings/compare.md compares the two readings.
set -euo pipefail
cd "$(dirname "$0")/../.."
UUVRL="${UUVRL:-.venv/bin/uuvrl}"
OUT="${OUT:-runs/reproduce-normalised}"
# The runs committed here (finished ones only, as exported) join OUT without overwriting what it
# holds: they are skipped and only the rest train, so the campaign carries on across machines.
if [ -d results/paper-normalised/runs ]; then
    mkdir -p "$OUT/runs" && cp -rn results/paper-normalised/runs/. "$OUT/runs/"
fi
start=$(date +%s)
"$UUVRL" reproduce --set algo.updates_per_step=1 --set env.task_params.thrust_unit=normalised \
    --algorithms il-td3 td3 ddpg --baselines pid --workers 2 --out "$OUT"
echo "campaign wall time: $(( $(date +%s) - start )) s"
"$UUVRL" report "$OUT" --export results/paper-normalised
python results/readings/compare.py "F in N" results/paper "F normalised" results/paper-normalised \
    results/readings/compare.md

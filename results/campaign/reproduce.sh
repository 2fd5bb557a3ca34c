#!/usr/bin/env bash
# Issue 17, item 6: the paper campaign rerun with the recommended learner beside the paper's three.
# 5 seeds of IL-TD3, TD3 and DDPG (the configs/paper presets, one critic update per env step, as
# results/paper) and of residual TD3 (its presets configs/residual/task1-residual-td3-abs.yaml
# and task2-residual-td3.yaml, which already make one update per step), both tasks, at the
# reading docs/envs.md chose (F in newtons, the task default; the residual task-1 preset keeps its
# own reward settings), evaluated with the paper's PID. Every run's actor is exported.
# Resumable: the finished runs committed here join OUT and are skipped (across machines); a seed
# batch that was interrupted goes on from its last checkpoint in OUT/batches (same machine, or
# OUT copied along). Then the report is exported here.
set -euo pipefail
cd "$(dirname "$0")/../.."
UUVRL="${UUVRL:-.venv/bin/uuvrl}"
OUT="${OUT:-runs/campaign}"
if [ -d results/campaign/runs ]; then
    mkdir -p "$OUT/runs" && cp -rn results/campaign/runs/. "$OUT/runs/"
fi
start=$(date +%s)
"$UUVRL" reproduce --set algo.updates_per_step=1 --algorithms il-td3 td3 ddpg residual-td3 \
    --baselines pid --workers 2 --out "$OUT" "$@"
echo "campaign wall time: $(( $(date +%s) - start )) s"
"$UUVRL" report "$OUT" --export results/campaign

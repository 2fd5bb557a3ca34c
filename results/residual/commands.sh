#!/usr/bin/env bash
# Residual TD3 on the paper's PID (issue 17): train 3 seeds of a task's preset as one batch on
# the env's random starts, evaluate each seed against the PID on the task's three scenarios,
# copy the small files here and summarise. Usage: results/residual/commands.sh task1|task2
# (from the repository root, PYTHONPATH=src or uuvrl installed). The runs stay in $OUT.
# Variants: NAME=task1-x results/residual/commands.sh task1 --set algo.exploration_noise=0.1
set -euo pipefail
TASK=${1:-task1}
shift || true
OUT=${OUT:-runs/residual}
HERE=results/residual
NAME=${NAME:-$TASK}
nice -n 5 python -m uuvrl train "configs/residual/$TASK-residual-td3.yaml" \
    --set train.n_seeds=3 --set train.progress_bar=false "$@" --out "$OUT/$NAME"
for s in 0 1 2; do
  mkdir -p "$HERE/$NAME/seed-$s"
  cp "$OUT/$NAME/seed-$s/"{actor.onnx,policy.json,config.yaml,progress.csv} "$HERE/$NAME/seed-$s/"
  for sc in normal current fault; do
    nice -n 5 python -m uuvrl evaluate --controller "$OUT/$NAME/seed-$s" --scenario "$TASK-$sc" \
        --compare pid --out "$OUT/$NAME-eval/seed-$s/$TASK-$sc" > /dev/null
    cp "$OUT/$NAME-eval/seed-$s/$TASK-$sc/metrics.json" "$HERE/$NAME/seed-$s/metrics-$TASK-$sc.json"
  done
done
python "$HERE/summarise.py" "$HERE" "$NAME" "$OUT/$NAME-eval"

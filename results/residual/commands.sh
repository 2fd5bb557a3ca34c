#!/usr/bin/env bash
# Residual TD3 on the paper's PID (issue 17): train SEEDS (default 3) seeds of a task's preset as
# one batch on the env's random starts, evaluate each seed against the PID on the task's three
# scenarios and on 16 held-out random episodes (generalisation.py), copy the small files here and
# summarise. Usage: [SEEDS=5] results/residual/commands.sh task1|task2
# (from the repository root, PYTHONPATH=src or uuvrl installed). The runs stay in $OUT.
# Variants: NAME=task1-x results/residual/commands.sh task1 --set algo.exploration_noise=0.1
# Another preset: PRESET=configs/paper/task1-il-td3.yaml SEQUENTIAL=1 NAME=... (one run per seed).
# Evaluate and summarise a trained $OUT/$NAME again, without training: EVAL_ONLY=1 NAME=...
# Other seeds: FIRST_SEED=5 SEEDS=5 trains seeds 5-9 (folders seed-5 ... seed-9).
# Interrupted, the same command resumes the batch from its last checkpoint in $OUT/$NAME.
set -euo pipefail
TASK=${1:-task1}
shift || true
OUT=${OUT:-runs/residual}
HERE=results/residual
NAME=${NAME:-$TASK}
SEEDS=${SEEDS:-3}
FIRST_SEED=${FIRST_SEED:-0}
LAST_SEED=$((FIRST_SEED + SEEDS - 1))
PRESET=${PRESET:-configs/residual/$TASK-residual-td3.yaml}
if [ -n "${EVAL_ONLY:-}" ]; then
  echo "evaluating $OUT/$NAME without training"
elif [ -n "${SEQUENTIAL:-}" ]; then  # learners without a stacked seed batch (td3-bc): one run per seed
  for s in $(seq "$FIRST_SEED" "$LAST_SEED"); do
    nice -n 5 python -m uuvrl train "$PRESET" --set train.seed="$s" --set train.progress_bar=false \
        "$@" --out "$OUT/$NAME/seed-$s"
  done
elif [ -f "$OUT/$NAME/checkpoint.safetensors" ]; then  # an interrupted batch goes on (its config.yaml)
  nice -n 5 python -m uuvrl train --resume --out "$OUT/$NAME"
else
  nice -n 5 python -m uuvrl train "$PRESET" \
      --set train.n_seeds="$SEEDS" --set train.seed="$FIRST_SEED" --set train.progress_bar=false "$@" --out "$OUT/$NAME"
fi
for s in $(seq "$FIRST_SEED" "$LAST_SEED"); do
  mkdir -p "$HERE/$NAME/seed-$s"
  cp "$OUT/$NAME/seed-$s/"{actor.onnx,policy.json,config.yaml,progress.csv} "$HERE/$NAME/seed-$s/"
  if [ -f "$OUT/$NAME/seed-$s/validation.csv" ]; then
    cp "$OUT/$NAME/seed-$s/validation.csv" "$HERE/$NAME/seed-$s/"
  fi
  for sc in normal current fault; do
    nice -n 5 python -m uuvrl evaluate --controller "$OUT/$NAME/seed-$s" --scenario "$TASK-$sc" \
        --compare pid --out "$OUT/$NAME-eval/seed-$s/$TASK-$sc" > /dev/null
    cp "$OUT/$NAME-eval/seed-$s/$TASK-$sc/metrics.json" "$HERE/$NAME/seed-$s/metrics-$TASK-$sc.json"
  done
done
nice -n 5 python "$HERE/generalisation.py" "$HERE/$NAME-generalisation.json" \
    $(for s in $(seq "$FIRST_SEED" "$LAST_SEED"); do echo "$OUT/$NAME/seed-$s"; done)
python "$HERE/summarise.py" "$HERE" "$NAME" "$OUT/$NAME-eval"

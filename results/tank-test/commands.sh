#!/usr/bin/env bash
# The paper's tank test (section 6) on the twin, end to end (issue 20): train the BlueROV2 Heavy
# preset (5 seeds as one batch, sim-to-real conditions on; ~45 min on one core here), copy each
# seed's best validated actor and its last one here, then fly both actors of every seed, the
# tuned PID they correct and the paper's PID on the twin over MAVLink under the five conditions
# of uuvrl.hardware.tank_test.
# Usage, from the repository root: bash results/tank-test/commands.sh [--skip-training]
set -euo pipefail
OUT=${OUT:-runs/rov-residual}
HERE=results/tank-test
if [ "${1:-}" != "--skip-training" ]; then
  uuvrl train configs/bluerov2/task1-residual-td3.yaml --set train.n_seeds=5 \
      --set train.progress_bar=false --out "$OUT"
  for s in 0 1 2 3 4; do
    mkdir -p "$HERE/actors/seed-$s/last"
    cp "$OUT/seed-$s/"{actor.onnx,policy.json,config.yaml,progress.csv,validation.csv} "$HERE/actors/seed-$s/"
    cp "$OUT/seed-$s/last/"{actor.onnx,policy.json} "$HERE/actors/seed-$s/last/"
  done
fi
python results/tank-test/rate_and_lag.py > "$HERE/rate_and_lag.txt"
uuvrl tank-test --out "$HERE" \
    $(for s in 0 1 2 3 4; do echo "--controller residual-TD3=$HERE/actors/seed-$s"; done) \
    $(for s in 0 1 2 3 4; do echo "--controller residual-TD3-last=$HERE/actors/seed-$s/last"; done) \
    --controller "PID (tuned)=pid-tuned" --controller "PID (paper)=pid"

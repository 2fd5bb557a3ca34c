#!/usr/bin/env bash
# Regenerate results/baselines/ (docs/baselines.md): the tuned PID's gains, the comparison of the
# classical controllers (and the committed IL-TD3 and residual-TD3 actors)
# on the six paper scenarios,
# and the compute per control step (ODIN's task 1, and the BlueROV2 on its paper scenario).
# One core (taskset), needs the baselines extra.
set -euo pipefail
cd "$(dirname "$0")/../.."
UUVRL="${UUVRL:-.venv/bin/uuvrl}"
PY="${PY:-.venv/bin/python}"
OUT=results/baselines
RUNS=results/paper/runs
# 1. the tuned PID, ODIN then the BlueROV2 (merged into src/uuvrl/data/pid_tuned.json, read by the
#    'pid-tuned' controller)
taskset -c 1 "$UUVRL" tune-pid --trials 60 --seed 0 --scenarios 8
taskset -c 1 "$UUVRL" tune-pid --vehicle bluerov2-heavy --trials 60 --seed 0 --scenarios 8
# 2. the comparison: comparison.{json,md,png}, response_<scenario>.png
#    with the IL-TD3 actors of results/paper and the residual-TD3 actors of results/residual
taskset -c 1 "$UUVRL" baselines --out "$OUT" --learned "$RUNS"/task1_algorithm-il-td3_seed-{0,1,2,3,4} \
  "$RUNS"/task2_algorithm-il-td3_seed-{0,1,2,3,4} results/residual/task1-val/seed-{0,1,2,3,4} \
  results/residual/task2-val/seed-{0,1,2,3,4}
# 3. compute per control step on task 1, one core
"$PY" benchmarks/controller_cost.py --cpu 1 --episodes 3 > "$OUT/controller_cost.md"
"$PY" benchmarks/controller_cost.py --cpu 1 --episodes 1 --controllers mpc:solver=ipopt --onnx --no-header \
  >> "$OUT/controller_cost.md"
{
  printf "\nBlueROV2 Heavy, task 1 (the paper's start and target; no learned actor, the committed one is\n"
  printf "ODIN's): \`python benchmarks/controller_cost.py --cpu 1 --episodes 3 --onnx --controllers\n"
  printf "pid:reading=newton pid-tuned lqr mpc --scenario src/uuvrl/benchmarks/rov-t1-paper.yaml\`\n\n"
  printf "| scenario | controller | steps | p50 [ms] | p99 [ms] | max [ms] | depth MAE [m] |\n|---|---|---|---|---|---|---|\n"
  "$PY" benchmarks/controller_cost.py --cpu 1 --episodes 3 --onnx --controllers pid:reading=newton pid-tuned \
    lqr mpc --scenario src/uuvrl/benchmarks/rov-t1-paper.yaml --no-header
} >> "$OUT/controller_cost.md"
# 4. behaviour cloning from the MPC against BC from the paper's PID: IL-TD3's imitation phase only
#    (100 episodes, 59,401 expert steps, RL never starts since m_min = 60,000), task 1, seeds 0-2
#    (seed 0 writes bc-from-pid / bc-from-mpc, the folders of the first, one-seed measurement)
SEEDS=${SEEDS:-3}
runs=()
for s in $(seq 0 $((SEEDS - 1))); do
  for e in paper mpc; do
    name=$([ "$e" = paper ] && echo bc-from-pid || echo bc-from-mpc)
    [ "$s" = 0 ] || name="$name-seed-$s"
    taskset -c 1 "$UUVRL" train configs/paper/task1-il-td3.yaml --episodes 100 --set train.expert=$e \
      --set train.seed="$s" --set train.progress_bar=false --set train.tensorboard=false \
      --set train.checkpoint_every=0 --out "$OUT/bc-expert/$name"
    runs+=("$OUT/bc-expert/$name")
  done
done
taskset -c 1 "$UUVRL" baselines --controllers pid mpc --scenarios task1-normal task1-current task1-fault \
  --learned "${runs[@]}" --out "$OUT/bc-expert"

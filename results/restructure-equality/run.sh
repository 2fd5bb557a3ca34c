#!/usr/bin/env bash
# Short paper-preset runs of one source tree, for checking that a restructuring changed no
# number: run it on the commit before and on the one after, then compare.py BEFORE AFTER.
# usage: run.sh SRC_DIR OUT_DIR SPEED_SECTION   (SPEED_SECTION: algo before 503378f's successor
# moved the speed switches into their own section, speed after)
set -e
SRC=$1; OUT=$2; S=$3
export PYTHONPATH=$SRC/src
cd "$SRC"
common="--set env.max_steps=200 --set train.progress_bar=false --set train.tensorboard=false"
run() { name=$1; shift; uuvrl train "$@" $common --out "$OUT/$name" > "$OUT/$name.log" 2>&1 || echo "FAIL $name"; }
mkdir -p "$OUT"
run il-fast configs/paper/task1-il-td3.yaml --episodes 8 --set algo.m_min=800 --set $S.compile=false
run il-ref configs/paper/task1-il-td3.yaml --episodes 8 --set algo.m_min=800 --set $S.fast_update=false
run il-compiled configs/paper/task1-il-td3.yaml --episodes 7 --set algo.m_min=800 --set $S.compile=true
run td3-fast configs/paper/task2-td3.yaml --episodes 6 --set algo.warmup_steps=400 --set $S.compile=false
run ddpg-fast configs/paper/task1-ddpg.yaml --episodes 6 --set algo.warmup_steps=400 --set $S.compile=false
run il-seeds configs/paper/task1-il-td3.yaml --episodes 6 --set algo.m_min=800 --set $S.compile=false --set train.n_seeds=2
run td3-seeds configs/paper/task1-td3.yaml --episodes 5 --set algo.warmup_steps=400 --set $S.compile=false --set train.n_seeds=2
echo done

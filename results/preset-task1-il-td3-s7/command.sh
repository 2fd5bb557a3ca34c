#!/bin/bash
# out/preset-s7-1t-time.txt is copied here as time.txt; progress.csv, config.yaml and the actor files from out/preset-s7-1t/
cd /work/main && source .venv/bin/activate
unset OMP_WAIT_POLICY
rm -rf out/preset-s7-1t
{ uptime; date; } > out/preset-s7-1t-time.txt
/usr/bin/time -v uuvrl train configs/paper/task1-il-td3.yaml --set train.progress_bar=false --out out/preset-s7-1t >> out/preset-s7-1t-time.txt 2>&1
date >> out/preset-s7-1t-time.txt

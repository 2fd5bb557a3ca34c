#!/bin/bash
# out/preset-s7-time.txt is copied here as time.txt, out/preset-s7/progress.csv as progress.csv
cd /work/main && source .venv/bin/activate
unset OMP_WAIT_POLICY
rm -rf out/preset-s7
{ uptime; date; } > out/preset-s7-time.txt
/usr/bin/time -v uuvrl train configs/paper/task1-il-td3.yaml --set train.progress_bar=false --set train.torch_threads=2 --out out/preset-s7 >> out/preset-s7-time.txt 2>&1
date >> out/preset-s7-time.txt

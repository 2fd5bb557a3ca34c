#!/bin/bash
cd /work/main && source .venv/bin/activate
unset OMP_WAIT_POLICY
{ uptime; date; } > out/preset8-time.txt
/usr/bin/time -v uuvrl train configs/paper/task1-il-td3.yaml --set train.progress_bar=false --set train.torch_threads=2 --out out/preset8 >> out/preset8-time.txt 2>&1
date >> out/preset8-time.txt

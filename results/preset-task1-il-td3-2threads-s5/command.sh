#!/bin/bash
cd /work/main && source .venv/bin/activate
{ uptime; date; } > out/preset7-time.txt
OMP_WAIT_POLICY=ACTIVE /usr/bin/time -v uuvrl train configs/paper/task1-il-td3.yaml --set train.progress_bar=false --set train.torch_threads=2 --out out/preset7 >> out/preset7-time.txt 2>&1
date >> out/preset7-time.txt

"""Compute time per control step (p50 / p99 / max) of each controller on task 1.

Usage: ``python benchmarks/controller_cost.py [--scenario task1-normal ...] [--episodes 1]
[--cpu N] [--onnx FILE.onnx|RUN_DIR ...] [--controllers pid lqr mpc ...]``.

Each controller flies each scenario (default: the three task-1 scenarios) with its ``act``
calls timed (:class:`uuvrl.experiments.evaluation.TimedController`: one observation, what a
vehicle's control loop makes each cycle; the env step is not counted); percentiles pool every
call of every episode, the first ones included (the LQR designs its gain on its first call, the
MPC's first solve starts cold). ``--cpu N`` pins the process to core N (one core, as the
target says: the MPC at most 10 ms p99 at task 1's 0.1 s period, a learned actor under
0.1 ms). Learned actors run on ONNX Runtime with one thread (the deploy path); by default the
committed IL-TD3 task-1 actor of ``results/paper`` (seed 0) is used.
"""

from __future__ import annotations

import argparse
import os
import platform
from pathlib import Path

DEFAULT_ONNX = Path("results/paper/runs/task1_algorithm-il-td3_seed-0/actor.onnx")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", nargs="+", default=["task1-normal", "task1-current", "task1-fault"])
    ap.add_argument("--episodes", type=int, default=1)
    ap.add_argument("--cpu", type=int, default=None, help="pin to this core")
    ap.add_argument("--controllers", nargs="+", default=["pid", "pid-tuned", "lqr", "mpc"])
    ap.add_argument("--onnx", nargs="*", default=[str(DEFAULT_ONNX)] if DEFAULT_ONNX.exists() else [])
    ap.add_argument("--no-header", action="store_true", help="rows only (to append to a table)")
    args = ap.parse_args()
    if args.cpu is not None:
        os.sched_setaffinity(0, {args.cpu})

    import numpy as np

    from uuvrl.experiments.evaluation import TimedController, _env_for, load_controller
    from uuvrl.experiments.scenarios import load_scenario
    from uuvrl.rollout import run_episode

    if not args.no_header:
        print(f"compute per control step, {platform.processor() or platform.machine()}, "
              f"cores {sorted(os.sched_getaffinity(0))}; every act call of every episode pooled\n")
        print("| scenario | controller | steps | p50 [ms] | p99 [ms] | max [ms] | depth MAE [m] |")
        print("|---|---|---|---|---|---|---|")
    for name in args.scenario:
        sc = load_scenario(name)
        for spec in [*args.controllers, *args.onnx]:
            loaded = load_controller(spec, backend="onnx")
            env = _env_for(loaded, sc)
            ctrl = TimedController(loaded.for_env(env, sc.task))
            errs = []
            for k in range(args.episodes):
                rec = run_episode(ctrl, env, seed=k)
                t0 = sc.window[0]
                errs.append(float(np.mean(np.abs(rec.errors()[rec.t >= t0 - 1e-9, 0]))))
            env.close()
            ms = 1e3 * np.asarray(ctrl.seconds)
            label = spec if loaded.policy is None else f"ONNX {Path(spec).parent.name or spec}"
            print(f"| {sc.name} | {label} | {ms.size} | {np.percentile(ms, 50):.4f} | "
                  f"{np.percentile(ms, 99):.4f} | {ms.max():.3f} | {np.mean(errs):.4f} |", flush=True)


if __name__ == "__main__":
    main()

"""Compute time per control step (p50 / p99 / max) of each controller on task 1.

Usage: ``python benchmarks/controller_cost.py [--scenario task1-normal] [--episodes 1]
[--cpu N] [--onnx FILE.onnx|RUN_DIR ...] [--controllers pid lqr mpc ...]``.

Each controller flies the scenario through :func:`uuvrl.experiments.evaluation.evaluate`, which
times every ``act`` call (one observation, what a vehicle's control loop makes each cycle; the
env step is not counted). The first call of each episode is counted too (the MPC's first solve
starts cold). ``--cpu N`` pins the process to core N (one core, as the target says: the MPC at
most 10 ms p99 at task 1's 0.1 s period, a learned actor under 0.1 ms). Learned actors run on
ONNX Runtime with one thread (the deploy path); by default the committed IL-TD3 task-1 actor of
``results/paper`` is used.
"""

from __future__ import annotations

import argparse
import os
import platform
from pathlib import Path

DEFAULT_ONNX = Path("results/paper/runs/task1_algorithm-il-td3_seed-0/actor.onnx")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="task1-normal")
    ap.add_argument("--episodes", type=int, default=1)
    ap.add_argument("--cpu", type=int, default=None, help="pin to this core")
    ap.add_argument("--controllers", nargs="+", default=["pid", "pid-tuned", "lqr", "mpc"])
    ap.add_argument("--onnx", nargs="*", default=[str(DEFAULT_ONNX)] if DEFAULT_ONNX.exists() else [])
    ap.add_argument("--no-header", action="store_true", help="rows only (to append to a table)")
    args = ap.parse_args()
    if args.cpu is not None:
        os.sched_setaffinity(0, {args.cpu})

    from uuvrl.experiments.evaluation import evaluate, load_controller
    from uuvrl.experiments.scenarios import load_scenario

    sc = load_scenario(args.scenario)
    print(f"# compute per control step on {sc.name} ({sc.n_steps} steps x {args.episodes} episode(s)), "
          f"{platform.processor() or platform.machine()}, cores {sorted(os.sched_getaffinity(0))}")
    print("| controller | p50 [ms] | p99 [ms] | max [ms] | depth MAE [m] |")
    print("|---|---|---|---|---|")
    for spec in [*args.controllers, *args.onnx]:
        loaded = load_controller(spec, backend="onnx")
        _, m = evaluate(loaded, sc, args.episodes)
        per = [e["compute_ms"] for e in m["episodes"]]
        p50 = sum(e["p50"] for e in per) / len(per)
        p99 = max(e["p99"] for e in per)
        mx = max(e["max"] for e in per)
        label = spec if loaded.policy is None else f"ONNX {Path(spec).parent.name or spec}"
        z = m["mean"]["channels"]["z"]["mae_window"]
        print(f"| {label} | {args.episodes} | {p50:.4f} | {p99:.4f} | {mx:.3f} | {z:.4f} |", flush=True)


if __name__ == "__main__":
    main()

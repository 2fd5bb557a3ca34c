"""Wall time of ``uuvrl benchmark`` over the whole shipped suite, for one controller.

The target (issue 19): the whole suite for one controller with 5 seeds in at most 2 minutes on
a 2-core machine. Runs the paper PID alone (the reference every benchmark runs) and, where the
committed residual-TD3 actors exist, the PID plus one folder of 3 of them (3 members x 5 seeds),
each into a fresh folder so nothing is resumed, and prints the times.

    python benchmarks/benchmark_suite.py [--jobs 2] [--seeds 5]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from uuvrl.experiments.benchmark.run import run_benchmark
from uuvrl.experiments.benchmark.suite import load_suite

RESIDUAL = Path(__file__).resolve().parents[1] / "results" / "residual" / "task1-normalised"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--seeds", type=int, default=5)
    args = p.parse_args()
    n = len(load_suite())
    cases = [("pid", [])]
    if RESIDUAL.is_dir():
        cases.append(("pid + residual-td3 x3", [str(RESIDUAL)]))
    for name, controllers in cases:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            res = run_benchmark(controllers, Path(tmp), seeds=args.seeds, jobs=args.jobs)
            dt = time.perf_counter() - t0
        print(f"{name}: {n} scenarios, {res.ran} units x {args.seeds} seeds, {args.jobs} jobs: {dt:.1f} s")


if __name__ == "__main__":
    main()

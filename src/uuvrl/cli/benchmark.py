"""``uuvrl benchmark``: controllers over the robustness suite -> leaderboard, metrics, figures."""

from __future__ import annotations

import argparse
from collections.abc import Iterable
from pathlib import Path
from typing import Any

HELP = ("benchmark controllers (pid, lqr, mpc, run folders, folders of runs) over a suite of "
        "scenarios against the paper PID (IQM, bootstrap intervals; needs uuvrl[stats])")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--controller", action="append", default=[], metavar="NAME|RUN_DIR|RUNS_DIR",
                   help="a controller uuvrl evaluate accepts, or a folder of run folders (one per "
                        "seed); repeat for several; the paper PID always runs as the reference")
    p.add_argument("--suite", default="robustness", metavar="NAME|DIR",
                   help="the shipped suite 'robustness' (default) or a folder of scenario .yaml files")
    p.add_argument("--group", action="append", default=[], metavar="G",
                   help="only this group (nominal, currents, faults, mismatch, sensing); repeatable")
    p.add_argument("--match", default=None, metavar="GLOB", help="only scenarios whose name matches")
    p.add_argument("--list", action="store_true", help="list the suite's scenarios and exit")
    p.add_argument("--seeds", type=int, default=5, help="episode seeds per controller member (default 5)")
    p.add_argument("--jobs", type=int, default=2, help="worker processes (default 2; 1: in this process)")
    p.add_argument("--reps", type=int, default=2000, help="bootstrap resamples (default 2000)")
    p.add_argument("--out", type=Path, default=Path("out/benchmark"),
                   help="output folder; what it already holds for these settings is not run again")


def _bar(items: Iterable[Any], total: int) -> Iterable[Any]:
    from tqdm import tqdm

    return tqdm(items, total=total, desc="benchmark", unit="run", mininterval=1.0)


def run(args: argparse.Namespace) -> int:
    from uuvrl.experiments.benchmark.suite import load_suite, suite_table

    if args.list:
        print(suite_table(load_suite(args.suite, args.group, args.match)))
        return 0
    from uuvrl.experiments.benchmark.run import run_benchmark

    try:
        res = run_benchmark(args.controller, args.out, args.suite, args.group, args.match, args.seeds,
                            args.jobs, args.reps, progress=_bar)
    except ImportError as err:
        raise ValueError(str(err)) from None
    print(f"{res.ran} runs done, {res.skipped} already in {args.out}; {res.seconds:.1f} s")
    print((args.out / "leaderboard.md").read_text(encoding="utf-8"))
    print(f"wrote {', '.join(str(p) for p in res.files)}")
    return 0

"""``uuvrl baselines``: PID, LQR and MPC (and learned run folders) on the paper's six scenarios."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from uuvrl.cli import command_line

HELP = ("compare the classical controllers (pid, lqr, mpc, fault-aware variants) and learned runs on "
        "the paper's scenarios: table, figure, per-step compute")


def add_arguments(p: argparse.ArgumentParser) -> None:
    from uuvrl.experiments.baselines import CLASSICAL
    from uuvrl.experiments.scenarios import PAPER_SCENARIOS

    p.add_argument("--controllers", nargs="+", default=list(CLASSICAL), metavar="SPEC",
                   help=f"named controllers with options (default: {' '.join(CLASSICAL)})")
    p.add_argument("--learned", nargs="*", default=[], metavar="RUN_DIR|FILE.onnx",
                   help="learned controllers too (run on the scenarios of their own task; ONNX)")
    p.add_argument("--scenarios", nargs="+", default=list(PAPER_SCENARIOS), metavar="NAME",
                   help="scenarios (default: the paper's six)")
    p.add_argument("--episodes", type=int, default=1, help="episodes per scenario (seeds seed..)")
    p.add_argument("--seed", type=int, default=0, help="first episode seed")
    p.add_argument("--out", type=Path, default=Path("out/baselines"), help="output folder")


def run(args: argparse.Namespace) -> int:
    from uuvrl.experiments.baselines import run_comparison, write_comparison

    specs = [*args.controllers, *args.learned]
    results, shown = run_comparison(specs, args.scenarios, args.episodes, args.seed, stream=sys.stdout)
    command = command_line("baselines")
    md = write_comparison(results, shown, args.out, command)
    print(md.read_text())
    print(f"wrote {args.out}/comparison.json, comparison.md, comparison.png, response_*.png")
    return 0

"""``uuvrl reproduce [--quick] [--seeds N] [--tasks ...] [--baselines ...] [--out DIR]``: the
paper's campaign, with the classical baselines beside the paper's PID."""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

HELP = ("train IL-TD3, TD3, DDPG over seeds, evaluate them, the PID and the classical baselines, and "
        "write REPORT.md (resumable)")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true",
                   help="minutes-long version (tiny episodes and networks): tests the pipeline only")
    p.add_argument("--seeds", type=int, default=None,
                   help="training seeds per algorithm (default 5; quick 2)")
    p.add_argument("--tasks", nargs="+", default=["task1", "task2"], metavar="TASK",
                   help="task1 and/or task2 (default both)")
    from uuvrl.experiments.campaign import ALGORITHMS

    p.add_argument("--algorithms", nargs="+", default=list(ALGORITHMS), metavar="ALGO",
                   help=f"registered learners (uuvrl train --learners; default the paper's "
                        f"{', '.join(ALGORITHMS)})")
    from uuvrl.controllers.registry import controller_names
    from uuvrl.experiments.campaign import BASELINES

    p.add_argument("--baselines", nargs="+", default=list(BASELINES), metavar="NAME",
                   help=f"controllers evaluated without training beside the learners: "
                        f"{', '.join(controller_names())}, each NAME or NAME:KEY=VALUE,... as in "
                        f"uuvrl evaluate (default {' '.join(BASELINES)}); the paper's PID is "
                        "always added, as the report's claims compare with it")
    p.add_argument("--episodes", type=int, default=None,
                   help="override train.episodes (default: the presets' 400 / 200; quick 12)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="any training config override for every run (see uuvrl train)")
    p.add_argument("--no-batch-seeds", dest="batch_seeds", action="store_false",
                   help="one process per seed (default: each algorithm's seeds train as one "
                        "batch, about 2x faster; both checkpoint and resume)")
    p.add_argument("--workers", type=int, default=None, help="parallel runs (default: the cores)")
    p.add_argument("--backend", choices=["local", "ray"], default="local", help="local (default) or ray")
    p.add_argument("--address", default=None, help="Ray cluster address (with --backend ray)")
    p.add_argument("--out", type=Path, default=None,
                   help="campaign folder (default out/reproduce, or out/reproduce-quick); rerun to resume")


def run(args: argparse.Namespace) -> int:
    from uuvrl.experiments.campaign import (
        ALGORITHMS,
        BASELINES,
        CampaignSettings,
        run_campaign,
        tasks_arg,
    )
    from uuvrl.learning.config import parse_override

    seeds = args.seeds if args.seeds is not None else (2 if args.quick else 5)
    # a bad --tasks, --algorithms or --baselines value is refused here, before anything is written
    settings = CampaignSettings(seeds=seeds, tasks=tasks_arg(args.tasks), quick=args.quick,
                                algorithms=tuple(args.algorithms), baselines=tuple(args.baselines),
                                episodes=args.episodes, batch_seeds=args.batch_seeds,
                                overrides=tuple(parse_override(o) for o in args.overrides))
    out = args.out or Path("out/reproduce-quick" if args.quick else "out/reproduce")
    cmd = (f"uuvrl reproduce{' --quick' if args.quick else ''} --seeds {seeds} --tasks "
           f"{' '.join(settings.tasks)}"
           + ("" if set(settings.algorithms) == set(ALGORITHMS)
              else f" --algorithms {' '.join(settings.algorithms)}")
           + ("" if set(settings.baselines) == set(BASELINES)
              else f" --baselines {' '.join(shlex.quote(b) for b in settings.baselines)}")
           + (f" --episodes {args.episodes}" if args.episodes else "")
           + "".join(f" --set {o}" for o in args.overrides)
           + ("" if args.batch_seeds else " --no-batch-seeds") + f" --out {out}")
    summary = run_campaign(settings, out, args.workers, args.backend, args.address, command=cmd)
    print(f"{summary['ok']} runs ok, {summary['failed']} failed ({summary['skipped']} already done); "
          f"report: {out}/REPORT.md")
    return 1 if summary["failed"] else 0

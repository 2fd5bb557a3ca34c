"""``uuvrl tune-pid``: Optuna search of the PID gains on training scenarios -> pid_tuned.json."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

HELP = "tune the PID's gains with Optuna on random training scenarios (never the evaluation ones)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--tasks", nargs="+", default=["depth-attitude", "depth-tracking"], metavar="TASK")
    p.add_argument("--trials", type=int, default=60, help="Optuna trials per task (default 60)")
    p.add_argument("--seed", type=int, default=0, help="tuning seed (validation: seed + 1000)")
    p.add_argument("--scenarios", type=int, default=8, help="training (and validation) scenarios")
    p.add_argument("--out", type=Path, default=Path("src/uuvrl/data/pid_tuned.json"),
                   help="gains file (default: the one the 'pid-tuned' controller reads)")


def run(args: argparse.Namespace) -> int:
    from uuvrl.experiments.pid_tuning import tune
    from uuvrl.io import write_json
    from uuvrl.tasks.ids import task_spec

    data = json.loads(args.out.read_text()) if args.out.exists() else {}
    tasks = dict(data.get("tasks", {}))
    for t in args.tasks:
        name = task_spec(t).name
        res = tune(name, args.trials, args.seed, args.scenarios, args.scenarios)
        tasks[name] = res
        o = res["objective"]
        print(f"{name}: depth {res['depth']}, attitude {res['roll']}; objective train "
              f"{o['train_tuned']:.3f} (paper {o['train_paper']:.3f}), validation "
              f"{o['validation_tuned']:.3f} (paper {o['validation_paper']:.3f})", flush=True)
    command = " ".join(["uuvrl tune-pid", *sys.argv[2:]]) if sys.argv[1:2] == ["tune-pid"] else ""
    write_json(args.out, {"command": command or data.get("command", ""), "tasks": tasks})
    print(f"wrote {args.out}")
    return 0

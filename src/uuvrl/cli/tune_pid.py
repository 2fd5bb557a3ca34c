"""``uuvrl tune-pid``: Optuna search of the PID gains on training scenarios -> pid_tuned.json.

One vehicle per call (``--vehicle``, default ``odin``), by default every task that has an env on
it (ODIN: both, the BlueROV2 Heavy: depth-attitude). The results are merged into the gains file:
the vehicle's tuned tasks are replaced, its other tasks and the other vehicles' entries kept.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from uuvrl.cli import command_line

HELP = "tune the PID's gains with Optuna on random training scenarios (never the evaluation ones)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from uuvrl.tasks.ids import ENV_VEHICLES

    p.add_argument("--vehicle", default="odin", choices=ENV_VEHICLES,
                   help="vehicle to tune on (default odin)")
    p.add_argument("--tasks", nargs="+", default=None, metavar="TASK",
                   help="tasks to tune (default: every task with an env on the vehicle)")
    p.add_argument("--trials", type=int, default=60, help="Optuna trials per task (default 60)")
    p.add_argument("--seed", type=int, default=0, help="tuning seed (validation: seed + 1000)")
    p.add_argument("--scenarios", type=int, default=8, help="training (and validation) scenarios")
    p.add_argument("--out", type=Path, default=Path("src/uuvrl/data/pid_tuned.json"),
                   help="gains file (default: the one the 'pid-tuned' controller reads)")


def run(args: argparse.Namespace) -> int:
    from uuvrl.controllers.registry import tuned_file_vehicles
    from uuvrl.experiments.pid_tuning import check_task, tunable_tasks, tune
    from uuvrl.io import write_json

    names = [check_task(t, args.vehicle) for t in args.tasks or tunable_tasks(args.vehicle)]
    data = json.loads(args.out.read_text()) if args.out.exists() else {}
    vehicles = tuned_file_vehicles(data)
    entry = vehicles.get(args.vehicle, {})
    tasks = dict(entry.get("tasks", {}))
    for name in names:
        res = tune(name, args.trials, args.seed, args.scenarios, args.scenarios, vehicle=args.vehicle)
        tasks[name] = res
        o = res["objective"]
        print(f"{args.vehicle} {name}: depth {res['depth']}, attitude {res['roll']}; objective train "
              f"{o['train_tuned']:.3f} (paper {o['train_paper']:.3f}, newton "
              f"{o['train_paper_newton']:.3f}), validation {o['validation_tuned']:.3f} (paper "
              f"{o['validation_paper']:.3f}, newton {o['validation_paper_newton']:.3f})", flush=True)
    command = command_line("tune-pid")
    vehicles[args.vehicle] = {"command": command or entry.get("command", ""), "tasks": tasks}
    write_json(args.out, {"vehicles": vehicles})
    print(f"wrote {args.vehicle}'s gains into {args.out}")
    return 0

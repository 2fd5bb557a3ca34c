"""``uuvrl pid``: run the paper's PID expert for one episode; write timeseries.csv, metrics.json
and plots (response.png, pid_terms.png) to ``--out``."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
from typing import Any

from uuvrl.cli import CLIError
from uuvrl.io import write_json

HELP = "Run the paper's PID on a scenario; write timeseries.csv, metrics.json and plots."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--task", choices=["depth-attitude", "depth-tracking"], default=None,
                        help="task 1 (depth-attitude) or task 2 (depth-tracking); default: the "
                             "scenario's, else depth-attitude")
    parser.add_argument("--scenario", default="paper",
                        help="'paper' (the paper's evaluation start), 'random' (a training start), "
                             "a named scenario (task1-normal, task1-current, task1-fault, task2-...) "
                             "or a scenario YAML file; default: paper")
    parser.add_argument("--vehicle", choices=["odin", "bluerov2-heavy"], default=None,
                        help="vehicle (default: the scenario's, else odin)")
    parser.add_argument("--current", default=None,
                        help="current profile name, e.g. paper-task1, paper-task2 (default: none)")
    parser.add_argument("--fault", action="append", default=[], metavar="SPEC",
                        help="thruster fault, e.g. 4:0.5 (thruster 4 at 50 %%), 4:dead, 4:0.5@10; "
                             "repeatable")
    parser.add_argument("--reading", choices=["normalized", "newton"], default=None,
                        help="PID output reading (default: normalized for task 1, newton for task 2)")
    parser.add_argument("--no-attitude-priority", action="store_true",
                        help="let a saturated heave command override roll/pitch (off by default)")
    parser.add_argument("--seed", type=int, default=0, help="env seed (default 0)")
    from uuvrl.experiments.metrics import DEFAULT_BANDS

    band_m, band_rad = DEFAULT_BANDS["z"], DEFAULT_BANDS["phi"]
    parser.add_argument("--band-m", type=float, default=band_m,
                        help=f"settling band for depth, m (default {band_m:g})")
    parser.add_argument("--band-rad", type=float, default=band_rad,
                        help=f"settling band for angles, rad (default {band_rad:g})")
    parser.add_argument("--label", default="PID", help="legend label (default PID)")
    parser.add_argument("--out", required=True, type=Path, help="output folder (created)")


def _scenario(args: argparse.Namespace) -> Any:
    from uuvrl.experiments.scenarios import PAPER_SCENARIOS, Scenario, load_scenario

    name = args.scenario
    if name in ("paper", "random"):
        return Scenario(name, task=args.task or "depth-attitude", vehicle=args.vehicle or "odin",
                        current=args.current or "none", faults=tuple(args.fault))
    if name not in PAPER_SCENARIOS and not name.endswith((".yaml", ".yml")):
        raise CLIError(f"--scenario {name!r}: choose paper, random, one of "
                       f"{sorted(PAPER_SCENARIOS)} or a .yaml file")
    sc = load_scenario(name)
    for flag, value, own in (("--task", args.task, sc.task), ("--vehicle", args.vehicle, sc.vehicle)):
        if value is not None and value != own:
            raise CLIError(f"{flag} {value} contradicts scenario {name!r} ({own})")
    changes: dict[str, Any] = {}
    if args.current is not None:
        changes["current"] = args.current
    if args.fault:
        changes["faults"] = tuple(args.fault)
    return dataclasses.replace(sc, **changes) if changes else sc


def run(args: argparse.Namespace) -> int:
    import gymnasium

    import uuvrl  # noqa: F401  (registers the env ids)
    from uuvrl.controllers.pid import PIDController
    from uuvrl.experiments.metrics import episode_metrics
    from uuvrl.experiments.plotting import plot_episodes, plot_pid_terms
    from uuvrl.experiments.timeseries import write_timeseries
    from uuvrl.rollout import run_episode

    for flag, value in (("--band-m", args.band_m), ("--band-rad", args.band_rad)):
        if not value > 0:
            raise CLIError(f"{flag} must be > 0, got {value}")
    sc = _scenario(args)
    kwargs = sc.env_kwargs()
    if args.scenario == "random":
        kwargs["scenario"] = "random"
    env = gymnasium.make(sc.env_id, **kwargs)
    pid = PIDController.for_env(env, args.reading, task=sc.task,
                                attitude_priority=not args.no_attitude_priority)
    rec = run_episode(pid, env, seed=args.seed, label=args.label)
    env.close()
    bands = {"z": args.band_m, "phi": args.band_rad, "theta": args.band_rad}
    metrics = episode_metrics(rec, windows={"scenario": sc.window}, bands=bands)
    metrics["config"] = {
        "command": "uuvrl pid",
        "scenario": sc.to_dict(),
        "scenario_arg": args.scenario,
        "env_id": sc.env_id,
        "env_options": {k: v for k, v in kwargs.items() if v is not None},
        "seed": args.seed,
        "pid": dataclasses.asdict(pid.config),
        "dt_s": pid.dt,
    }
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    write_timeseries(out / "timeseries.csv", rec)
    write_json(out / "metrics.json", metrics)
    title = f"PID ({pid.config.reading}) on {sc.task}, scenario {args.scenario}"
    if sc.current != "none":
        title += f", current {sc.current}"
    if sc.faults:
        title += f", faults {', '.join(sc.faults)}"
    plot_episodes(rec, out / "response.png", title)
    plot_pid_terms(rec, out / "pid_terms.png", title)
    def settle(ts: float | None) -> str:
        return "never" if ts is None else f"{ts:.1f} s"

    summary = ", ".join(
        f"{name}: MAE {ch['mae']['episode']:.3g}, overshoot {ch['overshoot']:.3g}, "
        f"settling {settle(ch['settling_time_s'])}"
        for name, ch in metrics["channels"].items()
    )
    print(f"uuvrl pid: {summary}; usage {metrics['thruster_usage_n']:.1f} N; wrote {out}")
    return 0

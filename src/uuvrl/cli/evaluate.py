"""``uuvrl evaluate``: a controller on a scenario -> metrics.json, timeseries.csv, response.png."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

HELP = ("evaluate a controller (pid, lqr, mpc, a run folder or an .onnx) on a named scenario or a "
        "scenario file")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--controller", required=True, metavar="RUN_DIR|NAME[:OPTS]|FILE.onnx",
                   help="a training run folder, a named controller (pid, lqr, mpc; options as "
                        "NAME:KEY=VALUE,..., e.g. mpc:fault_aware=true), or an exported actor.onnx "
                        "(policy.json beside it)")
    p.add_argument("--scenario", required=True, metavar="NAME|FILE.yaml",
                   help="task1-normal, task1-current, task1-fault, task2-normal, task2-current, "
                        "task2-fault, or a scenario YAML file")
    from uuvrl.cli import positive_int

    p.add_argument("--episodes", type=positive_int(1000), default=1,
                   help="episodes (seeds seed..seed+K-1), 1..1000")
    p.add_argument("--seed", type=int, default=0, help="first episode seed (default 0)")
    p.add_argument("--compare", default=None, metavar="NAME[:OPTS]",
                   help="also run this named controller (e.g. pid) and draw it beside")
    p.add_argument("--label", default=None, help="legend label of the controller")
    p.add_argument("--out", type=Path, default=Path("out/evaluate"), help="output folder")


def run(args: argparse.Namespace) -> int:
    from uuvrl.cli import check_out_folder
    from uuvrl.experiments.evaluation import comparison_table, evaluate, load_controller
    from uuvrl.experiments.plotting import plot_episodes
    from uuvrl.experiments.scenarios import load_scenario
    from uuvrl.experiments.timeseries import write_timeseries
    from uuvrl.io import write_json

    check_out_folder(args.out)
    scenario = load_scenario(args.scenario)
    loaded = load_controller(args.controller)
    other = load_controller(args.compare) if args.compare not in (None, args.controller) else None
    records, metrics = evaluate(loaded, scenario, args.episodes, args.seed, args.label)
    results = {metrics["label"]: metrics}
    shown = [records[0]]
    series = {"timeseries.csv": records[0]}
    if other is not None:  # both evaluated before anything is written
        cmp_records, cmp_metrics = evaluate(other, scenario, args.episodes, args.seed)
        results[cmp_metrics["label"]] = cmp_metrics
        shown.append(cmp_records[0])
        stem = re.sub(r"[^A-Za-z0-9._+-]+", "-", Path(args.compare.partition(":")[0]).stem)
        series[f"timeseries_{stem.strip('.-') or 'compare'}.csv"] = cmp_records[0]
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    for name, record in series.items():
        write_timeseries(out / name, record)
    write_json(out / "metrics.json", results if len(results) > 1 else metrics)
    plot_episodes(shown, out / "response.png", f"{' vs '.join(r.label for r in shown)} on {scenario.name}")
    print(comparison_table({scenario.name: results}))
    print(f"wrote {out}/metrics.json, timeseries.csv, response.png")
    return 0

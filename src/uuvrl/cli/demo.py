"""``uuvrl demo``: the main job, small. Trains the recommended learner (residual TD3 on the
paper's PID, its task-1 preset) briefly on task 1, or the paper's IL-TD3 (``--learner il-td3``),
then compares it with the PID on the paper's task-1 scenarios, normal and under current; a
table and plots in ``--out``."""

from __future__ import annotations

import argparse
import time
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from uuvrl.learning.config import Config

HELP = "quick learned controller vs PID comparison on task 1 (trains a few minutes; table and plots)"
LEARNERS = ("residual-td3", "il-td3")
DEFAULT_EPISODES = {"residual-td3": 60, "il-td3": 40}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder (default out/demo)")
    p.add_argument("--learner", choices=LEARNERS, default="residual-td3",
                   help="residual-td3 (default): the recommended learner, its task-1 preset "
                        "(docs/learning.md); il-td3: the paper's, PID + behaviour cloning then TD3")
    p.add_argument("--episodes", type=int, default=None,
                   help=f"training episodes (default {DEFAULT_EPISODES['residual-td3']} for residual-td3, "
                        f"{DEFAULT_EPISODES['il-td3']} for il-td3)")
    p.add_argument("--imitation-episodes", type=int, default=20,
                   help="il-td3: episodes of PID + behaviour cloning before TD3 "
                        "(m_min = this x 600; default 20)")
    p.add_argument("--updates-per-step", type=int, default=1,
                   help="critic updates per env step (paper: 4; default 1 to stay short)")
    p.add_argument("--seed", type=int, default=0, help="training seed (default 0)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="any other training config override (see uuvrl train)")


def _config(args: argparse.Namespace, episodes: int) -> Config:
    """The demo's training config: the learner's task-1 preset (IL-TD3: the defaults with a
    short imitation phase), with the demo's episodes, seed and updates per step."""
    from uuvrl.cli import CLIError
    from uuvrl.experiments.campaign import preset_for
    from uuvrl.learning.config import apply_overrides, config_from_dict, load_config

    common = [f"train.episodes={episodes}", f"train.seed={args.seed}",
              f"algo.updates_per_step={args.updates_per_step}"]
    if args.learner == "il-td3":
        if args.imitation_episodes >= episodes:
            raise CLIError("--imitation-episodes must be smaller than --episodes")
        cfg = config_from_dict({"env": {"task": "task1"}, "algo": {"name": "il-td3"}})
        common.append(f"algo.m_min={args.imitation_episodes * cfg.env.max_steps}")
    else:
        cfg = load_config(preset_for(args.learner, "task1"))
    return apply_overrides(cfg, [*common, *args.overrides])


def _depth_mae(metrics: Mapping[str, Any]) -> float:
    return float(metrics["mean"]["channels"]["z"]["mae_window"])


def run(args: argparse.Namespace) -> int:
    from uuvrl.cli import CLIError
    from uuvrl.experiments.evaluation import comparison_table, evaluate, load_controller
    from uuvrl.experiments.plotting import plot_episodes, plot_training, read_progress
    from uuvrl.experiments.scenarios import load_scenario
    from uuvrl.io import write_json
    from uuvrl.learning import registry
    from uuvrl.learning.trainer import Trainer

    episodes = DEFAULT_EPISODES[args.learner] if args.episodes is None else args.episodes
    if episodes < 1:
        raise CLIError(f"--episodes must be at least 1, got {episodes}")
    cfg = _config(args, episodes)
    label = registry.get(cfg.algo.name).label
    run_dir = args.out / "run"
    t0 = time.perf_counter()
    resume = (run_dir / "checkpoint.safetensors").exists()
    Trainer(cfg, run_dir, resume=resume).run()
    train_s = time.perf_counter() - t0
    plot_training({label: [read_progress(run_dir / "progress.csv")]}, args.out / "training.png",
                  f"{label} on task 1, {episodes} episodes (seed {args.seed})")

    policy, pid = load_controller(run_dir), load_controller("pid")
    results: dict[str, dict[str, dict]] = {}
    for name in ("task1-normal", "task1-current"):
        sc = load_scenario(name)
        rec_p, m_p = evaluate(policy, sc, label=label)
        rec_b, m_b = evaluate(pid, sc)
        results[name] = {label: m_p, "PID": m_b}
        plot_episodes([rec_p[0], rec_b[0]], args.out / f"{name}.png", f"{label} vs PID on {name}")
    table = comparison_table(results)
    summary = {"learner": cfg.algo.name, "train_wall_s": train_s, "episodes": episodes,
               "updates_per_step": args.updates_per_step, "seed": args.seed, "results": results}
    if args.learner == "il-td3":
        summary["imitation_episodes"] = args.imitation_episodes
    (args.out / "comparison.md").write_text(table + "\n")
    print(table)
    changes = {name: _depth_mae(r[label]) / _depth_mae(r["PID"]) - 1 for name, r in results.items()}
    summary["depth_error_change_vs_pid"] = changes
    print(f"\n{label}'s depth error (10-60 s) against the PID's: "
          + ", ".join(f"{name} {c:+.0%}" for name, c in changes.items()))
    write_json(args.out / "demo.json", summary)
    print(f"\ntrained in {train_s:.0f} s; wrote {args.out}/: training.png, task1-normal.png, "
          "task1-current.png, comparison.md, demo.json")
    return 0

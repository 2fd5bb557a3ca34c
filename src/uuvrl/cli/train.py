"""``uuvrl train CONFIG [--set key=value ...] [--seed N] [--episodes N] [--out RUN_DIR] [--resume]``."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from uuvrl.learning.config import Config

HELP = "Train a registered learner (IL-TD3, TD3, DDPG, ...) from a YAML config into a run folder (resumable)."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "config", nargs="?", type=Path,
        help="YAML config (e.g. configs/paper/task1-il-td3.yaml); with --resume, default RUN_DIR/config.yaml",
    )
    parser.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
        help="override a config key with a dotted name, e.g. algo.batch_size=100 (repeatable)",
    )
    parser.add_argument("--seed", type=int, help="train.seed")
    parser.add_argument("--episodes", type=int, help="train.episodes (with --resume: train on to N)")
    parser.add_argument("--check", action="store_true",
                        help="check the config, the overrides and --out, print the run, write nothing")
    parser.add_argument("--out", type=Path, help="run folder (default runs/TASK-ALGO-seedN)")
    parser.add_argument("--resume", action="store_true",
                        help="continue the run in --out from its last checkpoint")
    parser.add_argument("--learners", action="store_true",
                        help="list the registered learners (algo.name) and their presets, then exit")


def restart_with_spinning_workers(cfg: Config, argv: list[str] | None) -> None:
    """With several torch threads under the sleeping OpenMP workers that ``import uuvrl`` chose
    (``trainer.wants_spinning_workers``), start this command again with
    ``OMP_WAIT_POLICY=ACTIVE``: two threads ran the update ~3x slower than one under PASSIVE
    and 1.22x faster under ACTIVE (docs/speed.md). Nothing is written before this point; the
    new process has the policy set, so it does not restart again. ``argv`` None (``main``
    called in-process): no restart, the trainer warns instead."""
    from uuvrl.learning.process import wants_spinning_workers

    if argv is None or not wants_spinning_workers(cfg):
        return
    print(f"uuvrl train: train.torch_threads={cfg.train.torch_threads}: restarting with "
          "OMP_WAIT_POLICY=ACTIVE (spinning OpenMP workers; set OMP_WAIT_POLICY yourself to "
          "choose)", file=sys.stderr, flush=True)
    os.execve(sys.executable, [sys.executable, "-m", "uuvrl", *argv],
              {**os.environ, "OMP_WAIT_POLICY": "ACTIVE"})


def check_env_and_expert(cfg: Config, config_path: Path) -> None:
    """Build the config's env once and read its expert spec, so that a bad env option (a fault
    on a thruster the vehicle lacks, an unknown current) fails before anything is written."""
    from uuvrl.learning.trainer import make_env

    try:
        make_env(cfg).close()
    except ValueError as err:
        raise ValueError(f"{config_path}: section 'env': {err}") from None
    if cfg.train.expert != "paper":
        from uuvrl.controllers.registry import parse_spec

        try:
            parse_spec(cfg.train.expert)
        except ValueError as err:
            raise ValueError(f"{config_path}: config key 'train.expert': {err}") from None


def run(args: argparse.Namespace) -> int:
    from uuvrl.cli import CLIError, check_out_folder
    from uuvrl.learning.checkpoint import CheckpointError
    from uuvrl.learning.config import load_config
    from uuvrl.learning.trainer import Trainer

    if args.learners:
        from uuvrl.learning import registry

        for name in registry.names():
            spec = registry.get(name)
            presets = f" (configs/{', configs/'.join(spec.presets)})" if spec.presets else ""
            print(f"{name:12s} {spec.summary}{presets}")
        return 0
    config_path = args.config
    if config_path is None:
        if not (args.resume and args.out):
            raise CLIError("give a CONFIG file (or --resume --out RUN_DIR to reuse its config.yaml)")
        config_path = args.out / "config.yaml"
    if not config_path.exists():
        raise CLIError(f"config file {config_path} does not exist")
    overrides = list(args.overrides)
    if args.seed is not None:
        overrides.append(f"train.seed={args.seed}")
    if args.episodes is not None:
        overrides.append(f"train.episodes={args.episodes}")
    cfg = load_config(config_path, overrides)
    check_env_and_expert(cfg, config_path)
    out = check_out_folder(args.out or Path("runs") / f"{cfg.env.task}-{cfg.algo.name}-seed{cfg.train.seed}")
    if args.check:
        print(f"{config_path}: ok: {cfg.algo.name} on {cfg.env.task}, {cfg.train.episodes} episodes "
              f"of {cfg.env.max_steps} steps, {cfg.train.n_seeds} seed(s) from {cfg.train.seed}, "
              f"into {out}")
        return 0
    restart_with_spinning_workers(cfg, getattr(args, "_restart_argv", None))
    try:
        trainer = Trainer(cfg, out, resume=args.resume)
    except CheckpointError as err:
        raise CLIError(str(err)) from None
    if args.resume:
        at = [lane.episodes for lane in trainer.lanes_state]
        first = cfg.train.seed
        where = (f"episode {at[0]}" if len(at) == 1
                 else f"episodes {at} (seeds {first}-{first + len(at) - 1})")
        print(f"resuming {out} at {where} of {cfg.train.episodes}")
    records = trainer.run()
    last = records[-1] if records else None
    summary = f"episode {last.episode}, return {last.episode_return:.1f}" if last else "nothing to do"
    print(f"run folder {out}: {summary}; actor.onnx, actor.safetensors, policy.json written")
    return 0

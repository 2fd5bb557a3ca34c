"""Where a paper-preset RL env step's time goes: the update's compiled graph against the rest.

Runs ``configs/paper/task1-il-td3.yaml`` in one process (the 101 imitation episodes, then RL at
the preset's 4 updates per step), skips the first RL episodes (compiling), then plays whole
RL episodes of at least ``--steps`` env steps with ``Trainer.run_episode`` and reports, per env
step: acting, the env step, the replay write, the learning step, and inside it the compiled
update graph's call (each timed by wrapping the trainer's agent, env and replay methods and
``fast.compiled``'s functions), and the rest of the loop.

    python benchmarks/preset_step_parts.py [--threads 1] [--steps 1800] [--json out.json]
    OMP_WAIT_POLICY=ACTIVE python benchmarks/preset_step_parts.py --threads 2

Two threads want spinning OpenMP workers (``OMP_WAIT_POLICY=ACTIVE``; docs/speed.md, Threads).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from preset_fraction import PRESET
from uuvrl.io import write_json
from uuvrl.learning import fast
from uuvrl.learning.config import load_config
from uuvrl.learning.trainer import Trainer


def timed(fn: Any, acc: dict[str, float], key: str) -> Any:
    """``fn`` adding its wall time to ``acc[key]``."""
    acc.setdefault(key, 0.0)

    def call(*a: Any, **kw: Any) -> Any:
        t0 = time.perf_counter()
        out = fn(*a, **kw)
        acc[key] += time.perf_counter() - t0
        return out
    return call


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=1, help="train.torch_threads")
    ap.add_argument("--steps", type=int, default=1800, help="timed RL env steps (whole episodes)")
    ap.add_argument("--skip", type=int, default=3, help="RL episodes played before timing")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    acc: dict[str, float] = {}
    real_compiled = fast.compiled
    fast.compiled = lambda *a, **kw: timed(real_compiled(*a, **kw), acc, "graph")  # type: ignore[assignment]
    cfg = load_config(PRESET, [f"train.torch_threads={args.threads}", "train.progress_bar=false",
                               "train.checkpoint_every=0", "train.tensorboard=false"])
    with tempfile.TemporaryDirectory() as tmp:
        tr = Trainer(cfg, tmp)
        rl_episodes = 0
        while rl_episodes < args.skip:  # the imitation phase, then the first RL episodes
            phase = tr.run_episode()[0].phase
            tr.agent.end_episode(tr.replay)
            tr.episode += 1
            rl_episodes += phase == "rl"
        parts = {"act": (tr.agent, "act"), "env step": (tr.env, "step"),
                 "replay write": (tr.replay, "add"), "learning step": (tr.agent, "learn_step")}
        for key, (obj, name) in parts.items():  # the instance's methods, timed
            setattr(obj, name, timed(getattr(obj, name), acc, key))
        acc["graph"], steps, t_start = 0.0, 0, time.perf_counter()
        while steps < args.steps:
            end = tr.run_episode()[0]
            phase, n = end.phase, end.steps
            tr.agent.end_episode(tr.replay)
            tr.episode += 1
            steps += n
            assert phase == "rl", phase
        wall = time.perf_counter() - t_start
    us = {k: acc[k] / steps * 1e6 for k in parts}
    us["graph (inside the learning step)"] = acc["graph"] / steps * 1e6
    us["rest of the learning step"] = us["learning step"] - us["graph (inside the learning step)"]
    us["rest of the loop (resets, observation tensors, episode ends)"] = (
        wall - sum(acc[k] for k in parts)) / steps * 1e6
    total = wall / steps * 1e6
    print(f"{args.threads} torch thread(s), OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY')}: "
          f"{total / 1e3:.3f} ms per RL env step over {steps} steps")
    for k, v in us.items():
        print(f"  {k:56s} {v:8.0f} us  ({v / total:6.1%})")
    print(f"  outside the graph {total - us['graph (inside the learning step)']:.0f} us")
    if args.json:
        write_json(args.json, {
            "command": " ".join([Path(sys.executable).name, *sys.argv]),
            "threads": args.threads, "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY"),
            "torch": torch.__version__, "steps": steps, "us_per_env_step": us,
            "total_us_per_env_step": total,
        })
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()

"""Where a paper-preset RL env step's time goes: the update's compiled graph against the rest.

Runs ``configs/paper/task1-il-td3.yaml`` in one process (the 101 imitation episodes, then RL at
the preset's 4 updates per step), skips the first RL episodes (compiling), then plays
``--steps`` RL env steps with the trainer's own loop (``Trainer.run_episode``'s calls, timed
one by one) and reports, per env step: acting, the env step, the replay write, the
observation tensor, the learning step, and inside it the compiled update graph's call (the
graph timed by wrapping ``fast.compiled``'s functions).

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

import numpy as np
import torch

from uuvrl.io import write_json
from uuvrl.learning import fast
from uuvrl.learning.config import load_config
from uuvrl.learning.trainer import Trainer

ROOT = Path(__file__).resolve().parents[1]
PRESET = ROOT / "configs/paper/task1-il-td3.yaml"
PARTS = ("act", "env step", "replay write", "observation tensor", "learning step")


def timed_compiled(acc: dict[str, float]) -> Any:
    """``fast.compiled`` whose functions add their wall time to ``acc["graph"]``."""
    real = fast.compiled

    def compiled(*args: Any, **kw: Any) -> Any:
        fn = real(*args, **kw)

        def call(*a: Any) -> Any:
            t0 = time.perf_counter()
            out = fn(*a)
            acc["graph"] += time.perf_counter() - t0
            return out
        return call
    return compiled


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=1, help="train.torch_threads")
    ap.add_argument("--steps", type=int, default=1800, help="timed RL env steps (whole episodes)")
    ap.add_argument("--skip", type=int, default=3, help="RL episodes played before timing")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    acc = {"graph": 0.0}
    fast.compiled = timed_compiled(acc)  # type: ignore[assignment]
    cfg = load_config(PRESET, [f"train.torch_threads={args.threads}", "train.progress_bar=false",
                               "train.checkpoint_every=0", "train.tensorboard=false"])
    parts = np.zeros(len(PARTS))
    with tempfile.TemporaryDirectory() as tmp:
        tr = Trainer(cfg, tmp)
        agent, replay, env = tr.agent, tr.replay, tr.env
        rl_episodes = 0
        while rl_episodes < args.skip:  # the imitation phase, then the first RL episodes
            phase, _, _ = tr.run_episode()
            agent.end_episode(replay)
            tr.episode += 1
            rl_episodes += phase == "rl"
        acc["graph"], steps, t_start = 0.0, 0, time.perf_counter()
        while steps < args.steps:  # Trainer.run_episode's RL loop, each call timed
            agent.begin_episode(replay)
            obs, _ = env.reset(seed=tr.episode)
            obs_t = torch.from_numpy(np.asarray(obs, np.float32))[None]
            done = False
            while not done:
                t0 = time.perf_counter()
                action = agent.act(obs_t)[0].numpy()
                t1 = time.perf_counter()
                next_obs, reward, terminated, truncated, _ = env.step(action)
                t2 = time.perf_counter()
                replay.add(obs, action, float(reward), next_obs, bool(terminated))
                t3 = time.perf_counter()
                done = terminated or truncated
                obs_t = torch.from_numpy(np.asarray(next_obs, np.float32))[None]
                t4 = time.perf_counter()
                agent.learn_step(replay, None if done else obs_t)
                t5 = time.perf_counter()
                parts += (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4)
                steps += 1
                obs = next_obs
            agent.end_episode(replay)
            tr.episode += 1
        wall = time.perf_counter() - t_start
    us: dict[str, float] = {k: float(v) / steps * 1e6 for k, v in zip(PARTS, parts)}
    us["graph (inside the learning step)"] = acc["graph"] / steps * 1e6
    us["rest of the learning step"] = us["learning step"] - us["graph (inside the learning step)"]
    us["loop"] = wall / steps * 1e6 - sum(parts) / steps * 1e6
    total = wall / steps * 1e6
    print(f"{args.threads} torch thread(s), OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY')}: "
          f"{total / 1e3:.3f} ms per RL env step over {steps} steps")
    for k, v in us.items():
        print(f"  {k:34s} {v:8.0f} us  ({v / total:6.1%})")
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

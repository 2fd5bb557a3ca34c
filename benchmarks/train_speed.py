"""Training env steps per second: uuvrl's TD3 (each speed lever) against Stable-Baselines3 and SBX.

Everything trains on ``uuvrl/DepthAttitude-v0`` with the paper's networks (actor 300-200-100,
critics 400-300-200, ReLU), batch 100, lr 1e-3, one update per env step, in one process with
one torch thread and one Numba thread and denormals flushed to zero. After a warm-up of
``--warmup`` uniform-random steps (learning off), the variants run in alternating rounds of
``--chunk`` env steps each, so load from other processes hits them alike; the median round of
each variant is reported. Then the several-seed throughput: 4 seeds as two processes (one per
core, one thread each) each training a 2-seed batch, and as one process training a 4-seed
batch, in seed-steps per second (``uuvrl.learning.seeds``). SBX (JAX) runs if it is installed.

    python benchmarks/train_speed.py [--rounds 3] [--chunk 600] [--json results/bench/train_speed.json]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("XLA_FLAGS", "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym
import numba
import numpy as np
import torch

import uuvrl  # noqa: F401  (registers the envs)
from uuvrl.io import write_json
from uuvrl.learning import fast
from uuvrl.learning.config import Config, apply_overrides, config_from_dict
from uuvrl.learning.trainer import Trainer

ENV_ID = "uuvrl/DepthAttitude-v0"
ACTOR = [300, 200, 100]
CRITIC = [400, 300, 200]

LEVERS: dict[str, list[str]] = {
    "reference (autograd, fused Adam)": [
        "speed.fast_update=false", "speed.compile=false", "speed.matmul_dtype=float32",
        "speed.flush_denormal=false"],
    "+ denormals flushed": [
        "speed.fast_update=false", "speed.compile=false", "speed.matmul_dtype=float32"],
    "+ fast update (hand backward, sampling inside)": [
        "speed.compile=false", "speed.matmul_dtype=float32"],
    "+ bf16 hidden products": ["speed.compile=false", "speed.matmul_dtype=auto"],
    "+ torch.compile (inductor's Python wrapper)": [
        "speed.compile=true", "speed.matmul_dtype=auto", "speed.compile_cpp_wrapper=false",
        "speed.compile_whole_update=false"],
    "+ inductor's C++ wrapper": ["speed.compile=true", "speed.compile_whole_update=false"],
    "+ each step's updates as one graph": ["speed.compile=true", "speed.act_in_update=false"],
    "+ the next action computed in that graph (the default fast path)": ["speed.compile=true"],
}
"""Our variants, each adding one lever to the one above (config overrides)."""
TWO_THREADS = {"fast path, 2 torch threads": ["speed.compile=true", "train.torch_threads=2"]}
"""With ``--two-threads``: the fast path with two threads (helps only on an idle machine)."""
SB3_TWO_THREADS = "Stable-Baselines3 TD3, 2 torch threads"
"""With ``--two-threads``: SB3 at torch's default thread count here, the like-for-like peer."""


def process_settings() -> None:
    torch.set_num_threads(1)
    numba.set_num_threads(1)  # type: ignore[attr-defined]
    torch.set_flush_denormal(True)


def td3_config(warmup: int, *extra: str) -> Config:
    """TD3 with the paper's networks and one update per env step."""
    base = config_from_dict({
        "env": {"task": "task1", "scenario": "random", "max_steps": 600},
        "algo": {"name": "td3", "actor_hidden": ACTOR, "critic_hidden": CRITIC, "batch_size": 100,
                 "actor_lr": 1e-3, "critic_lr": 1e-3, "updates_per_step": 1, "warmup_steps": warmup,
                 "buffer_size": 120_000, "m_min": 0},
        "train": {"episodes": 100_000, "progress_bar": False, "tensorboard": False,
                  "checkpoint_every": 0},
    })
    return apply_overrides(base, list(extra))


class Ours:
    """One uuvrl Trainer (TD3, one update per step) played in chunks of env steps."""

    def __init__(self, overrides: list[str], warmup: int, tmp: Path) -> None:
        self.cfg = td3_config(warmup, *overrides)
        self.trainer = Trainer(self.cfg, tmp)
        process_settings()  # the Trainer set its own; keep every variant alike ...
        self.flush = self.cfg.speed.flush_denormal  # ... except the denormal lever itself
        self.threads = self.cfg.train.torch_threads  # ... and the thread count
        while len(self.trainer.replay) < warmup:
            self.trainer.run_episode()
            self.trainer.episode += 1

    def run(self, steps: int) -> float:
        """Env steps/s over at least ``steps`` steps of whole episodes."""
        torch.set_flush_denormal(self.flush)
        torch.set_num_threads(self.threads)
        done, t0 = 0, time.perf_counter()
        while done < steps:
            n = self.trainer.run_episode()[0].steps
            self.trainer.episode += 1
            done += n
        rate = done / (time.perf_counter() - t0)
        self.trainer.agent.end_episode(self.trainer.replay)
        torch.set_flush_denormal(True)
        torch.set_num_threads(1)
        return rate


class Peer:
    """Stable-Baselines3 or SBX TD3 with the same networks and settings, learning in chunks."""

    def __init__(self, lib: str, warmup: int, threads: int = 1) -> None:
        self.threads = threads
        if lib == "sb3":
            from stable_baselines3 import TD3
            from stable_baselines3.common.noise import NormalActionNoise
        else:
            from sbx import TD3  # type: ignore[no-redef,assignment]
            from stable_baselines3.common.noise import NormalActionNoise
        env = gym.make(ENV_ID)
        n_act = env.action_space.shape[0]  # type: ignore[index]
        self.model = TD3(
            "MlpPolicy", env, learning_rate=1e-3, buffer_size=120_000, learning_starts=warmup,
            batch_size=100, tau=0.005, gamma=0.99, train_freq=1, gradient_steps=1,
            action_noise=NormalActionNoise(np.zeros(n_act), 0.1 * np.ones(n_act)),
            policy_delay=2, target_policy_noise=0.3, target_noise_clip=0.5,
            policy_kwargs={"net_arch": {"pi": ACTOR, "qf": CRITIC}}, seed=0, device="cpu",
        )
        self.model.learn(warmup + 200)  # warm-up steps, then a few updates (JIT for SBX)

    def run(self, steps: int) -> float:
        torch.set_num_threads(self.threads)
        t0 = time.perf_counter()
        self.model.learn(steps, reset_num_timesteps=False)
        rate = steps / (time.perf_counter() - t0)
        torch.set_num_threads(1)
        return rate


def seed_batch_worker(n_seeds: int, seconds: float, warmup: int, extra: list[str]) -> float:
    """Seed-steps/s of one process training ``n_seeds`` seeds as a batch (after warm-up)."""
    from uuvrl.learning.seeds import SeedBatchAgent

    process_settings()
    cfg = td3_config(warmup, *extra, f"train.n_seeds={n_seeds}")
    torch.set_num_threads(cfg.train.torch_threads)
    with tempfile.TemporaryDirectory() as tmp:
        tr = Trainer(cfg, tmp)
        agent, envs = tr.lanes, [lane.env for lane in tr.lanes_state]
        assert isinstance(agent, SeedBatchAgent)
        obs = np.stack([e.reset(seed=k)[0] for k, e in enumerate(envs)]).astype(np.float32)

        def tick() -> None:
            phase = agent.phase()
            acts = agent.act_all(torch.from_numpy(obs), phase).numpy()
            for s, e in enumerate(envs):
                nxt, r, term, trunc, _ = e.step(acts[s])
                agent.replays[s].add(obs[s], acts[s], float(r), nxt, bool(term))
                obs[s] = e.reset()[0] if (term or trunc) else nxt
            if phase == "rl":
                agent.train(1)

        while agent.phase() != "rl":
            tick()
        for _ in range(20):  # compile / first calls
            tick()
        ticks, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            tick()
            ticks += 1
        return ticks * n_seeds / (time.perf_counter() - t0)


def several_seeds(seconds: float, warmup: int, extra: list[str]) -> dict[str, float]:
    """4 seeds: two 1-thread processes with 2-seed batches at once, one 4-seed process on one
    thread, and one on two threads (spinning OpenMP workers: ``OMP_WAIT_POLICY=ACTIVE``)."""
    def spawn(n: int, threads: int = 1) -> subprocess.Popen[str]:
        env = {**os.environ, "OMP_WAIT_POLICY": "ACTIVE"} if threads > 1 else None
        sets = [*extra, f"train.torch_threads={threads}"]
        return subprocess.Popen(
            [sys.executable, __file__, "--worker", str(n), "--seconds", str(seconds),
             "--warmup", str(warmup), *[a for e in sets for a in ("--set", e)]],
            stdout=subprocess.PIPE, text=True, env=env)

    procs = [spawn(2), spawn(2)]
    two = [float(p.communicate()[0].strip().splitlines()[-1]) for p in procs]
    one = float(spawn(4).communicate()[0].strip().splitlines()[-1])
    one_two = float(spawn(4, 2).communicate()[0].strip().splitlines()[-1])
    return {"2 processes x 2-seed batch": sum(two), "1 process x 4-seed batch": one,
            "1 process x 4-seed batch, 2 threads": one_two}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--chunk", type=int, default=600, help="env steps per variant per round")
    ap.add_argument("--warmup", type=int, default=1000)
    ap.add_argument("--seconds", type=float, default=20.0, help="several-seed run length, s")
    ap.add_argument("--levers", default="all", help="'all' or 'ends' (reference and full fast path)")
    ap.add_argument("--no-peers", action="store_true", help="skip SB3 and SBX")
    ap.add_argument("--two-threads", action="store_true", help="also the fast path on 2 threads")
    ap.add_argument("--no-seeds", action="store_true", help="skip the several-seed measurement")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--worker", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--set", action="append", default=[], help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        print(seed_batch_worker(args.worker, args.seconds, args.warmup, args.set))
        return
    process_settings()
    load_before = os.getloadavg()
    names = list(LEVERS)
    levers = LEVERS if args.levers == "all" else {k: LEVERS[k] for k in (names[0], names[-1])}
    variants: dict[str, Any] = {}
    t_setup: dict[str, float] = {}
    ours = {**levers, **(TWO_THREADS if args.two_threads else {})}
    with tempfile.TemporaryDirectory() as tmp:
        for i, (name, ov) in enumerate(ours.items()):
            t0 = time.perf_counter()
            variants[name] = Ours(ov, args.warmup, Path(tmp) / f"v{i}")
            variants[name].run(50)  # first updates (and compilation) outside the rounds
            t_setup[name] = time.perf_counter() - t0
        peers = []
        if not args.no_peers:
            peers.append("Stable-Baselines3 TD3")
            if args.two_threads:
                peers.append(SB3_TWO_THREADS)
            try:
                import sbx  # noqa: F401
                peers.append("SBX TD3 (JAX)")
            except ImportError:
                print("SBX is not installed: skipped")
        for name in peers:
            t0 = time.perf_counter()
            variants[name] = Peer("sb3" if name.startswith("Stable") else "sbx", args.warmup,
                                  threads=2 if name == SB3_TWO_THREADS else 1)
            t_setup[name] = time.perf_counter() - t0
        rates: dict[str, list[float]] = {k: [] for k in variants}
        for r in range(args.rounds):
            for name, v in variants.items():
                rates[name].append(v.run(args.chunk))
            line = ", ".join(f"{k[:24]} {v[-1]:.0f}" for k, v in rates.items())
            print(f"round {r + 1}: {line}", flush=True)
    med = {k: statistics.median(v) for k, v in rates.items()}
    fastest = list(levers)[-1]
    out: dict[str, Any] = {
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
        "machine": {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(),
                    "features": fast.cpu_features(), "torch": torch.__version__,
                    "loadavg_before": load_before, "loadavg_after": os.getloadavg()},
        "settings": {"env": ENV_ID, "actor": ACTOR, "critic": CRITIC, "batch": 100, "lr": 1e-3,
                     "updates_per_step": 1, "warmup": args.warmup, "chunk": args.chunk,
                     "rounds": args.rounds, "threads": 1},
        "steps_per_s": {k: {"median": med[k], "rounds": rates[k], "setup_s": t_setup[k]} for k in rates},
    }
    load_after = os.getloadavg()[0]
    print(f"\nenv steps/s, median of {args.rounds} rounds (load {load_before[0]:.2f} -> {load_after:.2f}):")
    for k in rates:
        print(f"  {k:50s} {med[k]:8.1f}   (setup {t_setup[k]:.0f} s)")
    for peer in (p for p in ("Stable-Baselines3 TD3", "SBX TD3 (JAX)") if p in med):
        out.setdefault("ratio_fast_to", {})[peer] = med[fastest] / med[peer]
        print(f"  fast path / {peer}: {med[fastest] / med[peer]:.2f}x")
    two = next(iter(TWO_THREADS))
    if two in med and SB3_TWO_THREADS in med:
        out["ratio_two_threads"] = med[two] / med[SB3_TWO_THREADS]
        print(f"  2 threads each: fast path / SB3 = {out['ratio_two_threads']:.2f}x")
    if two in med and "Stable-Baselines3 TD3" in med:
        out["ratio_two_threads_to_sb3_one_thread"] = med[two] / med["Stable-Baselines3 TD3"]
        print(f"  fast path on 2 threads / SB3 on 1: "
              f"{out['ratio_two_threads_to_sb3_one_thread']:.2f}x")
    if not args.no_seeds:
        extra = LEVERS[fastest]
        seeds = several_seeds(args.seconds, args.warmup, extra)
        out["four_seeds_seed_steps_per_s"] = seeds
        for k, v in seeds.items():
            line = f"  4 seeds, {k}: {v:.1f} seed-steps/s"
            if "Stable-Baselines3 TD3" in med:
                ratio = v / med["Stable-Baselines3 TD3"]
                out.setdefault("four_seeds_ratio_to_one_sb3_run", {})[k] = ratio
                line += f" = {ratio:.2f}x one SB3 run"
            print(line)
    if args.json:
        write_json(args.json, out)
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()

"""The training loop behind ``uuvrl train``: env + expert + agent -> a run folder.

A run folder holds

- ``config.yaml``: the exact resolved config;
- ``progress.csv``: one row per episode (:data:`CSV_COLUMNS`), and TensorBoard events in ``tb/``;
- ``checkpoint.safetensors``: the latest checkpoint (:mod:`uuvrl.learning.checkpoint`), every
  ``train.checkpoint_every`` episodes and at the end;
- at the end: ``actor.safetensors``, ``actor.onnx`` (thrust in N) and ``policy.json``
  (:mod:`uuvrl.learning.export`).

Determinism: every episode's env reset is seeded from (``train.seed``, episode index), and
every other random stream is seeded from ``train.seed`` and checkpointed, so an interrupted run
resumed from its checkpoint writes the same numbers as a straight run (``tests/test_train.py``).
"""

from __future__ import annotations

import csv
import ctypes
import ctypes.util
import dataclasses
import math
import os
import random
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium
import numba
import numpy as np
import torch

import uuvrl  # registers the env ids; its OMP_POLICY_FROM_USER is read below
from uuvrl.controllers.base import batch_info
from uuvrl.controllers.pid import PIDController
from uuvrl.learning import checkpoint as ckpt
from uuvrl.learning.config import Config, config_from_dict, config_to_dict, dump_config
from uuvrl.learning.export import (
    export_onnx,
    policy_metadata,
    save_actor,
    write_policy_json,
)
from uuvrl.learning.il_td3 import ILTD3, make_agent
from uuvrl.learning.networks import Actor
from uuvrl.learning.replay import ReplayBuffer
from uuvrl.learning.td3 import TD3Agent

CSV_COLUMNS = (
    "episode", "env_steps", "phase", "mean_step_reward", "episode_return", "bc_loss",
    "critic_loss", "actor_loss", "mean_q", "wall_s",
)
CHECKPOINT_FILE = "checkpoint.safetensors"
RESUMABLE_KEYS = (
    "train.episodes", "train.checkpoint_every", "train.progress_bar", "train.tensorboard",
    "train.torch_threads", "train.sim_threads", "train.flush_denormal", "algo.fused_adam",
    "algo.fast_update", "algo.compile", "algo.matmul_dtype", "algo.compile_cpp_wrapper",
    "algo.compile_whole_update", "algo.act_in_update", "train.keep_freed_memory",
)
"""Config keys a resumed run may change (everything else must match the checkpoint)."""


@dataclass(frozen=True)
class EpisodeRecord:
    """One row of ``progress.csv``: episode (1-based), env steps so far, phase, rewards, mean
    losses and Q over the episode's updates (NaN where none), wall time since the run began, s."""

    episode: int
    env_steps: int
    phase: str
    mean_step_reward: float
    episode_return: float
    bc_loss: float
    critic_loss: float
    actor_loss: float
    mean_q: float
    wall_s: float


def episode_seed(seed: int, episode: int) -> int:
    """The env reset seed of ``episode`` (0-based) in a run of ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(episode)]).generate_state(1)[0])


def make_env(cfg: Config, **overrides: Any) -> gymnasium.Env:
    """The training env of ``cfg`` (``overrides`` replace env options, e.g. scenario)."""
    return gymnasium.make(cfg.env.env_id, **{**cfg.env.make_kwargs(), **overrides})


def make_expert(env: gymnasium.Env, name: str) -> PIDController:
    """The imitation expert: the paper's PID for the env's task at the env's dt."""
    if name != "paper":
        raise ValueError(f"train.expert {name!r} is not known; allowed: 'paper'")
    return PIDController.for_env(env)


def start_csv(path: Path) -> None:
    """A fresh ``progress.csv`` holding only the header."""
    with path.open("w", newline="") as fh:
        csv.writer(fh).writerow(CSV_COLUMNS)


def append_csv(path: Path, rec: EpisodeRecord) -> None:
    """Append one episode row (floats by ``repr``, so they read back exactly; NumPy scalars as
    plain floats, not ``np.float64(...)``)."""
    row = [repr(float(v)) if isinstance(v, (float, np.floating)) else v for v in dataclasses.astuple(rec)]
    with path.open("a", newline="") as fh:
        csv.writer(fh).writerow(row)


M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
"""glibc's ``mallopt`` parameters (``<malloc.h>``)."""
MMAP_THRESHOLD_MAX = 32 * 2**20
"""The largest mmap threshold glibc accepts on 64-bit Linux."""


def keep_freed_memory() -> bool:
    """Ask glibc's malloc to keep freed memory in the process: allocations up to 32 MiB come
    from the heap (not fresh ``mmap``s) and the heap is never trimmed back to the system. Each
    compiled update allocates its buffers anew; with glibc's defaults many of them arrived as
    fresh pages, each a page fault on first touch (a paper-preset run spent 14 % of its time in
    the kernel, docs/speed.md). Process-wide and not undone. Returns whether it applied (False
    where the C library has no ``mallopt``: macOS, Windows)."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        mallopt = libc.mallopt
    except (OSError, AttributeError):
        return False
    mallopt.argtypes, mallopt.restype = [ctypes.c_int, ctypes.c_int], ctypes.c_int
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_MAX)) and bool(
        mallopt(M_TRIM_THRESHOLD, 2**31 - 1))


def wants_spinning_workers(cfg: Config) -> bool:
    """Whether this run should have spinning OpenMP workers but has the sleeping ones that
    ``import uuvrl`` chose: several torch threads, the serial simulator kernel (no Numba pool
    to spin beside), and ``OMP_WAIT_POLICY=PASSIVE`` not set by the user. The policy is read
    once, when torch loads its OpenMP runtime, so only a new process can change it (``uuvrl
    train`` restarts itself)."""
    return (cfg.train.torch_threads > 1 and cfg.train.sim_threads == 1
            and not uuvrl.OMP_POLICY_FROM_USER
            and os.environ.get("OMP_WAIT_POLICY", "").upper() == "PASSIVE")


def set_process_threads(cfg: Config) -> None:
    """Thread counts, denormal flushing and the allocator setting of this process (``train.*``;
    see docs/speed.md and :func:`keep_freed_memory`).

    With ``sim_threads`` 1 Numba is left alone: the training env steps one vehicle with the
    serial kernel, and ``numba.set_num_threads`` would start Numba's OpenMP pool, whose idle
    workers compete with torch. Otherwise Numba's count is set first: it resets the OpenMP
    thread count that torch reads (set after it, torch ran on every core)."""
    if cfg.train.sim_threads != 1:
        numba.set_num_threads(min(cfg.train.sim_threads, numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]
    torch.set_num_threads(cfg.train.torch_threads)
    if cfg.train.torch_threads > 1 and os.environ.get("OMP_WAIT_POLICY", "").upper() == "PASSIVE":
        warnings.warn(
            f"train.torch_threads={cfg.train.torch_threads} with OMP_WAIT_POLICY=PASSIVE (set by "
            "`import uuvrl` unless you set it): torch's OpenMP workers sleep between the "
            "update's small kernels, and two threads ran the update about 3x slower than one "
            "(docs/speed.md). For a lone run on an idle machine start Python with "
            "OMP_WAIT_POLICY=ACTIVE; otherwise keep train.torch_threads=1.",
            RuntimeWarning, stacklevel=2)
    torch.set_flush_denormal(cfg.train.flush_denormal)
    if cfg.train.keep_freed_memory:
        keep_freed_memory()


def export_run(actor: Actor, env: gymnasium.Env, cfg: Config, run_dir: Path, episodes: int,
               env_steps: int) -> None:
    """Write actor.safetensors, actor.onnx (thrust in N) and policy.json into ``run_dir``."""
    u: Any = env.unwrapped
    actuated = np.asarray(u.actuated_thrusters)
    thrust_limit_n = np.asarray(u.vehicle.thrust_limit_n, dtype=np.float64)[actuated]
    save_actor(actor, run_dir / "actor.safetensors")
    export_onnx(actor, thrust_limit_n, run_dir / "actor.onnx")
    engine = u.engine
    meta = policy_metadata(
        observation_names=engine.observation_names,
        thruster_names=[u.vehicle.thruster_names[i] for i in actuated],
        thrust_limit_n=thrust_limit_n, dt=u.dt, task=u.task.name,
        env_id=cfg.env.env_id, env_options=cfg.env.make_kwargs(),
        algorithm=cfg.algo.name,
        extra={"observation_set": engine.observation, "vehicle": u.vehicle.name,
               "actuated_thrusters": [int(i) + 1 for i in actuated],
               "episodes": episodes, "env_steps": env_steps, "seed": cfg.train.seed},
    )
    write_policy_json(meta, run_dir / "policy.json")


def _diff_keys(a: dict[str, Any], b: dict[str, Any]) -> list[str]:
    out = []
    for section in a.keys() | b.keys():
        sa, sb = a.get(section, {}), b.get(section, {})
        for key in sa.keys() | sb.keys():
            dotted = f"{section}.{key}"
            if dotted not in RESUMABLE_KEYS and sa.get(key) != sb.get(key):
                out.append(f"{dotted} (checkpoint {sa.get(key)!r}, now {sb.get(key)!r})")
    return sorted(out)


class Trainer:
    """Runs ``cfg`` into ``run_dir`` (see the module docstring)."""

    def __init__(self, cfg: Config, run_dir: str | Path, resume: bool = False) -> None:
        self.cfg = cfg
        self.run_dir = Path(run_dir)
        self.resume = resume
        self.checkpoint_path = self.run_dir / CHECKPOINT_FILE
        self.csv_path = self.run_dir / "progress.csv"
        if not resume and (self.checkpoint_path.exists() or self.csv_path.exists()):
            raise ValueError(
                f"run folder {self.run_dir} already holds a run; pass --resume to continue it "
                "or --out to choose another folder"
            )
        set_process_threads(cfg)
        self.seed_batch: Any = None
        """With ``train.n_seeds`` > 1: the :class:`~uuvrl.learning.seeds.SeedBatchTrainer`."""
        if cfg.train.n_seeds > 1:
            if resume:
                raise ValueError("train.n_seeds > 1 runs cannot be resumed; resume one seed's run")
            from uuvrl.learning.seeds import SeedBatchTrainer

            self.seed_batch = SeedBatchTrainer(cfg, self.run_dir, cfg.train.n_seeds)
            return
        seed = cfg.train.seed
        random.seed(seed)
        np.random.seed(seed % 2**32)  # noqa: NPY002 (legacy global stream, for third-party code)
        torch.manual_seed(seed)
        self.env = make_env(cfg)
        u: Any = self.env.unwrapped
        self.obs_dim = int(np.prod(self.env.observation_space.shape or (1,)))
        self.act_dim = int(np.prod(self.env.action_space.shape or (1,)))
        self.actuated = np.asarray(u.actuated_thrusters)
        self.thrust_limit_n = np.asarray(u.vehicle.thrust_limit_n, dtype=np.float64)[self.actuated]
        self.agent: ILTD3 | TD3Agent = make_agent(self.obs_dim, self.act_dim, cfg.resolved_algo(), seed)
        self.replay = ReplayBuffer(cfg.algo.buffer_size, self.obs_dim, self.act_dim, seed + 2)
        self.expert = make_expert(self.env, cfg.train.expert) if cfg.algo.name == "il-td3" else None
        self.episode = 0
        """Episodes completed."""
        self.env_steps = 0
        self.wall_offset_s = 0.0
        """Wall time of the run before this process (resumed runs)."""
        if resume:
            self._load_checkpoint()

    # ---- checkpoints -------------------------------------------------------------------
    def _load_checkpoint(self) -> None:
        tensors, meta = ckpt.load(self.checkpoint_path)
        diff = _diff_keys(meta.get("config", {}), config_to_dict(self.cfg))
        if diff:
            raise ckpt.CheckpointError(
                f"{self.checkpoint_path} was written by a different config: " + "; ".join(diff)
            )
        ckpt.restore(self.agent, self.replay, tensors, meta)
        self.episode = int(meta["episode"])
        self.env_steps = int(meta["env_steps"])
        self.wall_offset_s = float(meta["wall_s"])

    def save_checkpoint(self, wall_s: float) -> None:
        tensors, meta = ckpt.capture(
            self.agent, self.replay,
            {"config": config_to_dict(self.cfg), "episode": self.episode,
             "env_steps": self.env_steps, "wall_s": wall_s},
        )
        ckpt.save(self.checkpoint_path, tensors, meta)

    # ---- one episode ----------------------------------------------------------------------
    def run_episode(self) -> tuple[str, float, int]:
        """Play and learn one episode; returns (phase, return, steps)."""
        agent, replay, env = self.agent, self.replay, self.env
        phase = agent.begin_episode(replay)
        obs, info = env.reset(seed=episode_seed(self.cfg.train.seed, self.episode))
        use_expert = phase == "imitation"
        if use_expert:
            assert self.expert is not None
            self.expert.reset(1)
        ret = 0.0
        steps = 0
        # the tensor the agent acts on; handed to the update before (its graph may compute the
        # action). The expert phase acts on numpy and has no update: no tensor there.
        obs_t = None if use_expert else torch.from_numpy(np.asarray(obs, np.float32))[None]
        while True:
            if obs_t is None:
                action = self.expert.act(obs[None], batch_info(info))[0]  # type: ignore[union-attr]
            else:
                action = agent.act(obs_t)[0].numpy()
            next_obs, reward, terminated, truncated, info = env.step(action)
            replay.add(obs, action, float(reward), next_obs, bool(terminated))
            done = terminated or truncated
            if obs_t is not None:
                obs_t = torch.from_numpy(np.asarray(next_obs, np.float32))[None]
            agent.learn_step(replay, None if done else obs_t)
            ret += float(reward)
            steps += 1
            obs = next_obs
            if done:
                break
        return phase, ret, steps

    # ---- the run --------------------------------------------------------------------------
    def run(self) -> list[EpisodeRecord]:
        """Train to ``train.episodes``; returns the records written by this call (with
        ``train.n_seeds`` > 1: every seed's, one after another, into ``RUN_DIR/seed-N``)."""
        cfg = self.cfg
        if self.seed_batch is not None:
            self.run_dir.mkdir(parents=True, exist_ok=True)
            dump_config(cfg, self.run_dir / "config.yaml")
            return [r for recs in self.seed_batch.run() for r in recs]
        self.run_dir.mkdir(parents=True, exist_ok=True)
        dump_config(cfg, self.run_dir / "config.yaml")
        self._prepare_csv()
        writer = self._tensorboard()
        bar = self._progress_bar()
        t0 = time.perf_counter()
        records: list[EpisodeRecord] = []
        every = cfg.train.checkpoint_every
        try:
            while self.episode < cfg.train.episodes:
                t_ep = time.perf_counter()
                phase, ret, steps = self.run_episode()
                stats = self.agent.end_episode(self.replay)
                self.episode += 1
                self.env_steps += steps
                wall = self.wall_offset_s + time.perf_counter() - t0
                rec = EpisodeRecord(self.episode, self.env_steps, phase, ret / steps, ret,
                                    stats["bc_loss"], stats["critic_loss"], stats["actor_loss"],
                                    stats["mean_q"], wall)
                records.append(rec)
                self._append_csv(rec)
                if writer is not None:
                    for k in CSV_COLUMNS[3:9]:
                        v = getattr(rec, k)
                        if not math.isnan(v):
                            writer.add_scalar(f"train/{k}", v, rec.episode)
                if bar is not None:
                    sps = steps / max(time.perf_counter() - t_ep, 1e-9)
                    loss = rec.bc_loss if phase == "imitation" else rec.critic_loss
                    bar.set_postfix(phase=phase, R=f"{rec.mean_step_reward:.3g}",
                                    loss=f"{loss:.3g}", sps=f"{sps:.0f}")
                    bar.update(1)
                if (every and self.episode % every == 0) or self.episode == cfg.train.episodes:
                    self.save_checkpoint(wall)
        finally:
            if bar is not None:
                bar.close()
            if writer is not None:
                writer.close()
        self.export()
        return records

    def _prepare_csv(self) -> None:
        """Start progress.csv, or on resume keep exactly the rows up to the checkpoint."""
        if not self.resume or not self.csv_path.exists():
            start_csv(self.csv_path)
            return
        with self.csv_path.open(newline="") as fh:
            rows = list(csv.reader(fh))
        kept = [rows[0]] + [r for r in rows[1:] if r and int(r[0]) <= self.episode]
        tmp = self.csv_path.with_name(".progress.csv.tmp")
        with tmp.open("w", newline="") as fh:
            csv.writer(fh).writerows(kept)
        tmp.replace(self.csv_path)

    def _append_csv(self, rec: EpisodeRecord) -> None:
        append_csv(self.csv_path, rec)

    def _tensorboard(self) -> Any:
        if not self.cfg.train.tensorboard:
            return None
        from torch.utils.tensorboard import SummaryWriter

        return SummaryWriter(str(self.run_dir / "tb"), purge_step=self.episode + 1 if self.resume else None)

    def _progress_bar(self) -> Any:
        if not self.cfg.train.progress_bar:
            return None
        from tqdm import tqdm

        return tqdm(total=self.cfg.train.episodes, initial=self.episode, unit="ep",
                    desc=f"{self.cfg.algo.name} {self.cfg.env.task}", dynamic_ncols=True)

    # ---- export ----------------------------------------------------------------------------
    def export(self) -> None:
        """Write actor.safetensors, actor.onnx and policy.json into the run folder."""
        export_run(self.agent.actor, self.env, self.cfg, self.run_dir, self.episode, self.env_steps)


def read_run_config(run_dir: str | Path) -> Config:
    """The resolved config saved in a run folder."""
    import yaml

    path = Path(run_dir) / "config.yaml"
    if not path.exists():
        raise FileNotFoundError(f"no config.yaml in run folder {run_dir}")
    return config_from_dict(yaml.safe_load(path.read_text(encoding="utf-8")))


def evaluate_actor(actor: Actor, cfg: Config, episodes: int = 1, seed: int = 10_000,
                   **env_overrides: Any) -> float:
    """Mean undiscounted return of the deterministic actor over ``episodes`` (env options of
    ``cfg`` with ``env_overrides``)."""
    env = make_env(cfg, **env_overrides)
    total = 0.0
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        done = False
        while not done:
            with torch.no_grad():
                a = actor(torch.from_numpy(np.asarray(obs, np.float32))[None])[0].numpy()
            obs, r, term, trunc, _ = env.step(a)
            total += float(r)
            done = term or trunc
    env.close()
    return total / episodes

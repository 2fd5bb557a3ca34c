"""Several seeds as one batch: S independent learners trained in lockstep, one network set.

The paper's comparisons run each algorithm over several seeds. Run one after another, each
seed pays the full cost of small matrix products; stacked on a leading axis, S seeds' networks
run as one batched product per layer (``fast.td3_steps`` with ``S`` groups), and the Python and
dispatch overhead of an update is paid once for all of them.

- :class:`SeedBatchAgent` builds S agents exactly as separate runs would (``make_agent`` with
  each seed, so the same initial weights and random streams), then stacks their networks:
  actor layers ``(S, in, out)``, critics ``(S * n_critics, in, out)`` seed-major, one Adam state
  per stacked tensor, one replay buffer per seed whose storage is a slice of one
  ``(S, capacity, ...)`` tensor. Index, noise and exploration draws come from each seed's own
  generators, in the order a single run draws them.
- Lockstep: every tick, each seed takes one env step and the batch takes ``updates_per_step``
  updates, so every buffer holds the same number of transitions and every seed is in the same
  phase. The phase is therefore decided per step from the buffer size (Algorithm 1's own
  check) instead of per episode as in :class:`uuvrl.learning.trainer.Trainer`; the two differ
  only for an episode that straddles ``m_min`` / ``warmup_steps`` (never with the paper's
  600-step episodes unless one ends early). BC runs at the end of a seed's episode while the
  run is still in the imitation phase, on that seed's slice only.
- A seed that reaches ``train.episodes`` keeps its actor as it was then (a snapshot) while the
  others finish; the batch keeps stepping it, which changes nothing that is written.

:class:`SeedBatchTrainer` writes one run folder per seed (``RUN_DIR/seed-N``) with the usual
``config.yaml`` (that seed, ``n_seeds`` 1), ``progress.csv``, ``actor.safetensors``,
``actor.onnx`` and ``policy.json``. Checkpoints and resume are single-seed only.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch

from uuvrl.controllers.base import batch_info
from uuvrl.learning import fast
from uuvrl.learning.config import AlgoConfig, Config, dump_config
from uuvrl.learning.il_td3 import make_agent
from uuvrl.learning.networks import Actor
from uuvrl.learning.replay import ReplayBuffer
from uuvrl.learning.td3 import fast_settings


def _zeros_like(ts: Sequence[torch.Tensor]) -> list[torch.Tensor]:
    return [torch.zeros_like(t) for t in ts]


class SeedBatchAgent:
    """S learners of one config, stacked (see the module docstring)."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: AlgoConfig, seeds: Sequence[int],
                 replay_seeds: Sequence[int] | None = None) -> None:
        self.cfg = cfg
        self.seeds = [int(s) for s in seeds]
        self.n_seeds = len(self.seeds)
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)
        members = [make_agent(obs_dim, act_dim, cfg, s) for s in self.seeds]
        td3s = [m.td3 for m in members]
        self.n_critics = td3s[0].qf.n_critics
        self.generators = [t.generator for t in td3s]
        """Each seed's exploration / smoothing noise stream (as in its own run)."""
        self.actor = self._stack_actor([t.actor for t in td3s])
        self.actor_target = self._stack_actor([t.actor_target for t in td3s])
        self.qf = self._stack_critic([t.qf for t in td3s])
        self.qf_target = self._stack_critic([t.qf_target for t in td3s])
        self.actor_adam = self._adam(self.actor)
        self.qf_adam = self._adam(self.qf)
        self.bc_adam = [self._adam([p[s:s + 1] for p in self.actor]) for s in range(self.n_seeds)]
        """Per seed: BC Adam moments (slices of stacked tensors) and its own step count."""
        rs = replay_seeds if replay_seeds is not None else [s + 2 for s in self.seeds]
        cap = cfg.buffer_size
        self.storage = (torch.zeros(self.n_seeds, cap, obs_dim), torch.zeros(self.n_seeds, cap, act_dim),
                        torch.zeros(self.n_seeds, cap), torch.zeros(self.n_seeds, cap, obs_dim),
                        torch.zeros(self.n_seeds, cap))
        self._flat_storage = [t.flatten(0, 1) for t in self.storage]
        """The buffers as (S * capacity, ...) views: what ``fast.td3_steps`` gathers from."""
        self._row_offsets = (torch.arange(self.n_seeds) * cap)[None, :, None]
        self.replays: list[ReplayBuffer] = []
        for s in range(self.n_seeds):
            rb = ReplayBuffer(cap, obs_dim, act_dim, rs[s])
            for name, t in zip(ReplayBuffer.FIELDS, self.storage):
                setattr(rb, name, t[s])  # the buffer writes into the shared storage
            self.replays.append(rb)
        self.lowp = fast.resolve_matmul_dtype(cfg.matmul_dtype)
        self.n_critic_updates = 0
        self.switched = False
        self._stats = torch.zeros(3, self.n_seeds)
        self._n_stats = np.zeros((2, self.n_seeds), dtype=np.int64)
        self._bc_loss = torch.zeros(self.n_seeds)
        self._n_bc = np.zeros(self.n_seeds, dtype=np.int64)

    # ---- stacking ----------------------------------------------------------------------------
    @staticmethod
    def _stack_actor(actors: Sequence[Actor]) -> list[torch.Tensor]:
        linears = [[m for m in a.net if isinstance(m, torch.nn.Linear)] for a in actors]
        out: list[torch.Tensor] = []
        for layer in range(len(linears[0])):
            out.append(torch.stack([lin[layer].weight.detach().t() for lin in linears]).contiguous())
            out.append(torch.stack([lin[layer].bias.detach()[None] for lin in linears]).contiguous())
        return out

    @staticmethod
    def _stack_critic(critics: Sequence[Any]) -> list[torch.Tensor]:
        out: list[torch.Tensor] = []
        for layer in range(len(critics[0].weights)):
            out.append(torch.cat([c.weights[layer].detach() for c in critics]).contiguous())
            out.append(torch.cat([c.biases[layer].detach() for c in critics]).contiguous())
        return out

    @staticmethod
    def _adam(params: Sequence[torch.Tensor]) -> fast.AdamState:
        return (_zeros_like(params), _zeros_like(params),
                [torch.zeros((), dtype=torch.float32) for _ in params])

    def actor_module(self, s: int) -> Actor:
        """Seed ``s``'s actor as a plain :class:`Actor` (a copy)."""
        a = Actor(self.obs_dim, self.act_dim, self.cfg.actor_hidden)
        linears = [m for m in a.net if isinstance(m, torch.nn.Linear)]
        with torch.no_grad():
            for i, lin in enumerate(linears):
                lin.weight.copy_(self.actor[2 * i][s].t())
                lin.bias.copy_(self.actor[2 * i + 1][s, 0])
        return a

    # ---- acting -------------------------------------------------------------------------------
    def phase(self) -> str:
        """The phase of every seed now (lockstep: same buffer sizes)."""
        n = len(self.replays[0])
        if self.cfg.name == "il-td3":
            return "imitation" if n < self.cfg.m_min else "rl"
        return "warmup" if n < self.cfg.warmup_steps else "rl"

    @torch.no_grad()
    def act(self, obs: torch.Tensor, phase: str) -> torch.Tensor:
        """Behaviour actions (S, act_dim) for obs (S, obs_dim) in ``phase`` (not imitation)."""
        if phase == "warmup":
            return torch.stack([torch.rand((1, self.act_dim), generator=g)[0] * 2.0 - 1.0
                                for g in self.generators])
        pre, _ = fast.mlp_forward(obs[:, None], fast.as_layers(self.actor, False))
        a = torch.tanh(pre[:, 0])
        sigma = self.cfg.exploration_noise
        if sigma > 0:
            noise = torch.stack([torch.randn((1, self.act_dim), generator=g)[0] for g in self.generators])
            a = (a + noise * sigma).clamp_(-1.0, 1.0)
        return a

    # ---- learning -----------------------------------------------------------------------------
    def switch_to_rl(self) -> None:
        """IL-TD3's phase switch for every seed: target actor := pre-trained actor, then the
        critic warm-up of :meth:`uuvrl.learning.il_td3.ILTD3.switch_to_rl`."""
        from uuvrl.learning.il_td3 import warmup_rounds

        for t, o in zip(self.actor_target, self.actor):
            t.copy_(o)
        self.switched = True
        for n in warmup_rounds(self.cfg.critic_warmup_updates):
            self.train(n, critic_only=True)
            for t, o in zip(self.qf_target, self.qf):
                t.copy_(o)

    def train(self, n_updates: int, critic_only: bool = False) -> None:
        """``n_updates`` TD3 updates of every seed in one batched call (``critic_only``: as in
        :meth:`uuvrl.learning.td3.TD3.train`)."""
        cfg = self.cfg
        if cfg.name == "il-td3" and not self.switched:
            self.switch_to_rl()
        idx = torch.stack([torch.stack([rb.sample_indices(cfg.batch_size) for rb in self.replays])
                           for _ in range(n_updates)]) if not cfg.target_smoothing else None
        noise = None
        if cfg.target_smoothing:  # per seed: index draw then noise draw, as TD3.train_fast does
            per_seed_idx, per_seed_noise = [], []
            for rb, g in zip(self.replays, self.generators):
                i_s, n_s = [], []
                for _ in range(n_updates):
                    i_s.append(rb.sample_indices(cfg.batch_size))
                    n_s.append(torch.randn((cfg.batch_size, self.act_dim), generator=g))
                per_seed_idx.append(torch.stack(i_s))
                per_seed_noise.append(torch.stack(n_s))
            idx = torch.stack(per_seed_idx, dim=1)  # (k, S, B)
            noise = torch.stack(per_seed_noise, dim=1)  # (k, S, B, a)
        assert idx is not None
        pattern = tuple(not critic_only and (self.n_critic_updates + i + 1) % cfg.policy_delay == 0
                        for i in range(n_updates))
        settings = fast_settings(cfg, pattern, self.n_seeds, False, self.n_critics, self.lowp)
        # row of (seed s, index i) in the flattened buffers: s * capacity + i
        rows = list((idx + self._row_offsets).flatten(1))
        q_sum, a_sum, _ = fast.td3_steps(
            self.actor, self.actor_target, self.qf, self.qf_target, self.actor_adam, self.qf_adam,
            self._flat_storage, rows, None if noise is None else list(noise), **settings)
        self._stats[0::2] += q_sum  # rows: critic loss, actor loss, mean Q_1
        if a_sum is not None:
            self._stats[1] += a_sum
        self._n_stats[0] += n_updates
        self._n_stats[1] += sum(pattern)
        self.n_critic_updates += 0 if critic_only else n_updates

    def bc(self, s: int) -> None:
        """``bc_iterations`` steps of eq. 13 for seed ``s`` only (its slice of the actor)."""
        cfg, rb = self.cfg, self.replays[s]
        params = [p[s:s + 1] for p in self.actor]
        for _ in range(cfg.bc_iterations):
            i = rb.sample_indices(cfg.bc_batch_size)
            reg = fast.bc_step(params, self.bc_adam[s], rb.obs[i][None], rb.actions[i][None],
                               actor_linear=False, l2_coef=cfg.bc_l2_coef, lr=cfg.bc_lr,
                               fused_adam=cfg.fused_adam)
            self._bc_loss[s] += reg[0]
            self._n_bc[s] += 1

    def pop_stats(self, s: int) -> dict[str, float]:
        """Seed ``s``'s mean losses and Q since its last call (NaN where none); resets them."""
        nc, na = self._n_stats[:, s]
        vals = self._stats[:, s].tolist()
        nb = self._n_bc[s]
        out = {
            "bc_loss": float(self._bc_loss[s]) / nb if nb else float("nan"),
            "critic_loss": vals[0] / nc if nc else float("nan"),
            "actor_loss": vals[1] / na if na else float("nan"),
            "mean_q": vals[2] / nc if nc else float("nan"),
        }
        self._stats[:, s] = 0.0
        self._n_stats[:, s] = 0
        self._bc_loss[s] = 0.0
        self._n_bc[s] = 0
        return out


class SeedBatchTrainer:
    """``cfg`` for seeds ``train.seed .. train.seed + n_seeds - 1`` in lockstep, into
    ``run_dir/seed-N`` folders (see the module docstring)."""

    def __init__(self, cfg: Config, run_dir: str | Path, n_seeds: int) -> None:
        from uuvrl.learning.trainer import make_env, make_expert

        self.cfg = cfg
        self.run_dir = Path(run_dir)
        self.seeds = [cfg.train.seed + k for k in range(n_seeds)]
        self.dirs = [self.run_dir / f"seed-{s}" for s in self.seeds]
        for d in self.dirs:
            if (d / "progress.csv").exists():
                raise ValueError(f"run folder {d} already holds a run; choose another --out")
        self.envs = [make_env(cfg) for _ in self.seeds]
        env = self.envs[0]
        self.obs_dim = int(np.prod(env.observation_space.shape or (1,)))
        self.act_dim = int(np.prod(env.action_space.shape or (1,)))
        self.agent = SeedBatchAgent(self.obs_dim, self.act_dim, cfg.resolved_algo(), self.seeds)
        self.experts = ([make_expert(e, cfg.train.expert) for e in self.envs]
                        if cfg.algo.name == "il-td3" else None)

    def run(self) -> list[list[Any]]:
        """Train every seed to ``train.episodes``; returns each seed's episode records."""
        from uuvrl.learning.trainer import (
            EpisodeRecord,
            append_csv,
            episode_seed,
            export_run,
            start_csv,
        )

        cfg, agent = self.cfg, self.agent
        n = len(self.seeds)
        for s, d in enumerate(self.dirs):
            d.mkdir(parents=True, exist_ok=True)
            dump_config(dataclasses.replace(
                cfg, train=dataclasses.replace(cfg.train, seed=self.seeds[s], n_seeds=1)), d / "config.yaml")
            start_csv(d / "progress.csv")
        episode = [0] * n
        env_steps = [0] * n
        ret = [0.0] * n
        steps = [0] * n
        phases = [""] * n
        infos: list[Any] = [None] * n
        obs = np.zeros((n, self.obs_dim), np.float32)
        records: list[list[Any]] = [[] for _ in range(n)]
        finals: list[Actor | None] = [None] * n
        t0 = time.perf_counter()

        def start(s: int) -> None:
            o, info = self.envs[s].reset(seed=episode_seed(self.seeds[s], episode[s]))
            obs[s], infos[s] = o, info
            phases[s] = agent.phase()
            if self.experts is not None:
                self.experts[s].reset(1)

        for s in range(n):
            start(s)
        while any(f is None for f in finals):
            phase = agent.phase()
            if phase == "imitation":
                assert self.experts is not None
                actions = np.stack([self.experts[s].act(obs[s][None], batch_info(infos[s]))[0]
                                    for s in range(n)]).astype(np.float32)
            else:
                actions = agent.act(torch.from_numpy(obs), phase).numpy()
            ended = []
            for s in range(n):
                nxt, r, term, trunc, info = self.envs[s].step(actions[s])
                agent.replays[s].add(obs[s], actions[s], float(r), nxt, bool(term))
                ret[s] += float(r)
                steps[s] += 1
                obs[s], infos[s] = nxt, info
                if term or trunc:
                    ended.append(s)
            if phase == "rl":
                agent.train(cfg.algo.updates_per_step)
            for s in ended:
                if phases[s] == "imitation" and agent.phase() == "imitation":
                    agent.bc(s)
                stats = agent.pop_stats(s)
                episode[s] += 1
                env_steps[s] += steps[s]
                if finals[s] is None:
                    rec = EpisodeRecord(episode[s], env_steps[s], phases[s], ret[s] / steps[s], ret[s],
                                        stats["bc_loss"], stats["critic_loss"], stats["actor_loss"],
                                        stats["mean_q"], time.perf_counter() - t0)
                    records[s].append(rec)
                    append_csv(self.dirs[s] / "progress.csv", rec)
                    if episode[s] == cfg.train.episodes:
                        finals[s] = agent.actor_module(s)
                ret[s], steps[s] = 0.0, 0
                start(s)
        for s in range(n):
            actor = finals[s]
            assert actor is not None
            export_run(actor, self.envs[s], dataclasses.replace(
                cfg, train=dataclasses.replace(cfg.train, seed=self.seeds[s], n_seeds=1)),
                self.dirs[s], episodes=cfg.train.episodes, env_steps=records[s][-1].env_steps)
        return records

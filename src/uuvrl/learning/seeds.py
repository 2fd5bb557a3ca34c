"""Several seeds as one batch: S independent learners trained in lockstep, one network set.

The paper's comparisons run each algorithm over several seeds. Run one after another, each
seed pays the full cost of small matrix products; stacked on a leading axis, S seeds' networks
run as one batched product per layer (``fast.td3_steps`` with ``S`` groups), and the Python and
dispatch overhead of an update is paid once for all of them.

- :class:`SeedBatchAgent` builds S agents exactly as separate runs would (a ``TD3`` with
  each seed, so the same initial weights and random streams), then stacks their networks:
  actor layers ``(S, in, out)``, critics ``(S * n_critics, in, out)`` seed-major, one Adam state
  per stacked tensor, one replay buffer per seed whose storage is a slice of one
  ``(S, capacity, ...)`` tensor. Index, noise and exploration draws come from each seed's own
  generators, in the order a single run draws them.
- Lockstep: every tick, each seed takes one env step and the batch takes ``updates_per_step``
  updates, so every buffer holds the same number of transitions and every seed is in the same
  phase. The phase is therefore decided per step from the buffer size (Algorithm 1's own
  check) instead of per episode as separate learners do; the two differ
  only for an episode that straddles ``m_min`` / ``warmup_steps`` (never with the paper's
  600-step episodes unless one ends early). BC runs at the end of each seed's episode that
  began in the imitation phase, on that seed's slice only.
- A seed that reaches ``train.episodes`` keeps its actor as it was then (a snapshot) while the
  others finish; the batch keeps stepping it, which changes nothing that is written.

It is the TD3 family's :class:`~uuvrl.learning.protocol.SeedLanes` (registered for
``td3``, ``ddpg`` and ``il-td3`` with ``speed.fast_update`` on): the one training loop
(:mod:`uuvrl.learning.trainer`) drives it like any learner's lanes, and checkpoints it through
:meth:`SeedBatchAgent.state`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import torch

from uuvrl.learning import fast, registry
from uuvrl.learning.config import AlgoConfig, Config, SpeedConfig
from uuvrl.learning.il_td3 import warmup_rounds
from uuvrl.learning.networks import Actor
from uuvrl.learning.replay import ReplayBuffer
from uuvrl.learning.td3 import TD3, burning_in, fast_settings


def _zeros_like(ts: Sequence[torch.Tensor]) -> list[torch.Tensor]:
    return [torch.zeros_like(t) for t in ts]


class SeedBatchAgent:
    """S learners of one config, stacked (see the module docstring)."""

    lockstep = True

    def __init__(self, obs_dim: int, act_dim: int, cfg: AlgoConfig, seeds: Sequence[int],
                 replay_seeds: Sequence[int] | None = None, speed: SpeedConfig | None = None) -> None:
        self.cfg = cfg
        self.speed = speed if speed is not None else SpeedConfig()
        self.seeds = [int(s) for s in seeds]
        self.n_seeds = len(self.seeds)
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)
        self.imitation = "imitation" in registry.get(cfg.name).expert_phases
        """IL-TD3: an imitation phase (BC) before the buffer holds ``m_min``; else a warm-up."""
        td3s = [TD3(obs_dim, act_dim, cfg, s, self.speed) for s in self.seeds]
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
        self.lowp = fast.resolve_matmul_dtype(self.speed.matmul_dtype)
        self.n_critic_updates = 0
        self.switched = False
        self._stats = torch.zeros(3, self.n_seeds)
        self._n_stats = np.zeros((2, self.n_seeds), dtype=np.int64)
        self._bc_loss = torch.zeros(self.n_seeds)
        self._n_bc = np.zeros(self.n_seeds, dtype=np.int64)
        self._episode_phase = [""] * self.n_seeds
        self._step_phase = ""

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
        if self.imitation:
            return "imitation" if n < self.cfg.m_min else "rl"
        return "warmup" if n < self.cfg.warmup_steps else "rl"

    @torch.no_grad()
    def act_all(self, obs: torch.Tensor, phase: str) -> torch.Tensor:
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
        if self.imitation and not self.switched:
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
        settings = fast_settings(cfg, self.speed, pattern, self.n_seeds, False, self.n_critics, self.lowp,
                                 self.n_critic_updates)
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
                               fused_adam=self.speed.fused_adam)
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


    # ---- checkpoints -------------------------------------------------------------------------
    def _tensor_sets(self) -> dict[str, list[torch.Tensor]]:
        """Every stacked tensor of the batch's learning state, by name (views, not copies)."""
        sets = {"actor": self.actor, "actor_target": self.actor_target, "qf": self.qf,
                "qf_target": self.qf_target}
        adams = {"actor_adam": self.actor_adam, "qf_adam": self.qf_adam,
                 **{f"bc_adam.{s}": a for s, a in enumerate(self.bc_adam)}}
        for name, (m, v, steps) in adams.items():
            sets.update({f"{name}.m": m, f"{name}.v": v, f"{name}.step": steps})
        return sets

    def state(self) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
        """(tensors, JSON record) of the whole batch for a checkpoint: stacked networks and
        targets, Adam moments, each seed's generator and replay buffer, the counters."""
        tensors = {f"batch.{name}.{i}": t.detach().clone().contiguous()
                   for name, ts in self._tensor_sets().items() for i, t in enumerate(ts)}
        for s, (g, rb) in enumerate(zip(self.generators, self.replays)):
            tensors[f"batch.generator.{s}"] = g.get_state()
            tensors.update({f"lane.{s}.{k}": v for k, v in rb.tensors().items()})
        meta = {"n_seeds": self.n_seeds, "n_critic_updates": self.n_critic_updates,
                "switched": self.switched, "replay": [rb.counters() for rb in self.replays]}
        return tensors, meta

    def load_state(self, tensors: dict[str, torch.Tensor], meta: dict[str, Any]) -> None:
        """Put what :meth:`state` recorded back, in place (the fast path and the buffers hold
        views of these tensors)."""
        if int(meta["n_seeds"]) != self.n_seeds:
            raise ValueError(f"the checkpoint holds {meta['n_seeds']} seeds, this batch {self.n_seeds}")
        with torch.no_grad():
            for name, ts in self._tensor_sets().items():
                for i, t in enumerate(ts):
                    src = tensors[f"batch.{name}.{i}"]
                    if src.shape != t.shape:
                        raise ValueError(f"batch.{name}.{i} has shape {tuple(src.shape)}, "
                                         f"this batch {tuple(t.shape)}")
                    t.copy_(src)
        for s, (g, rb) in enumerate(zip(self.generators, self.replays)):
            g.set_state(tensors[f"batch.generator.{s}"].clone())
            prefix = f"lane.{s}."
            rb.load({k[len(prefix):]: v for k, v in tensors.items() if k.startswith(prefix)},
                    meta["replay"][s])
        self.n_critic_updates = int(meta["n_critic_updates"])
        self.switched = bool(meta["switched"])

    # ---- the training loop's SeedLanes --------------------------------------------------------
    def replay(self, s: int) -> ReplayBuffer:
        return self.replays[s]

    def begin_episode(self, s: int) -> str:
        """The phase of seed ``s``'s new episode (the batch's phase now)."""
        self._episode_phase[s] = self.phase()
        return self._episode_phase[s]

    def acting_phases(self) -> list[str]:
        """Every seed acts in the batch's phase of this step (see the module docstring)."""
        self._step_phase = self.phase()
        return [self._step_phase] * self.n_seeds

    def act(self, obs: torch.Tensor, lanes: Sequence[int]) -> torch.Tensor:
        """Behaviour actions of every seed (lockstep: ``lanes`` is all of them)."""
        if list(lanes) != list(range(self.n_seeds)):
            raise ValueError(f"a seed batch acts for all {self.n_seeds} seeds at once, "
                             f"got lanes {list(lanes)}")
        return self.act_all(obs, self._step_phase)

    def learn_step(self, lanes: Sequence[int], next_obs: Sequence[torch.Tensor | None]) -> None:
        """``updates_per_step`` updates of every seed in the RL phase."""
        if self._step_phase != "rl":
            return
        n = self.cfg.updates_per_step
        if not self.imitation and burning_in(self.cfg, len(self.replays[0])):  # lockstep: one length
            self.train(n, critic_only=True)
            with torch.no_grad():
                torch._foreach_lerp_(self.qf_target, self.qf, 1.0 - (1.0 - self.cfg.tau) ** n)
            return
        self.train(n)

    def end_episode(self, s: int) -> dict[str, float]:
        """BC for seed ``s`` after an episode that began in the imitation phase (as a single
        IL-TD3 run does, the last one before the switch included), then its statistics."""
        if self._episode_phase[s] == "imitation":
            self.bc(s)
        return self.pop_stats(s)

    def actor_of(self, s: int) -> Actor:
        return self.actor_module(s)


def seed_batch_factory(cls: type[SeedBatchAgent] = SeedBatchAgent) -> registry.SeedBatchFactory:
    """The registry's several-seeds factory for a stacked batch class: ``cls`` on the fast path,
    None otherwise (the loop then trains separate learners)."""
    def make(obs_dim: int, act_dim: int, cfg: Config, seeds: Sequence[int]) -> SeedBatchAgent | None:
        speed = cfg.resolved_speed()
        if not speed.fast_update:
            return None
        return cls(obs_dim, act_dim, cfg.algo, seeds, speed=speed)
    return make


make_seed_batch = seed_batch_factory()
"""The TD3 family's stacked batch (td3, ddpg, il-td3)."""
for _name in ("td3", "ddpg", "il-td3"):
    registry.register_seed_batch(_name, make_seed_batch)

"""TD3 (Fujimoto et al. 2018; paper eq. 15-23), with DDPG as three switches off.

One update (:meth:`TD3.update`) on a mini-batch of N transitions:

1. target (eq. 15-16): ``F' = clip(pi_theta'(s') + clipped_noise, -1, 1)`` with
   ``clipped_noise = clip(N(0, sigma~^2), -c, c)``; ``y = r + gamma (1 - terminated) min_j Q'_j(s', F')``
   (only ``terminated`` masks the bootstrap: a time-limit truncation still bootstraps);
2. critics (eq. 17-20): each ``qf_j`` regresses onto ``y`` by mean squared error, one Adam step
   for the batched ensemble (the sum of the members' losses has the members' gradients);
3. every ``policy_delay``-th critic update, the actor ascends ``Q_1(s, pi_theta(s))`` (eq. 21) and
   the targets move by ``tau`` (eq. 22-23).

DDPG is the same update with ``twin_critics=False`` (one critic, the min is that critic),
``target_smoothing=False`` (``F' = pi_theta'(s')``) and ``policy_delay=1``.

Losses and mean Q are accumulated as detached tensors; :meth:`TD3.pop_stats` reads them once
(one host sync per episode, none per update).
"""

from __future__ import annotations

import copy
from typing import Any

import torch
import torch.nn.functional as F

from uuvrl.learning import fast, registry
from uuvrl.learning.config import AlgoConfig, Config, SpeedConfig
from uuvrl.learning.networks import Actor, EnsembleCritic
from uuvrl.learning.replay import Batch, ReplayBuffer


def clipped_noise(standard_normal: torch.Tensor, sigma: float, clip: float) -> torch.Tensor:
    """Target policy smoothing noise ``clip(sigma * eps, -clip, clip)`` for ``eps ~ N(0, 1)``."""
    return (standard_normal * sigma).clamp(-clip, clip)


def td_target(
    rewards: torch.Tensor, terminated: torch.Tensor, q_next: torch.Tensor, gamma: float
) -> torch.Tensor:
    """Eq. 16: ``r + gamma (1 - terminated) min_j q_next[j]``; q_next (n_critics, B) -> (B,)."""
    return rewards + gamma * (1.0 - terminated) * q_next.min(dim=0).values


def make_adam(params: list[torch.nn.Parameter], lr: float, fused: bool) -> torch.optim.Adam:
    """Adam, fused when asked for and available (same maths, one kernel per step)."""
    if fused:
        try:
            return torch.optim.Adam(params, lr=lr, fused=True)
        except (RuntimeError, TypeError):  # pragma: no cover - builds without the fused kernel
            pass
    return torch.optim.Adam(params, lr=lr)


def lr_scale(cfg: AlgoConfig, n_critic_updates: int) -> float:
    """The share of ``actor_lr`` and ``critic_lr`` an update uses after ``n_critic_updates``
    counted updates: 1 until ``lr_decay_updates`` is set, then falling linearly to
    ``lr_final_fraction`` at ``lr_decay_updates`` and staying there."""
    if cfg.lr_decay_updates == 0:
        return 1.0
    done = min(1.0, n_critic_updates / cfg.lr_decay_updates)
    return 1.0 - (1.0 - cfg.lr_final_fraction) * done


def actor_lr_ramp(cfg: AlgoConfig, n_critic_updates: int) -> float:
    """The share of the (decayed) ``actor_lr`` an update uses after ``n_critic_updates`` counted
    updates: rising linearly from 0 to 1 over ``actor_lr_warmup_updates``, 1 when that is 0."""
    if cfg.actor_lr_warmup_updates == 0:
        return 1.0
    return min(1.0, n_critic_updates / cfg.actor_lr_warmup_updates)


def fast_settings(cfg: AlgoConfig, speed: SpeedConfig, pattern: tuple[bool, ...], n_seeds: int,
                  actor_linear: bool, n_critics: int, lowp: bool, n_critic_updates: int = 0
                  ) -> dict[str, Any]:
    """Keyword arguments of :func:`uuvrl.learning.fast.td3_steps` from ``algo`` and ``speed``
    (one seed's :class:`TD3` and ``seeds.SeedBatchAgent`` alike), the learning rates at
    ``n_critic_updates`` (:func:`lr_scale`, :func:`actor_lr_ramp`; one rate for the call's
    updates)."""
    scale = lr_scale(cfg, n_critic_updates)
    ramp = actor_lr_ramp(cfg, n_critic_updates)
    return dict(
        pattern=pattern, n_seeds=n_seeds, actor_linear=actor_linear, n_critics=n_critics,
        gamma=cfg.gamma, policy_noise=cfg.policy_noise, noise_clip=cfg.noise_clip, tau=cfg.tau,
        actor_lr=cfg.actor_lr * scale * ramp, critic_lr=cfg.critic_lr * scale, lowp=lowp,
        fused_adam=speed.fused_adam,
        compile_grads=bool(speed.compile), cpp_wrapper=speed.compile_cpp_wrapper,
        whole_graph=bool(speed.compile if speed.compile_whole_update is None
                         else speed.compile_whole_update),
    )


class TD3:
    """Actor, twin critics, their targets and optimisers, and the TD3/DDPG update (``speed``:
    how the update runs, :class:`~uuvrl.learning.config.SpeedConfig`; same results)."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: AlgoConfig, seed: int = 0,
                 speed: SpeedConfig | None = None) -> None:
        self.cfg = cfg
        self.speed = speed if speed is not None else SpeedConfig()
        self.obs_dim = int(obs_dim)
        self.act_dim = int(act_dim)
        torch.manual_seed(seed)  # network initialisation
        self.actor = Actor(obs_dim, act_dim, cfg.actor_hidden)
        self.actor_target = copy.deepcopy(self.actor).requires_grad_(False)
        self.qf = EnsembleCritic(obs_dim, act_dim, cfg.critic_hidden, 2 if cfg.twin_critics else 1)
        self.qf_target = copy.deepcopy(self.qf).requires_grad_(False)
        self.actor_optimizer = make_adam(list(self.actor.parameters()), cfg.actor_lr, self.speed.fused_adam)
        self.qf_optimizer = make_adam(list(self.qf.parameters()), cfg.critic_lr, self.speed.fused_adam)
        self.generator = torch.Generator().manual_seed(int(seed) + 1)
        """Exploration and target-smoothing noise stream."""
        self.n_critic_updates = 0
        self.n_actor_updates = 0
        self._actor_params = list(self.actor.parameters())
        self.lowp = fast.resolve_matmul_dtype(self.speed.matmul_dtype)
        """Whether the fast update runs hidden products in bf16 (``speed.matmul_dtype``)."""
        self._prepared: tuple[torch.Tensor, torch.Tensor] | None = None
        """(obs, the actor's actions for it) computed by the last update's graph, for :meth:`act`."""
        self._reset_stats()

    # ---- acting ------------------------------------------------------------------------
    @torch.no_grad()
    def act(self, obs: torch.Tensor, explore: bool) -> torch.Tensor:
        """Actions (N, act_dim) in [-1, 1] for obs (N, obs_dim); with ``explore`` add
        N(0, exploration_noise^2) and clip (eq. 12). The actor's layers are applied as the
        module applies them (``F.linear``, ReLU, tanh), without its per-module call overhead:
        this runs once per env step. When the last update was given this very ``obs`` tensor
        (:meth:`train`'s ``next_obs``), its graph already computed the actions: they are used."""
        prepared, self._prepared = self._prepared, None
        if prepared is not None and prepared[0] is obs:
            a = prepared[1]
        else:
            ps = self._actor_params
            x = obs
            for i in range(0, len(ps) - 2, 2):
                x = F.relu(F.linear(x, ps[i], ps[i + 1]))
            a = torch.tanh(F.linear(x, ps[-2], ps[-1]))
        if explore and self.cfg.exploration_noise > 0:
            a = (a + torch.randn(a.shape, generator=self.generator) * self.cfg.exploration_noise)
            a = a.clamp_(-1.0, 1.0)
        return a

    def random_actions(self, n: int) -> torch.Tensor:
        """Uniform actions in [-1, 1] (n, act_dim) for the TD3/DDPG warm-up."""
        return torch.rand((n, self.act_dim), generator=self.generator) * 2.0 - 1.0

    # ---- update ------------------------------------------------------------------------
    @torch.no_grad()
    def target(self, batch: Batch, standard_normal: torch.Tensor | None = None) -> torch.Tensor:
        """TD target y (B,) of eq. 15-16. ``standard_normal`` (B, act_dim) is the N(0, 1) draw
        behind the smoothing noise (sampled from the agent's generator unless given, as tests
        do); unused when target smoothing is off."""
        next_actions = self.actor_target(batch.next_obs)
        if self.cfg.target_smoothing:
            if standard_normal is None:
                standard_normal = torch.randn(next_actions.shape, generator=self.generator)
            noise = clipped_noise(standard_normal, self.cfg.policy_noise, self.cfg.noise_clip)
            next_actions = (next_actions + noise).clamp_(-1.0, 1.0)
        q_next = self.qf_target(batch.next_obs, next_actions)
        return td_target(batch.rewards, batch.terminated, q_next, self.cfg.gamma)

    def update(self, batch: Batch, critic_only: bool = False) -> None:
        """One critic update; every ``policy_delay``-th also an actor and a soft target update.
        ``critic_only``: the critic update alone, not counted (see :meth:`train`)."""
        y = self.target(batch)
        q = self.qf(batch.obs, batch.actions)  # (n_critics, B)
        qf_loss = (q - y).square().mean(dim=1).sum()
        self.qf_optimizer.zero_grad(set_to_none=True)
        qf_loss.backward()
        self.qf_optimizer.step()
        self._stats[0] += qf_loss.detach()
        self._stats[2] += q.detach()[0].mean()
        self._n_stats[0] += 1
        if critic_only:
            return
        self.n_critic_updates += 1
        if self.n_critic_updates % self.cfg.policy_delay == 0:
            actor_loss = self.actor_loss(batch.obs)
            # gradients for the actor only: the critic's weight gradients are not computed
            grads = torch.autograd.grad(actor_loss, self._actor_params)
            for p, g in zip(self._actor_params, grads):
                p.grad = g
            self.actor_optimizer.step()
            self.n_actor_updates += 1
            self._stats[1] += actor_loss.detach()
            self._n_stats[1] += 1
            self.soft_update()

    def actor_loss(self, obs: torch.Tensor) -> torch.Tensor:
        """The deterministic policy gradient's loss ``-Q_1(s, pi(s))`` on a batch of ``obs``."""
        return -self.qf(obs, self.actor(obs), members=1)[0].mean()

    @torch.no_grad()
    def soft_update(self) -> None:
        """Eq. 22-23: ``target <- (1 - tau) target + tau online`` for actor and critics."""
        tau = self.cfg.tau
        for online, target in ((self.actor, self.actor_target), (self.qf, self.qf_target)):
            torch._foreach_lerp_(list(target.parameters()), list(online.parameters()), tau)

    @torch.no_grad()
    def soft_update_critics(self, n_updates: int) -> None:
        """The critics' targets moved as ``n_updates`` soft updates would move them towards the
        current critics (``1 - (1 - tau)^n`` of the way), the actor's target left as it is:
        what the critic-only updates of an actor burn-in are followed by."""
        w = 1.0 - (1.0 - self.cfg.tau) ** n_updates
        torch._foreach_lerp_(list(self.qf_target.parameters()), list(self.qf.parameters()), w)

    def train(self, replay: ReplayBuffer, n_updates: int, critic_only: bool = False,
              next_obs: torch.Tensor | None = None) -> None:
        """``n_updates`` critic updates on fresh mini-batches of ``batch_size`` (the fast path
        when ``speed.fast_update``, else :meth:`update` each time; same draws, same maths).
        ``critic_only``: no actor or soft target updates, and the updates do not count towards
        the policy delay (IL-TD3's critic warm-up). ``next_obs`` (N, obs_dim): the observation
        the agent acts on next; the one-graph fast path (``speed.compile_whole_update``) then
        computes the updated actor's actions for it inside its graph, and :meth:`act` on that
        same tensor uses them (``speed.act_in_update``)."""
        self._prepared = None
        if self.speed.fast_update:
            self.train_fast(replay, n_updates, critic_only, next_obs)
            return
        if self.cfg.lr_decay_updates or self.cfg.actor_lr_warmup_updates:  # one rate a call, as fast
            scale = lr_scale(self.cfg, self.n_critic_updates)
            ramp = actor_lr_ramp(self.cfg, self.n_critic_updates)
            for opt, lr in ((self.qf_optimizer, self.cfg.critic_lr),
                            (self.actor_optimizer, self.cfg.actor_lr * ramp)):
                for group in opt.param_groups:
                    group["lr"] = lr * scale
        for _ in range(n_updates):
            self.update(replay.sample(self.cfg.batch_size), critic_only)

    def _flat(self) -> tuple[list[torch.Tensor], ...]:
        """Flat ``[w0, b0, w1, b1, ...]`` of actor, actor target, critics, critic targets."""
        def ens(m: EnsembleCritic) -> list[torch.Tensor]:
            return [t for pair in zip(m.weights, m.biases) for t in pair]
        return (list(self.actor.parameters()), list(self.actor_target.parameters()),
                ens(self.qf), ens(self.qf_target))

    def _fast_state(self) -> tuple[Any, ...]:
        """:meth:`_flat` and both optimisers' Adam state lists, cached; rebuilt when a
        checkpoint load (or the reference path) has replaced the optimisers' state tensors."""
        c = getattr(self, "_fast_cache", None)
        if c is not None:
            a_state, q_state = self.actor_optimizer.state, self.qf_optimizer.state
            if (a_state.get(c[0][0], {}).get("exp_avg") is c[4][0][0]
                    and q_state.get(c[2][0], {}).get("exp_avg") is c[5][0][0]):
                return c
        actor, actor_target, qf, qf_target = self._flat()
        c = (actor, actor_target, qf, qf_target, fast.adam_state(self.actor_optimizer, actor),
             fast.adam_state(self.qf_optimizer, qf))
        self._fast_cache = c
        return c

    def train_fast(self, replay: ReplayBuffer, n_updates: int, critic_only: bool = False,
                   next_obs: torch.Tensor | None = None) -> None:
        """``n_updates`` updates through :func:`uuvrl.learning.fast.td3_steps`: the same index
        and noise draws as :meth:`update` (in the same order), then one call that gathers the
        batches and runs every update (compiled when ``speed.compile``)."""
        cfg = self.cfg
        idx, noise = [], []
        for _ in range(n_updates):
            idx.append(replay.sample_indices(cfg.batch_size))
            if cfg.target_smoothing:  # (1, B, a): the same draws as (B, a)
                noise.append(torch.randn((1, cfg.batch_size, self.act_dim), generator=self.generator))
        pattern = tuple(not critic_only and (self.n_critic_updates + i + 1) % cfg.policy_delay == 0
                        for i in range(n_updates))
        actor, actor_target, qf, qf_target, actor_adam, qf_adam = self._fast_state()
        settings = fast_settings(cfg, self.speed, pattern, 1, True, self.qf.n_critics, self.lowp,
                                 self.n_critic_updates)
        # one seed: the buffers (capacity, ...) are already the flattened layout, rows = indices
        buffers = (replay.obs, replay.actions, replay.rewards, replay.next_obs, replay.terminated)
        in_graph = self.speed.act_in_update and settings["whole_graph"]
        act_obs = next_obs[None] if next_obs is not None and in_graph else None
        q_sum, a_sum, acts = fast.td3_steps(
            actor, actor_target, qf, qf_target, actor_adam, qf_adam, buffers, idx, noise or None,
            act_obs=act_obs, **settings)
        if acts is not None and next_obs is not None:
            self._prepared = (next_obs, acts[0])
        n_actor = sum(pattern)
        self._stats[0::2] += q_sum  # rows: critic loss, actor loss, mean Q_1
        if a_sum is not None:
            self._stats[1] += a_sum
        self._n_stats[0] += n_updates
        self._n_stats[1] += n_actor
        self.n_critic_updates += 0 if critic_only else n_updates
        self.n_actor_updates += n_actor

    # ---- logging -------------------------------------------------------------------------
    def _reset_stats(self) -> None:
        self._stats = torch.zeros(3, 1)
        """Sums of critic loss, actor loss and mean Q_1 (one seed: the layout of
        ``seeds.SeedBatchAgent``)."""
        self._n_stats = [0, 0]

    def pop_stats(self) -> dict[str, float]:
        """Mean critic loss, actor loss and Q_1 since the last call (NaN where none); resets."""
        nc, na = self._n_stats
        c, a, q = self._stats[:, 0].tolist()  # the one host sync
        out = {
            "critic_loss": c / nc if nc else float("nan"),
            "actor_loss": a / na if na else float("nan"),
            "mean_q": q / nc if nc else float("nan"),
        }
        self._reset_stats()
        return out

    # ---- checkpointing -------------------------------------------------------------------
    def modules(self) -> dict[str, torch.nn.Module]:
        return {"actor": self.actor, "actor_target": self.actor_target, "qf": self.qf,
                "qf_target": self.qf_target}

    def optimizers(self) -> dict[str, torch.optim.Optimizer]:
        return {"actor_optimizer": self.actor_optimizer, "qf_optimizer": self.qf_optimizer}

    def generators(self) -> dict[str, torch.Generator]:
        return {"td3_generator": self.generator}

    def counters(self) -> dict[str, int]:
        return {"n_critic_updates": self.n_critic_updates, "n_actor_updates": self.n_actor_updates}

    def load_counters(self, c: dict[str, int]) -> None:
        self._prepared = None  # a checkpoint replaces the actor
        self.n_critic_updates = int(c["n_critic_updates"])
        self.n_actor_updates = int(c["n_actor_updates"])


class TD3Agent:
    """TD3/DDPG training schedule: uniform-random actions for the warm-up, then TD3.

    The phase is decided at each episode start: ``"warmup"`` while the buffer holds fewer than
    ``warmup_steps`` transitions, ``"rl"`` after (actor + exploration noise, ``updates_per_step``
    critic updates per env step).
    """

    PHASES = ("warmup", "rl")

    def __init__(self, obs_dim: int, act_dim: int, cfg: AlgoConfig, seed: int = 0,
                 speed: SpeedConfig | None = None) -> None:
        self.cfg = cfg
        self.td3 = TD3(obs_dim, act_dim, cfg, seed, speed)
        self.phase = "warmup"

    @property
    def actor(self) -> Actor:
        return self.td3.actor

    def begin_episode(self, replay: ReplayBuffer) -> str:
        self.phase = "warmup" if len(replay) < self.cfg.warmup_steps else "rl"
        return self.phase

    def act(self, obs: torch.Tensor) -> torch.Tensor:
        """The behaviour action (N, act_dim) for this phase (not for the expert phase)."""
        if self.phase == "warmup":
            return self.td3.random_actions(obs.shape[0])
        return self.td3.act(obs, explore=True)

    def learn_step(self, replay: ReplayBuffer, next_obs: torch.Tensor | None = None) -> None:
        """After each env step: ``updates_per_step`` TD3 updates in the RL phase (``next_obs``:
        what :meth:`act` is called with next, see :meth:`TD3.train`)."""
        if self.phase != "rl":
            return
        n = self.cfg.updates_per_step
        if burning_in(self.cfg, len(replay)):
            self.td3.train(replay, n, critic_only=True)
            self.td3.soft_update_critics(n)
            return
        self.td3.train(replay, n, next_obs=next_obs)

    def end_episode(self, replay: ReplayBuffer) -> dict[str, float]:
        """Per-episode statistics (NaN where a quantity was not trained)."""
        return {"bc_loss": float("nan"), **self.td3.pop_stats()}

    # checkpoint pieces
    def modules(self) -> dict[str, torch.nn.Module]:
        return self.td3.modules()

    def optimizers(self) -> dict[str, torch.optim.Optimizer]:
        return self.td3.optimizers()

    def generators(self) -> dict[str, torch.Generator]:
        return self.td3.generators()

    def counters(self) -> dict[str, int | str | bool]:
        return {**self.td3.counters(), "phase": self.phase}

    def load_counters(self, c: dict) -> None:  # type: ignore[type-arg]
        self.td3.load_counters(c)
        self.phase = str(c["phase"])


def make_td3_agent(obs_dim: int, act_dim: int, cfg: Config, seed: int) -> TD3Agent:
    """The registry's factory of TD3 and DDPG (``algo`` holds the switches between them)."""
    return TD3Agent(obs_dim, act_dim, cfg.algo, seed, cfg.resolved_speed())


def burning_in(algo: AlgoConfig, buffer_len: int) -> bool:
    """Whether the actor burn-in (``algo.actor_burn_in_steps`` after the warm-up) is on at a
    buffer of ``buffer_len`` transitions: critic-only updates, the actor fixed."""
    return buffer_len <= algo.warmup_steps + algo.actor_burn_in_steps and algo.actor_burn_in_steps > 0


def warmup_steps(algo: AlgoConfig) -> int:
    """Env steps of uniform-random actions before the first update."""
    return algo.warmup_steps


TD3_SPEC = registry.register(registry.LearnerSpec(
    name="td3", label="TD3", make=make_td3_agent,
    summary="TD3 (Fujimoto et al. 2018): twin critics, target smoothing, delayed actor updates",
    steps_before_updates=warmup_steps, cost_rank=2,
    presets=("paper/task1-td3.yaml", "paper/task2-td3.yaml"),
))

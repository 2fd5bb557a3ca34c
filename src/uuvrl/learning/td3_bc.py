"""TD3+BC from demonstrations (``td3-bc``): IL-TD3 whose RL phase keeps cloning the PID.

Fujimoto & Gu (2021) add a behaviour-cloning term to TD3's actor loss and normalise the Q term
by its batch scale, so one weight means the same whatever the reward's size::

    L_actor = -lambda Q(s, pi(s)) / mean|Q(s, pi(s))|  +  w * mean ||pi(s_d) - a_d||^2

Here ``s`` is TD3's usual mini-batch from the whole buffer and ``(s_d, a_d)`` a mini-batch of
the PID's demonstrations only (the ``m_min`` transitions of the imitation phase, copied out of
the buffer at the handover, so the FIFO buffer may overwrite them later). Settings:

- ``algo.bc_alpha`` (lambda, Fujimoto's 2.5): weight of the normalised Q term;
- ``algo.bc_weight`` (w, 1): weight of the BC term at the handover;
- ``algo.bc_anneal_episodes`` (0 = kept): w falls linearly to 0 over that many RL episodes, so
  the policy starts as the clone and ends as TD3's;
- ``algo.q_filter`` (false): Nair et al. (2018): clone a demonstration only where the critic
  rates the expert's action above the actor's, ``Q(s_d, a_d) > Q(s_d, pi(s_d))``.

The imitation phase, the handover and the critic warm-up (``algo.critic_warmup_updates``) are
IL-TD3's (:mod:`.il_td3`). The update runs on the reference path (:meth:`TD3.update` with this
actor loss), not the fused fast path: the fast path's hand-written backward knows TD3's loss only.
"""

from __future__ import annotations

import dataclasses

import torch

from uuvrl.learning import registry
from uuvrl.learning.config import AlgoConfig, Config, SpeedConfig
from uuvrl.learning.il_td3 import ILTD3, check_buffer, imitation_steps
from uuvrl.learning.replay import ReplayBuffer
from uuvrl.learning.td3 import TD3


class TD3WithBC(TD3):
    """:class:`TD3` whose actor loss adds the BC term on demonstrations (module docstring)."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: AlgoConfig, seed: int = 0,
                 speed: SpeedConfig | None = None) -> None:
        super().__init__(obs_dim, act_dim, cfg, seed, speed)
        self.demos: tuple[torch.Tensor, torch.Tensor] | None = None
        """(obs, actions) of the demonstrations, set at the handover."""
        self.bc_weight = float(cfg.bc_weight)
        self.demo_generator = torch.Generator().manual_seed(int(seed) + 7)

    def actor_loss(self, obs: torch.Tensor) -> torch.Tensor:
        """The TD3+BC loss (module docstring) on ``obs`` and a demonstration mini-batch."""
        q = self.qf(obs, self.actor(obs), members=1)[0]
        loss = -self.cfg.bc_alpha * q.mean() / q.abs().mean().detach().clamp_min(1e-6)
        if self.demos is None or self.bc_weight <= 0:
            return loss
        d_obs, d_act = self.demos
        idx = torch.randint(0, d_obs.shape[0], (self.cfg.batch_size,), generator=self.demo_generator)
        s, a = d_obs[idx], d_act[idx]
        pi = self.actor(s)
        err = (pi - a).square().sum(dim=1)
        if self.cfg.q_filter:
            with torch.no_grad():
                keep = (self.qf(s, a, members=1)[0] > self.qf(s, pi, members=1)[0]).float()
            err = err * keep
        return loss + self.bc_weight * err.mean()


class TD3BC(ILTD3):
    """IL-TD3's phases with :class:`TD3WithBC` as the RL phase's learner."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: AlgoConfig, seed: int = 0,
                 speed: SpeedConfig | None = None) -> None:
        speed = dataclasses.replace(speed or SpeedConfig(), fast_update=False)
        super().__init__(obs_dim, act_dim, cfg, seed, speed, td3_cls=TD3WithBC)
        self.rl_episodes = 0

    def switch_to_rl(self, replay: ReplayBuffer) -> None:
        n = len(replay)
        assert isinstance(self.td3, TD3WithBC)
        self.td3.demos = (replay.obs[:n].clone(), replay.actions[:n].clone())
        super().switch_to_rl(replay)

    def end_episode(self, replay: ReplayBuffer) -> dict[str, float]:
        stats = super().end_episode(replay)
        if self.phase == "rl":
            self.rl_episodes += 1
            assert isinstance(self.td3, TD3WithBC)
            n = self.cfg.bc_anneal_episodes
            self.td3.bc_weight = self.cfg.bc_weight * (max(0.0, 1.0 - self.rl_episodes / n) if n else 1.0)
        return stats

    def counters(self) -> dict[str, int | str | bool]:
        return {**super().counters(), "rl_episodes": self.rl_episodes}

    def load_counters(self, c: dict) -> None:  # type: ignore[type-arg]
        super().load_counters(c)
        self.rl_episodes = int(c["rl_episodes"])


def make_td3_bc(obs_dim: int, act_dim: int, cfg: Config, seed: int) -> TD3BC:
    """The registry's factory of TD3+BC."""
    return TD3BC(obs_dim, act_dim, cfg.algo, seed, cfg.resolved_speed())


def check_td3_bc(algo: AlgoConfig) -> None:
    check_buffer(algo)
    for key in ("bc_alpha", "bc_weight"):
        if not getattr(algo, key) >= 0:
            raise ValueError(f"algo.{key} must be >= 0, got {getattr(algo, key)}")
    if algo.bc_anneal_episodes < 0:
        raise ValueError(f"algo.bc_anneal_episodes must be >= 0 (0 = kept), got {algo.bc_anneal_episodes}")


TD3_BC_SPEC = registry.register(registry.LearnerSpec(
    name="td3-bc", label="TD3+BC", make=make_td3_bc,
    summary="IL-TD3 whose RL phase keeps a BC term on the PID's demonstrations (Fujimoto & Gu 2021)",
    expert_phases=frozenset({"imitation"}), validate=check_td3_bc,
    steps_before_updates=imitation_steps, cost_rank=1,
))

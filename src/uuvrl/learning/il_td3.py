"""IL-TD3 (paper Algorithm 1): TD3 plus an imitation phase, by composition.

- Imitation phase, while the replay buffer holds fewer than ``m_min`` transitions at an episode's
  start: the PID expert acts (no noise), every transition goes to the buffer, and at the episode's
  end the actor takes ``bc_iterations`` steps of eq. 13 on K pairs (obs, PID action) drawn from
  the buffer. The critics are not trained.
- At the first RL step the target actor is set to the pre-trained actor (the critic targets
  still equal their untrained critics), then TD3 runs unchanged on the same buffer.
- Not in the paper (``algo.critic_warmup_updates``, default 0 = off): before that first RL
  update, the critics take critic-only updates on the demonstrations (:func:`warmup_rounds`),
  so that the actor's first RL gradients come from critics that know the cloned policy's
  values rather than from random ones (results/paper/README.md: without it the first RL
  episodes destroy the cloned policy).

With the paper's m_min = 60,000 and M = 600 the imitation phase is exactly the first 100
episodes. The phase is fixed per episode (the paper checks the buffer size each step; the two
differ by at most one episode when an episode ends early).
"""

from __future__ import annotations

import torch

from uuvrl.learning import registry
from uuvrl.learning.bc import BehaviourCloning
from uuvrl.learning.config import AlgoConfig, Config, SpeedConfig
from uuvrl.learning.networks import Actor
from uuvrl.learning.replay import ReplayBuffer
from uuvrl.learning.td3 import TD3, TD3Agent

WARMUP_ROUND = 100
"""Critic warm-up: updates between copies of the critics into their targets."""


def warmup_rounds(n_updates: int) -> list[int]:
    """IL-TD3's critic warm-up as rounds of at most :data:`WARMUP_ROUND` critic-only updates, the
    target critics set to the critics after each (the target actor is the cloned actor, fixed):
    fitted evaluation of the cloned policy on the demonstrations, before any actor update."""
    return [min(WARMUP_ROUND, n_updates - k) for k in range(0, n_updates, WARMUP_ROUND)]


class ILTD3:
    """Algorithm 1: a :class:`TD3` and a :class:`BehaviourCloning` sharing one actor."""

    PHASES = ("imitation", "rl")

    def __init__(self, obs_dim: int, act_dim: int, cfg: AlgoConfig, seed: int = 0,
                 speed: SpeedConfig | None = None, td3_cls: type[TD3] = TD3) -> None:
        self.cfg = cfg
        self.td3 = td3_cls(obs_dim, act_dim, cfg, seed, speed)
        self.bc = BehaviourCloning(
            self.td3.actor, cfg.bc_lr, cfg.bc_l2_coef, cfg.bc_batch_size, self.td3.speed.fused_adam
        )
        self.phase = "imitation"
        self.switched = False
        """Whether the target actor has been set from the pre-trained actor."""

    @property
    def actor(self) -> Actor:
        return self.td3.actor

    def begin_episode(self, replay: ReplayBuffer) -> str:
        self.phase = "imitation" if len(replay) < self.cfg.m_min else "rl"
        return self.phase

    def act(self, obs: torch.Tensor) -> torch.Tensor:
        """RL-phase behaviour action (eq. 12); the trainer asks the expert in the imitation phase."""
        return self.td3.act(obs, explore=True)

    def switch_to_rl(self, replay: ReplayBuffer) -> None:
        """Phase switch: the target actor starts from the pre-trained actor; with
        ``critic_warmup_updates`` the critics first learn the demonstrations' values."""
        self.td3.actor_target.load_state_dict(self.td3.actor.state_dict())
        for n in warmup_rounds(self.cfg.critic_warmup_updates):
            self.td3.train(replay, n, critic_only=True)
            self.td3.qf_target.load_state_dict(self.td3.qf.state_dict())
        self.switched = True

    def learn_step(self, replay: ReplayBuffer, next_obs: torch.Tensor | None = None) -> None:
        """After each env step of the RL phase: ``updates_per_step`` TD3 updates (``next_obs``:
        what :meth:`act` is called with next, see ``TD3.train``)."""
        if self.phase != "rl":
            return
        if not self.switched:
            self.switch_to_rl(replay)
        self.td3.train(replay, self.cfg.updates_per_step, next_obs=next_obs)

    def end_episode(self, replay: ReplayBuffer) -> dict[str, float]:
        """BC after an imitation episode; returns the episode's losses (NaN where untrained)."""
        if self.phase == "imitation":
            self.bc.train(replay, self.cfg.bc_iterations)
        return {"bc_loss": self.bc.pop_loss(), **self.td3.pop_stats()}

    # checkpoint pieces
    def modules(self) -> dict[str, torch.nn.Module]:
        return self.td3.modules()

    def optimizers(self) -> dict[str, torch.optim.Optimizer]:
        return {**self.td3.optimizers(), "bc_optimizer": self.bc.optimizer}

    def generators(self) -> dict[str, torch.Generator]:
        return self.td3.generators()

    def counters(self) -> dict[str, int | str | bool]:
        return {**self.td3.counters(), "bc_updates": self.bc.n_updates, "phase": self.phase,
                "switched": self.switched}

    def load_counters(self, c: dict) -> None:  # type: ignore[type-arg]
        self.td3.load_counters(c)
        self.bc.n_updates = int(c["bc_updates"])
        self.phase = str(c["phase"])
        self.switched = bool(c["switched"])


def make_agent(obs_dim: int, act_dim: int, cfg: AlgoConfig, seed: int = 0,
               speed: SpeedConfig | None = None) -> ILTD3 | TD3Agent:
    """The TD3-family agent for ``cfg.name``: IL-TD3, or TD3/DDPG (the switches live in ``cfg``)."""
    if cfg.name == "il-td3":
        return ILTD3(obs_dim, act_dim, cfg, seed, speed)
    return TD3Agent(obs_dim, act_dim, cfg, seed, speed)


def make_il_td3(obs_dim: int, act_dim: int, cfg: Config, seed: int) -> ILTD3:
    """The registry's factory of IL-TD3."""
    return ILTD3(obs_dim, act_dim, cfg.algo, seed, cfg.resolved_speed())


def check_buffer(algo: AlgoConfig) -> None:
    """The imitation phase must fit in the buffer (it lasts until the buffer holds ``m_min``)."""
    if algo.m_min > algo.buffer_size:
        raise ValueError(f"algo.m_min ({algo.m_min}) must be <= algo.buffer_size ({algo.buffer_size})")


def imitation_steps(algo: AlgoConfig) -> int:
    """Env steps of the imitation phase (the PID fills the buffer to ``m_min``)."""
    return algo.m_min


IL_TD3_SPEC = registry.register(registry.LearnerSpec(
    name="il-td3", label="IL-TD3", make=make_il_td3,
    summary="the paper's Algorithm 1: behaviour cloning of the PID expert, then TD3",
    expert_phases=frozenset({"imitation"}), validate=check_buffer,
    steps_before_updates=imitation_steps, cost_rank=0,
    presets=("paper/task1-il-td3.yaml", "paper/task2-il-td3.yaml"),
))


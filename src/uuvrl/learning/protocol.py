"""What a learner is to the training loop, for one seed and for several at once.

:class:`Learner` is one seed's algorithm (IL-TD3, TD3, DDPG, or a new one): it names the phase
of each episode, acts, learns after every env step, reports its losses at each episode's end,
and hands its pieces to checkpoints and export. The loop (:mod:`uuvrl.learning.trainer`) owns
the env, the expert and the replay buffer's filling; the learner owns what it learns.

:class:`SeedLanes` is the same for S seeds stepped in lockstep (the seed count is an axis of
the one training loop, not a second loop). :class:`LearnerLanes` makes S lanes from S plain
learners, so every registered learner trains several seeds; a learner family may register a
faster stacked implementation (the TD3 family: :mod:`uuvrl.learning.seeds`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import torch

from uuvrl.learning.checkpoint import agent_parts, load_agent_parts
from uuvrl.learning.replay import ReplayBuffer


@runtime_checkable
class Learner(Protocol):
    """One seed's learning algorithm (see the module docstring).

    Acting and learning: :meth:`begin_episode` names the episode's phase; in the learner's
    expert phases (``LearnerSpec.expert_phases``) the expert acts, otherwise :meth:`act`; after
    every env step the loop stores the transition in ``replay`` and calls :meth:`learn_step`;
    :meth:`end_episode` returns the episode's ``bc_loss``, ``critic_loss``, ``actor_loss`` and
    ``mean_q`` (NaN for what it did not train), the columns of ``progress.csv``.
    Checkpoints: :meth:`modules`, :meth:`optimizers` and :meth:`generators` hold every tensor
    and random stream, :meth:`counters` / :meth:`load_counters` the rest (JSON values).
    Export: :attr:`actor` maps observations to actions in [-1, 1].
    """

    @property
    def actor(self) -> torch.nn.Module: ...

    def begin_episode(self, replay: ReplayBuffer) -> str: ...

    def act(self, obs: torch.Tensor) -> torch.Tensor: ...

    def learn_step(self, replay: ReplayBuffer, next_obs: torch.Tensor | None = None) -> None: ...

    def end_episode(self, replay: ReplayBuffer) -> dict[str, float]: ...

    def modules(self) -> dict[str, torch.nn.Module]: ...

    def optimizers(self) -> dict[str, torch.optim.Optimizer]: ...

    def generators(self) -> dict[str, torch.Generator]: ...

    def counters(self) -> dict[str, Any]: ...

    def load_counters(self, c: dict[str, Any]) -> None: ...


class SeedLanes(Protocol):
    """S seeds of one learner stepped together by the training loop.

    Per env step: :meth:`acting_phases` gives each lane's phase for this step, :meth:`act` the
    actions of the lanes not in an expert phase, the loop steps every env and stores each lane's
    transition in :meth:`replay` ``(s)``, then :meth:`learn_step` for the lanes that stepped.
    When lane ``s``'s episode ends: :meth:`end_episode` (its statistics), then
    :meth:`begin_episode` for its next one.
    """

    n_seeds: int
    lockstep: bool
    """True: every lane must keep stepping until all have finished (one stacked update)."""

    def replay(self, s: int) -> ReplayBuffer: ...

    def begin_episode(self, s: int) -> str: ...

    def acting_phases(self) -> list[str]: ...

    def act(self, obs: torch.Tensor, lanes: Sequence[int]) -> torch.Tensor: ...

    def learn_step(self, lanes: Sequence[int], next_obs: Sequence[torch.Tensor | None]) -> None: ...

    def end_episode(self, s: int) -> dict[str, float]: ...

    def actor_of(self, s: int) -> torch.nn.Module: ...

    def state(self) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
        """(tensors, JSON record) of every lane's learner and buffer, for a checkpoint."""
        ...

    def load_state(self, tensors: dict[str, torch.Tensor], meta: dict[str, Any]) -> None:
        """Put what :meth:`state` recorded back."""
        ...


class LearnerLanes:
    """S lanes of S independent :class:`Learner`\\ s, each with its own replay buffer: every
    registered learner can train several seeds. With one lane it is exactly that learner's run
    (the same calls in the same order); the observation tensor handed to :meth:`learn_step` is
    the one :meth:`act` is called with next, so a learner may prepare its next action."""

    lockstep = False

    def __init__(self, learners: Sequence[Learner], replays: Sequence[ReplayBuffer]) -> None:
        self.learners = list(learners)
        self.replays = list(replays)
        self.n_seeds = len(self.learners)
        self.phases = [""] * self.n_seeds

    def replay(self, s: int) -> ReplayBuffer:
        return self.replays[s]

    def begin_episode(self, s: int) -> str:
        self.phases[s] = self.learners[s].begin_episode(self.replays[s])
        return self.phases[s]

    def acting_phases(self) -> list[str]:
        return list(self.phases)

    def act(self, obs: torch.Tensor, lanes: Sequence[int]) -> torch.Tensor:
        """Actions (len(lanes), act_dim) for ``obs`` (len(lanes), obs_dim), one row per lane."""
        if len(lanes) == 1:
            return self.learners[lanes[0]].act(obs)
        return torch.cat([self.learners[s].act(obs[k:k + 1]) for k, s in enumerate(lanes)])

    def learn_step(self, lanes: Sequence[int], next_obs: Sequence[torch.Tensor | None]) -> None:
        """After an env step of ``lanes``: each one's :meth:`Learner.learn_step` (``next_obs``
        per lane, None where its episode just ended)."""
        for k, s in enumerate(lanes):
            self.learners[s].learn_step(self.replays[s], next_obs[k])

    def end_episode(self, s: int) -> dict[str, float]:
        return self.learners[s].end_episode(self.replays[s])

    def actor_of(self, s: int) -> torch.nn.Module:
        return self.learners[s].actor

    def state(self) -> tuple[dict[str, torch.Tensor], dict[str, Any]]:
        """Each lane's :func:`~uuvrl.learning.checkpoint.agent_parts` under ``lane.S.``."""
        tensors: dict[str, torch.Tensor] = {}
        metas = []
        for s, (learner, replay) in enumerate(zip(self.learners, self.replays)):
            t, m = agent_parts(learner, replay, prefix=f"lane.{s}.")
            tensors.update(t)
            metas.append({**m, "phase": self.phases[s]})
        return tensors, {"n_seeds": self.n_seeds, "lanes": metas}

    def load_state(self, tensors: dict[str, torch.Tensor], meta: dict[str, Any]) -> None:
        if int(meta["n_seeds"]) != self.n_seeds:
            raise ValueError(f"the checkpoint holds {meta['n_seeds']} seeds, these lanes {self.n_seeds}")
        for s, (learner, replay) in enumerate(zip(self.learners, self.replays)):
            load_agent_parts(learner, replay, tensors, meta["lanes"][s], prefix=f"lane.{s}.")
            self.phases[s] = str(meta["lanes"][s]["phase"])

"""The envs and expert of a training run, by seed and episode (read by the loop and by validation).

- :func:`episode_seed`: the env reset seed of a run's k-th episode;
- :func:`make_env`: the training env of a config; :func:`make_learner_env`: that env as the
  learner acts in it (its ``LearnerSpec.wrap_env``, e.g. the residual learner's PID in the loop);
- :func:`make_expert`: the imitation expert (the paper's PID or a named controller).
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

import uuvrl  # noqa: F401  (registers the env ids)
from uuvrl.controllers.base import Controller
from uuvrl.controllers.pid import PIDController
from uuvrl.learning import registry
from uuvrl.learning.config import Config


def episode_seed(seed: int, episode: int) -> int:
    """The env reset seed of ``episode`` (0-based) in a run of ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(episode)]).generate_state(1)[0])


def make_env(cfg: Config, **overrides: Any) -> gymnasium.Env:
    """The training env of ``cfg`` (``overrides`` replace env options, e.g. scenario)."""
    return gymnasium.make(cfg.env.env_id, **{**cfg.env.make_kwargs(), **overrides})


def make_learner_env(cfg: Config, **overrides: Any) -> gymnasium.Env:
    """The env the learner of ``algo.name`` acts in: :func:`make_env`, wrapped by the learner's
    ``LearnerSpec.wrap_env`` where it has one (the residual learner's PID in the loop)."""
    env = make_env(cfg, **overrides)
    wrap = registry.get(cfg.algo.name).wrap_env
    return wrap(env, cfg) if wrap is not None else env


def make_expert(env: gymnasium.Env, name: str) -> Controller:
    """The imitation expert for the env's task at the env's dt: ``paper`` (the paper's PID, in
    the reading that settles on the env's vehicle: :meth:`PIDController.expert_for_env`) or any
    named controller of :mod:`uuvrl.controllers.registry` (``pid-tuned``, ``lqr``, ``mpc``, with
    options as ``NAME:KEY=VALUE,...``)."""
    from uuvrl.controllers.registry import controller_for_env, controller_names, is_controller_spec

    if name == "paper":
        return PIDController.expert_for_env(env)
    if not is_controller_spec(name):
        raise ValueError(f"train.expert {name!r} is not known; allowed: 'paper' or one of "
                         f"{controller_names()} (with options as NAME:KEY=VALUE,...)")
    return controller_for_env(name, env)


__all__ = ["episode_seed", "make_env", "make_expert", "make_learner_env"]

"""Residual TD3 (``residual-td3``): TD3 learning a bounded correction on top of a base controller.

The base is ``algo.residual_base``: the paper's PID (``pid``, the default) or any controller of
:mod:`uuvrl.controllers.registry` (``pid-tuned``, ``lqr``, ``mpc``, with options). Below, "the
PID" stands for whichever base the run names.

The action sent to the thrusters is ``clip(PID(obs, info) + scale * u, -1, 1)`` with
``u = tanh(MLP(obs))`` in [-1, 1] the actor's output and ``scale = algo.residual_scale`` (default
0.3 in normalised action units, 18 N on ODIN). The actor's last layer starts at zero (weights and
bias), so ``u = 0`` and the untrained controller IS the PID: the first learning episode is the
PID plus exploration noise, and learning can only move away from it by what it finds better.

Design (how the PID and TD3 meet):

- **The PID is part of the env the learner acts in.** :class:`ResidualPIDEnv` wraps the training
  env: its action is the residual ``u``; at each step it asks its own PID for the base action
  (from the true ``info``: state, reference, time, exactly as the PID expert and the PID baseline
  see it), adds ``scale * u`` and clips (:func:`uuvrl.controllers.residual.residual_action`, the
  formula evaluation uses too). The learner is then plain TD3 on that env, unchanged, fast path
  and stacked seed batch included; the loop's protocol stays ``act(obs)``, and the replay buffer
  holds ``(s, u, r, s')``.
- **The critic learns Q(s, u) of the residual**, not of the total action. With total actions
  stored, the TD3 target ``Q'(s', clip(PID(s') + scale (pi'(s') + noise)))`` and the actor loss
  ``Q(s, clip(PID(s) + scale pi(s)))`` need the PID's action at every stored s and s' (two more
  replay columns, and the PID's action depends on its integrator, which the observation does not
  hold, so it cannot be recomputed from s'); and the clip would cut the actor's gradient wherever
  the PID saturates (often, in task 1's transients). Storing ``u`` makes the target policy just
  ``pi'(s')``: the PID's part of the next action is the env's business, like the plant's. The
  price is the same in both readings: the PID's integral is state the policy does not observe,
  unless ``algo.residual_observe_base`` appends the base's action of each step to the
  observation: the actor and critic then read
  what that state makes the base do, and so does the deployed controller.
  This is also the set-up measured with Stable-Baselines3 (a PID-in-the-loop wrapper) before
  this module.
- **Noise acts on the residual**: exploration noise (``algo.exploration_noise``) and target
  smoothing (``algo.policy_noise``, ``algo.noise_clip``) are in the actor's units, so a noise
  of 0.1 is 0.1 * scale in action units. The warm-up (``algo.warmup_steps``) draws ``u``
  uniformly in [-1, 1]: the PID plus a uniform correction within +/- scale.
- **Export**: ``actor.onnx`` / ``actor.safetensors`` hold the residual actor (``u``); the run's
  ``policy.json`` records ``"residual": {"base": "pid", "scale": ..., "pid_reading": ...}`` (or
  ``"base": "lqr"``, the spec of another base), and
  :func:`uuvrl.experiments.evaluation.load_controller` loads the run as
  :class:`~uuvrl.controllers.residual.ResidualController` (PID + scale * actor), so
  ``uuvrl evaluate --controller RUN`` and ``uuvrl deploy`` run the controller that was trained.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, SupportsFloat

import gymnasium
import numpy as np
import torch

from uuvrl.controllers.base import Controller, batch_info
from uuvrl.controllers.pid import PIDController
from uuvrl.controllers.residual import check_gate, residual_action, residual_gate, with_base_action
from uuvrl.learning import registry
from uuvrl.learning.config import AlgoConfig, Config, SpeedConfig
from uuvrl.learning.networks import Actor
from uuvrl.learning.seeds import SeedBatchAgent, seed_batch_factory
from uuvrl.learning.td3 import TD3Agent, warmup_steps
from uuvrl.policy_file import BASE_INPUT_PREFIX, RESIDUAL_GATED_MAPPING, RESIDUAL_MAPPING


class ResidualPIDEnv(gymnasium.Wrapper):  # type: ignore[type-arg]
    """The training env with its base controller in the loop (``pid``: the paper's PID unless
    another controller is given): ``step(u)`` sends ``clip(base(obs, info) + scale * u, -1, 1)``
    to the wrapped env (rewards and infos unchanged), ``u`` times the gate of the observation
    where ``gate`` holds its scales (:func:`uuvrl.controllers.residual.residual_gate`).
    :attr:`last_base` and :attr:`last_action` are the base's and the sent action of the last step.

    Observations are the wrapped env's, or with ``observe_base`` the env's followed by the base's
    action for that observation (:func:`~uuvrl.controllers.residual.with_base_action`): the base
    is then asked when the observation arrives (once per observation, as without, plus once for
    an episode's last one) and that action is the one the next ``step`` sends."""

    def __init__(self, env: gymnasium.Env, scale: float, pid: Controller | None = None,  # type: ignore[type-arg]
                 gate: Sequence[float] | None = None, observe_base: bool = False) -> None:
        super().__init__(env)
        if not (math.isfinite(scale) and scale > 0):
            raise ValueError(f"residual scale must be a finite number > 0, got {scale!r}")
        self.scale = float(scale)
        obs_dim = int(np.prod(env.observation_space.shape or (0,)))
        self.gate = None if gate is None else check_gate(gate, obs_dim, "algo.residual_gate")
        self.pid = pid if pid is not None else PIDController.expert_for_env(env)
        self.observe_base = bool(observe_base)
        if self.observe_base:
            space = env.observation_space
            assert isinstance(space, gymnasium.spaces.Box)
            n_act = int(np.prod(env.action_space.shape or (0,)))
            self.observation_space = gymnasium.spaces.Box(
                np.concatenate([space.low, -np.ones(n_act, np.float32)]),
                np.concatenate([space.high, np.ones(n_act, np.float32)]), dtype=np.float32)
        self._obs: Any = None
        self._info: Any = None
        self._base: np.ndarray | None = None
        self.last_base: np.ndarray | None = None
        self.last_action: np.ndarray | None = None

    @property
    def actor_observation_names(self) -> list[str]:
        """The names of what the actor reads: the env's observation entries, then (with
        ``observe_base``) one base-action entry per thruster (``policy.json``'s names)."""
        u: Any = self.env.unwrapped
        names = list(u.engine.observation_names)
        if self.observe_base:
            names += [BASE_INPUT_PREFIX + u.vehicle.thruster_names[i] for i in u.actuated_thrusters]
        return names

    def _seen(self, obs: Any, info: Any) -> Any:
        """What the learner observes for ``obs``; asks the base ahead with ``observe_base``."""
        if not self.observe_base:
            return obs
        self._base = self.pid.act(np.asarray(obs)[None], batch_info(info))[0]
        return with_base_action(obs, self._base)

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self.pid.reset(1)
        self._obs, self._info = obs, info
        return self._seen(obs, info), info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        if self._info is None:
            raise RuntimeError("ResidualPIDEnv.step before reset")
        base = self._base if self.observe_base else \
            self.pid.act(np.asarray(self._obs)[None], batch_info(self._info))[0]
        g = None if self.gate is None else residual_gate(self._obs, self.gate)
        total = residual_action(base, action, self.scale, g)
        obs, reward, terminated, truncated, info = self.env.step(total)
        self.last_base, self.last_action = base, total
        self._obs, self._info = obs, info
        return self._seen(obs, info), reward, terminated, truncated, info


def zero_last_layer(actor: Actor) -> None:
    """Weights and bias of the actor's output layer to 0: its output is tanh(0) = 0."""
    last = [m for m in actor.net if isinstance(m, torch.nn.Linear)][-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.zero_()


class ResidualTD3(TD3Agent):
    """TD3 (:class:`~uuvrl.learning.td3.TD3Agent`) whose actor and target actor start with a
    zero output layer: it acts in :class:`ResidualPIDEnv` (see the module docstring)."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: AlgoConfig, seed: int = 0,
                 speed: SpeedConfig | None = None) -> None:
        super().__init__(obs_dim, act_dim, cfg, seed, speed)
        zero_last_layer(self.td3.actor)
        zero_last_layer(self.td3.actor_target)


class ResidualSeedBatch(SeedBatchAgent):
    """Several seeds of :class:`ResidualTD3` stacked (``train.n_seeds``, fast path): the same
    networks and streams as separate runs, output layers zeroed."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: AlgoConfig, seeds: Sequence[int],
                 replay_seeds: Sequence[int] | None = None, speed: SpeedConfig | None = None) -> None:
        super().__init__(obs_dim, act_dim, cfg, seeds, replay_seeds, speed)
        for layers in (self.actor, self.actor_target):  # [W0, b0, ..., W_last, b_last]
            layers[-2].zero_()
            layers[-1].zero_()


def make_residual_td3(obs_dim: int, act_dim: int, cfg: Config, seed: int) -> ResidualTD3:
    """The registry's factory of ``residual-td3``."""
    return ResidualTD3(obs_dim, act_dim, cfg.algo, seed, cfg.resolved_speed())


def base_controller(env: gymnasium.Env, spec: str) -> Controller:  # type: ignore[type-arg]
    """The base a residual run corrects, for ``env``: ``pid`` is the paper's PID of the env's
    task in the reading that settles on the env's vehicle (:meth:`PIDController.expert_for_env`),
    any other spec the registry's controller."""
    if spec == "pid":
        return PIDController.expert_for_env(env)
    from uuvrl.controllers.registry import controller_for_env

    return controller_for_env(spec, env)


def wrap_env(env: gymnasium.Env, cfg: Config) -> ResidualPIDEnv:  # type: ignore[type-arg]
    """The env ``residual-td3`` acts in: ``env`` with its base controller in the loop."""
    return ResidualPIDEnv(env, cfg.algo.residual_scale, base_controller(env, cfg.algo.residual_base),
                          cfg.algo.residual_gate, cfg.algo.residual_observe_base)


def policy_fields(env: gymnasium.Env, cfg: Config) -> dict[str, Any]:  # type: ignore[type-arg]
    """``policy.json``'s ``residual`` entry: what the exported actor is added to."""
    spec = cfg.algo.residual_base
    entry: dict[str, Any] = {"base": spec, "scale": float(cfg.algo.residual_scale)}
    if spec == "pid":
        pid = env.pid if isinstance(env, ResidualPIDEnv) else PIDController.expert_for_env(env)
        entry["pid_reading"] = pid.config.reading  # type: ignore[attr-defined]
    if cfg.algo.residual_observe_base:
        entry["observe_base"] = True
    if cfg.algo.residual_gate is not None:
        entry["gate"] = [float(v) for v in cfg.algo.residual_gate]
        return {"residual": {**entry, "mapping": RESIDUAL_GATED_MAPPING}}
    return {"residual": {**entry, "mapping": RESIDUAL_MAPPING}}


def check_settings(algo: AlgoConfig) -> None:
    """``algo.residual_scale`` must be a finite number in (0, 2] (2 spans the action range);
    ``algo.residual_base`` a controller spec of the registry that :func:`base_controller` can
    rebuild from ``policy.json`` alone (so not a fault-aware one: a deployed vehicle's fault
    model is unknown)."""
    s = algo.residual_scale
    if not (math.isfinite(s) and 0 < s <= 2):
        raise ValueError(f"algo.residual_scale must be in (0, 2] (action units), got {s!r}")
    from uuvrl.controllers.registry import parse_spec

    try:
        _, options = parse_spec(str(algo.residual_base))
    except ValueError as err:
        raise ValueError(f"algo.residual_base: {err}") from None
    if algo.residual_gate is not None:
        check_gate(algo.residual_gate, where="algo.residual_gate")
    if options.get("fault_aware"):
        raise ValueError(f"algo.residual_base {algo.residual_base!r}: a residual's base is rebuilt "
                         "from policy.json without the env's fault model; drop fault_aware")


RESIDUAL_TD3_SPEC = registry.register(registry.LearnerSpec(
    name="residual-td3", label="Residual TD3", make=make_residual_td3,
    summary="TD3 learning a correction within +/- algo.residual_scale on top of algo.residual_base "
            "(the paper's PID by default)",
    validate=check_settings, steps_before_updates=warmup_steps, cost_rank=1,
    presets=("residual/task1-residual-td3-abs.yaml", "residual/task2-residual-td3.yaml"),
    wrap_env=wrap_env, policy_fields=policy_fields,
))
registry.register_seed_batch("residual-td3", seed_batch_factory(ResidualSeedBatch))

"""A learned correction on top of a base controller: ``action = clip(base + scale * g * r, -1, 1)``.

The residual learner (:mod:`uuvrl.learning.residual`) trains an actor ``r(obs)`` in [-1, 1]
whose output, times ``scale``, is added to a base controller (the paper's PID by default, or a
named controller such as ``lqr``). Its exported actor is therefore a
correction, not a controller: :class:`ResidualController` puts the two back together, and
:func:`residual_action` is the one formula, shared by training (the PID-in-the-loop env) and
evaluation / deployment (this controller), so both apply the same sum and clip.

The optional **gate** ``g`` (``algo.residual_gate``) fades the correction out at the set-point:
``g = min(1, ||obs_i / gate_i||)`` over the observation entries whose gate scale is > 0 (0: the
entry does not count), so ``g = 0`` where every error and rate the gate reads is 0 and ``g = 1``
once any of them reaches its scale. Without it (``g = 1``) a correction that is not exactly 0 at
the set-point moves the equilibrium: with the tuned BlueROV2 PID's roll gains (Kp 25 N m/rad,
Ki 0.11 N m/(rad s)) a 0.5 N m roll moment left there holds the vehicle 0.02 rad off level, and
the integral needs minutes to take it back. With it, the base alone decides where the vehicle
settles; the correction shapes the transients and the response away from the set-point.

``policy.json`` of such a policy carries ``"residual": {"base": "pid", "scale": ...,
"pid_reading": ...}`` or ``{"base": "lqr", ...}`` (:attr:`uuvrl.policy_file.PolicyFile.residual`);
:func:`base_for_policy` builds the base it names from the file alone (vehicle, task, dt,
thrusters), so an ONNX-only install (``uuvrl deploy``) runs it too. With ``"observe_base": true``
the residual reads ``[obs, base_action]`` (its actor was trained on the base's action of each
step beside the observation): the controller computes the base first and appends it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uuvrl.controllers.base import Controller
from uuvrl.controllers.pid import PIDController
from uuvrl.policy_file import PolicyFile, gate_problem
from uuvrl.vehicles import get_vehicle

FloatArray = NDArray[np.float64]


def check_gate(gate: Any, obs_dim: int | None = None, where: str = "residual gate") -> FloatArray:
    """The gate scales as a float64 array, checked by :func:`uuvrl.policy_file.gate_problem`
    (with ``obs_dim``: one per observation entry); raises ValueError naming ``where``."""
    values = gate.tolist() if isinstance(gate, np.ndarray) else gate
    problem = gate_problem(values, obs_dim)
    if problem is not None:
        raise ValueError(f"{where} {problem}")
    return np.asarray(values, dtype=np.float64)


def residual_gate(obs: Any, gate: FloatArray) -> FloatArray:
    """``g = min(1, ||obs_i / gate_i||_2)`` over the entries with ``gate_i > 0``: (N,) for obs
    (N, d), a 0-d array for obs (d,)."""
    o = np.asarray(obs, dtype=np.float64)
    used = gate > 0
    ratio = o[..., used] / gate[used]
    return np.minimum(1.0, np.sqrt(np.sum(ratio * ratio, axis=-1)))


def residual_action(base: Any, residual: Any, scale: float, gate: Any = None) -> FloatArray:
    """``clip(base + scale * gate * residual, -1, 1)`` in float64 (shapes of ``base``);
    ``gate``: None (1) or the factor per row from :func:`residual_gate`."""
    b = np.asarray(base, dtype=np.float64)
    r = np.asarray(residual, dtype=np.float64).reshape(b.shape)
    if gate is not None:
        r = r * np.asarray(gate, dtype=np.float64)[..., None]
    return np.clip(b + float(scale) * r, -1.0, 1.0)


class ResidualController:
    """``base`` plus ``scale`` times ``residual``'s actions (times the gate of the observation,
    where ``gate`` is given), clipped to [-1, 1] (a Controller).

    ``residual`` is a learned policy whose actions lie in [-1, 1] (the exported actor), so the
    correction stays within +/- ``scale`` of the base's action. With ``observe_base`` it reads
    the observation with the base's action appended (:func:`with_base_action`)."""

    def __init__(self, base: Controller, residual: Controller, scale: float,
                 gate: Any = None, observe_base: bool = False) -> None:
        if not (math.isfinite(scale) and scale > 0):
            raise ValueError(f"residual scale must be a finite number > 0, got {scale!r}")
        if not math.isclose(float(base.dt), float(residual.dt)):
            raise ValueError(f"base controller runs at dt = {base.dt} s, the residual at {residual.dt} s")
        self.base = base
        self.residual = residual
        self.scale = float(scale)
        self.gate = None if gate is None else check_gate(gate)
        self.observe_base = bool(observe_base)
        self.dt = float(residual.dt)

    def reset(self, n_envs: int) -> None:
        self.base.reset(n_envs)
        self.residual.reset(n_envs)

    def act(self, obs: FloatArray, info: Mapping[str, Any]) -> FloatArray:
        base = self.base.act(obs, info)
        g = None if self.gate is None else residual_gate(obs, self.gate)
        seen = with_base_action(obs, base).astype(np.float64) if self.observe_base else obs  # exact
        return residual_action(base, self.residual.act(seen, info), self.scale, g)


def with_base_action(obs: Any, base: Any) -> NDArray[np.float32]:
    """``[obs, base]`` along the last axis in float32: the input of a residual actor that
    observes its base (training's :class:`uuvrl.learning.residual.ResidualPIDEnv` and
    :class:`ResidualController` both build it here)."""
    o = np.asarray(obs, dtype=np.float32)
    b = np.asarray(base, dtype=np.float32).reshape(*o.shape[:-1], -1)
    return np.concatenate([o, b], axis=-1)


def base_for_policy(policy: PolicyFile, task: str) -> Controller:
    """The controller a residual ``policy`` corrects, for ``task`` on the file's vehicle, at its
    ``dt_s``, driving its thrusters: ``base`` ``pid`` is the paper's PID with the file's
    ``residual.pid_reading`` (the task's default reading if it names none); any other base is
    the registry's controller of that spec (:func:`uuvrl.controllers.registry.build_controller`)."""
    if policy.residual is None:
        raise ValueError("policy.json has no 'residual' entry: not a residual policy")
    if policy.vehicle is None:
        raise ValueError("a residual policy.json must name its vehicle")
    vehicle = get_vehicle(policy.vehicle)
    thrusters = policy.thruster_indices(vehicle.thruster_names)
    spec = str(policy.residual.get("base", "pid"))
    if spec == "pid":
        reading = policy.residual.get("pid_reading")
        return PIDController.paper(task, vehicle, policy.dt_s, reading, action_thrusters=thrusters)
    from uuvrl.controllers.registry import build_controller

    return build_controller(spec, vehicle, policy.dt_s, task, thrusters)


def residual_controller(policy: PolicyFile, learned: Controller, task: str) -> ResidualController:
    """The controller of a residual ``policy``: its base (:func:`base_for_policy`) plus ``scale``
    times ``learned`` (the exported actor run by torch or onnxruntime), gated where the file's
    ``residual.gate`` is given."""
    scale = policy.residual_scale
    if scale is None or policy.residual is None:
        raise ValueError("policy.json has no 'residual' entry: not a residual policy")
    return ResidualController(base_for_policy(policy, task), learned, scale, policy.residual.get("gate"),
                              observe_base=policy.observes_base)


__all__ = ["ResidualController", "base_for_policy", "check_gate", "residual_action",
           "residual_controller", "residual_gate", "with_base_action"]

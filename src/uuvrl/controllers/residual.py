"""A learned correction on top of a base controller: ``action = clip(base + scale * r, -1, 1)``.

The residual learner (:mod:`uuvrl.learning.residual`) trains an actor ``r(obs)`` in [-1, 1]
whose output, times ``scale``, is added to a base controller (the paper's PID by default, or a
named controller such as ``lqr``). Its exported actor is therefore a
correction, not a controller: :class:`ResidualController` puts the two back together, and
:func:`residual_action` is the one formula, shared by training (the PID-in-the-loop env) and
evaluation / deployment (this controller), so both apply the same sum and clip.

``policy.json`` of such a policy carries ``"residual": {"base": "pid", "scale": ...,
"pid_reading": ...}`` or ``{"base": "lqr", ...}`` (:attr:`uuvrl.policy_file.PolicyFile.residual`);
:func:`base_for_policy` builds the base it names from the file alone (vehicle, task, dt,
thrusters), so an ONNX-only install (``uuvrl deploy``) runs it too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uuvrl.controllers.base import Controller
from uuvrl.controllers.pid import PIDController
from uuvrl.policy_file import PolicyFile
from uuvrl.vehicles import get_vehicle

FloatArray = NDArray[np.float64]


def residual_action(base: Any, residual: Any, scale: float) -> FloatArray:
    """``clip(base + scale * residual, -1, 1)`` in float64 (shapes of ``base``)."""
    b = np.asarray(base, dtype=np.float64)
    r = np.asarray(residual, dtype=np.float64).reshape(b.shape)
    return np.clip(b + float(scale) * r, -1.0, 1.0)


class ResidualController:
    """``base`` plus ``scale`` times ``residual``'s actions, clipped to [-1, 1] (a Controller).

    ``residual`` is a learned policy whose actions lie in [-1, 1] (the exported actor), so the
    correction stays within +/- ``scale`` of the base's action."""

    def __init__(self, base: Controller, residual: Controller, scale: float) -> None:
        if not (math.isfinite(scale) and scale > 0):
            raise ValueError(f"residual scale must be a finite number > 0, got {scale!r}")
        if not math.isclose(float(base.dt), float(residual.dt)):
            raise ValueError(f"base controller runs at dt = {base.dt} s, the residual at {residual.dt} s")
        self.base = base
        self.residual = residual
        self.scale = float(scale)
        self.dt = float(residual.dt)

    def reset(self, n_envs: int) -> None:
        self.base.reset(n_envs)
        self.residual.reset(n_envs)

    def act(self, obs: FloatArray, info: Mapping[str, Any]) -> FloatArray:
        base = self.base.act(obs, info)
        return residual_action(base, self.residual.act(obs, info), self.scale)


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
    times ``learned`` (the exported actor run by torch or onnxruntime)."""
    scale = policy.residual_scale
    if scale is None:
        raise ValueError("policy.json has no 'residual' entry: not a residual policy")
    return ResidualController(base_for_policy(policy, task), learned, scale)


__all__ = ["ResidualController", "base_for_policy", "residual_action", "residual_controller"]

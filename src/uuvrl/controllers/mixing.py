"""What the model-based controllers (LQR, MPC) share: the heave/roll/pitch subsystem of a vehicle,
its thruster allocation with saturation, fault awareness and episode-restart detection.

:class:`HeaveAttitudePlant` picks the loop states ``z, phi, theta, w, p, q`` by name and the
thrusters with a non-zero ``Z`` entry in ``E`` (ODIN's four, the BlueROV2 Heavy's vertical four),
and turns a wanted generalised force ``(Z, K, M)`` into thrusts through ``E`` with the same
attitude priority as the PID (:func:`uuvrl.controllers.pid.priority_mix`): the roll and pitch
parts are delivered whole, the heave part is scaled down to fit the limits.

Fault awareness: with ``fault_efficiency`` set (a :class:`uuvrl.thrusters.FaultModel`, read
from the env) the allocation uses ``E diag(eff(t))``, so a thruster at efficiency 0.5 is credited
half its thrust and a dead one is not used; without it the allocation assumes healthy thrusters.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uuvrl.controllers.pid import priority_mix
from uuvrl.thrusters import FaultModel, allocate
from uuvrl.vehicles.base import Vehicle

FloatArray = NDArray[np.float64]

PLANT_STATES: tuple[str, ...] = ("z", "phi", "theta", "w", "p", "q")
"""The states the model-based controllers use, by name (ODIN's whole state; a 6-DOF vehicle's
heave/roll/pitch part)."""
PLANT_TAU: tuple[str, ...] = ("Z", "K", "M")
"""The generalised-force channels they command."""


class HeaveAttitudePlant:
    """The heave/roll/pitch part of ``vehicle`` and the thrusters that act on it."""

    def __init__(self, vehicle: Vehicle, action_thrusters: Sequence[int] | None = None,
                 faults: FaultModel | None = None) -> None:
        self.vehicle = vehicle
        missing = [n for n in PLANT_STATES if n not in vehicle.state_names]
        missing += [n for n in PLANT_TAU if n not in vehicle.tau_names]
        if missing:
            raise ValueError(
                f"vehicle {vehicle.name!r} lacks {missing}: the model-based controllers need states "
                f"{list(PLANT_STATES)} and force rows {list(PLANT_TAU)}"
            )
        self.state_idx = np.array([vehicle.state_index(n) for n in PLANT_STATES], dtype=np.intp)
        self.tau_rows = np.array([vehicle.tau_names.index(n) for n in PLANT_TAU], dtype=np.intp)
        z_row = np.abs(vehicle.layout[self.tau_rows[0]])
        self.actuated = z_row > 1e-9 * max(float(z_row.max()), 1e-300)
        if not self.actuated.any():
            raise ValueError(f"vehicle {vehicle.name!r} has no thruster with a Z (heave) component")
        self.thruster_idx = np.flatnonzero(self.actuated)
        self.layout = np.ascontiguousarray(vehicle.layout[self.tau_rows][:, self.actuated])
        """E restricted to rows Z, K, M and the heave thrusters (3, n_act), N -> N / N m."""
        self.limit_n = np.array(vehicle.thrust_limit_n[self.actuated], dtype=np.float64)
        self.capacity = np.abs(self.layout) @ self.limit_n
        """Largest |Z|, |K|, |M| each channel can get alone (N, N m, N m)."""
        if action_thrusters is None:
            self.action_thrusters = np.arange(vehicle.n_thrusters, dtype=np.intp)
        else:
            self.action_thrusters = np.asarray(action_thrusters, dtype=np.intp).reshape(-1)
            bad = [int(i) for i in self.action_thrusters if not 0 <= i < vehicle.n_thrusters]
            if bad:
                raise ValueError(f"action_thrusters {bad} are not 0-based thrusters of vehicle "
                                 f"{vehicle.name!r} (0..{vehicle.n_thrusters - 1})")
        self.faults = faults
        self._pinv: dict[bytes, FloatArray] = {}

    @property
    def n_act(self) -> int:
        return int(self.thruster_idx.size)

    def loop_state(self, state: FloatArray) -> FloatArray:
        """``[z, phi, theta, w, p, q]`` (N, 6) from the vehicle states (N, n_x)."""
        return state[:, self.state_idx]

    def efficiency(self, t: FloatArray) -> FloatArray:
        """Per-heave-thruster efficiency the allocation assumes (N, n_act): the known faults at
        times ``t`` (N,) when fault-aware, else 1."""
        n = t.shape[0]
        if self.faults is None or not self.faults:
            return np.ones((n, self.n_act))
        return np.stack([self.faults.efficiency(float(ti))[self.thruster_idx] for ti in t])

    def pinv(self, eff: FloatArray) -> FloatArray:
        """Pseudo-inverse of ``E diag(eff)`` (n_act, 3), cached per efficiency vector."""
        key = np.round(eff, 12).tobytes()
        if key not in self._pinv:
            self._pinv[key] = np.asarray(np.linalg.pinv(self.layout * eff[None, :]), dtype=np.float64)
        return self._pinv[key]

    def allocate(self, tau: FloatArray, eff: FloatArray | None = None, priority: bool = True) -> FloatArray:
        """Commanded thrusts (N, n_act), N, for wanted (Z, K, M) (N, 3), with attitude priority and
        saturation (``priority=False``: :func:`uuvrl.thrusters.allocate`, which fixes saturated
        thrusters at their limits and re-solves the rest for what is left); ``eff`` (N, n_act)
        credits faulty thrusters (default: healthy)."""
        n = tau.shape[0]
        out = np.empty((n, self.n_act))
        for i in range(n):
            e = np.ones(self.n_act) if eff is None else eff[i]
            if not priority:
                out[i] = allocate(tau[i], self.layout, self.limit_n, e)
                continue
            pinv = self.pinv(e)
            heave = tau[i:i + 1, :1] * pinv[:, 0]
            att = tau[i:i + 1, 1:2] * pinv[:, 1] + tau[i:i + 1, 2:3] * pinv[:, 2]
            out[i] = priority_mix(heave, att, self.limit_n)[0]
        return out

    def actions(self, thrust_n: FloatArray) -> FloatArray:
        """Normalised actions (N, len(action_thrusters)) for heave-thruster thrusts (N, n_act)."""
        full = np.zeros((thrust_n.shape[0], self.vehicle.n_thrusters))
        full[:, self.thruster_idx] = np.clip(thrust_n / self.limit_n, -1.0, 1.0)
        return full[:, self.action_thrusters]


class RestartClock:
    """Per-env restart detection from ``info["t"]``: a time that does not move forward (e.g. 0
    after an autoreset) marks a new episode, as in the PID."""

    def __init__(self) -> None:
        self.last_t = np.full(1, -np.inf)

    def reset(self, n_envs: int) -> None:
        if n_envs < 1:
            raise ValueError(f"n_envs must be >= 1, got {n_envs!r}")
        self.last_t = np.full(n_envs, -np.inf)

    def restarts(self, t: FloatArray) -> NDArray[np.bool_]:
        out = t <= self.last_t
        self.last_t = np.array(t, dtype=np.float64)
        return out


def env_parts(env: Any) -> dict[str, Any]:
    """What a controller factory needs from a uuvrl env (single or vector): vehicle, dt, task
    name, action thrusters and the env's fault model."""
    base = env.unwrapped
    task = getattr(getattr(base, "task", None), "name", None)
    sim = getattr(base, "simulator", None)
    return {
        "vehicle": base.vehicle, "dt": float(base.dt), "task": task,
        "action_thrusters": getattr(base, "actuated_thrusters", None),
        "faults": getattr(sim, "faults", None),
    }


def targets(reference: FloatArray) -> FloatArray:
    """``[z, phi, theta]`` set-points (N, 3) from a task reference (N, 3) or depth-only (N, 1)."""
    if reference.shape[1] == 3:
        return reference
    if reference.shape[1] == 1:
        return np.concatenate([reference, np.zeros((reference.shape[0], 2))], axis=1)
    raise ValueError("reference must be [z, phi, theta] (width 3) or [z] (width 1), "
                     f"got width {reference.shape[1]}")

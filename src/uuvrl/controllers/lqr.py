"""LQR with integral action on the heave/roll/pitch model linearised at the target.

Design (per target, cached):

1. **Equilibrium.** ``x* = [z_r, phi_r, theta_r, 0, 0, 0]`` (the rest of a 6-DOF state 0) and
   the generalised force ``tau* = (Z*, K*, M*)`` that holds it (the model is affine in tau, so
   ``tau* = -B_v^-1 f_v(x*, 0)``; ODIN: ``Z* = (B - W) cos(theta) cos(phi) = -2.08 N``).
2. **Linearisation.** ``A = df/dx``, ``B = df/dtau`` at ``(x*, tau*)`` by central differences
   of the vehicle's own derivative (:meth:`~uuvrl.vehicles.base.Vehicle.deriv_numpy`), on the
   states ``[z, phi, theta, w, p, q]``; for ODIN that is eq. 25, for the BlueROV2 the
   heave/roll/pitch block of the 6-DOF model.
3. **Integral action.** The state is augmented with ``xi_dot = r - y`` for the channels in
   ``integral`` (default depth, roll and pitch), so a constant disturbance force leaves no offset.
4. **Discretisation and gain.** Zero-order hold at the control period ``dt``
   (``control.c2d``), then discrete LQR ``K = dlqr(Ad, Bd, Q, R)`` (python-control). Weights by
   Bryson's rule: ``Q = diag(1 / x_max^2)``, ``R = diag(1 / tau_max^2)`` with ``tau_max`` each
   channel's thrust capacity times ``effort`` (defaults below).
5. **Control law.** ``tau = tau* - K [x - x*; xi]``, then thrusts through E with attitude
   priority and saturation (:class:`~uuvrl.controllers.mixing.HeaveAttitudePlant`; fault-aware
   allocation with ``fault_aware=True``).

Anti-windup: a channel integrates only while its error is inside ``integral_zone`` (so the
4.8 m task-1 descent does not wind the depth integrator up) and while the allocation delivers
what that channel asked for (no integration into saturation); the integral is clamped so that
its share of the command stays within the channel's capacity.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uuvrl.controllers.base import check_info
from uuvrl.controllers.mixing import HeaveAttitudePlant, RestartClock, targets
from uuvrl.thrusters import FaultModel
from uuvrl.vehicles.base import Vehicle

FloatArray = NDArray[np.float64]
CHANNELS: tuple[str, ...] = ("z", "phi", "theta")
DESIGN_GRID = np.array([0.05, 0.01, 0.01])
"""Targets closer than this (m, rad, rad) share one gain."""


@dataclass(frozen=True)
class LQRConfig:
    """Weights and anti-windup settings of :class:`LQRController`."""

    x_max: tuple[float, float, float, float, float, float] = (0.25, 0.05, 0.05, 0.5, 0.5, 0.5)
    """Bryson scales of ``[z, phi, theta, w, p, q]`` (m, rad, rad, m/s, rad/s, rad/s)."""
    xi_max: tuple[float, float, float] = (0.5, 0.1, 0.1)
    """Bryson scales of the integrated errors of z, phi, theta (m s, rad s)."""
    effort: float = 0.5
    """``tau_max`` = this x each channel's thrust capacity (the R weight)."""
    integral: tuple[str, ...] = CHANNELS
    """Channels with integral action (subset of z, phi, theta; () for none)."""
    integral_zone: tuple[float, float, float] = (0.5, 0.2, 0.2)
    """|error| below which each channel integrates (m, rad, rad)."""
    fault_aware: bool = False
    """Allocate with the env's known thruster faults (``E diag(eff)``)."""
    attitude_priority: bool = False
    """Allocation: False (default): saturating least squares (:func:`uuvrl.thrusters.allocate`);
    True: roll and pitch first, heave scaled to fit (as the PID; on task 1 it holds the descent
    back until the 1 rad start attitude is corrected, docs/baselines.md)."""

    def __post_init__(self) -> None:
        for flag in ('fault_aware', 'attitude_priority'):
            if not isinstance(getattr(self, flag), bool):
                raise ValueError(f"LQR {flag} must be true or false, got {getattr(self, flag)!r}")
        if not isinstance(self.integral, tuple | list):
            raise ValueError(f"LQR integral must be a list of channels from {list(CHANNELS)}, "
                             f"got {self.integral!r}")
        bad = [c for c in self.integral if c not in CHANNELS]
        if bad:
            raise ValueError(f"LQR integral channels {bad} are not among {list(CHANNELS)}")
        for name in ("x_max", "xi_max", "integral_zone"):
            values = getattr(self, name)
            want = 6 if name == "x_max" else 3
            if (not isinstance(values, tuple | list) or len(values) != want
                    or not all(isinstance(v, int | float) and math.isfinite(v) and v > 0 for v in values)):
                raise ValueError(f"LQR {name} must be {want} finite numbers > 0, got {values!r}")
        if not (math.isfinite(self.effort) and self.effort > 0):
            raise ValueError(f"LQR effort must be a finite number > 0, got {self.effort!r}")


@dataclass(frozen=True)
class LQRDesign:
    """One target's design: equilibrium, linear model, gain and closed loop."""

    x_eq: FloatArray
    """Loop-state equilibrium [z, phi, theta, w, p, q] (6,)."""
    tau_eq: FloatArray
    """Holding force (Z, K, M) (3,)."""
    A: FloatArray
    """Continuous state matrix of the augmented system (6 + n_i, 6 + n_i)."""
    B: FloatArray
    """Continuous input matrix (6 + n_i, 3)."""
    Ad: FloatArray
    Bd: FloatArray
    K: FloatArray
    """Gain (3, 6 + n_i): tau = tau_eq - K [x - x_eq; xi]."""

    def closed_loop_eigenvalues(self) -> NDArray[Any]:
        """Eigenvalues of ``Ad - Bd K`` (stable: all inside the unit circle)."""
        return np.linalg.eigvals(self.Ad - self.Bd @ self.K)


def linearise(vehicle: Vehicle, target: FloatArray, tau_rows: NDArray[np.intp],
              state_idx: NDArray[np.intp], eps: float = 1e-6, with_a: bool = True
              ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``(x_eq (6,), tau_eq (3,), A (6, 6), B (6, 3))`` of the vehicle at ``target`` [z, phi, theta]
    (the other states 0) by central differences of its derivative (``with_a=False``: A is not
    computed, zeros)."""
    x0 = np.zeros(vehicle.n_state)
    x0[state_idx[:3]] = target

    def f(x_loop: Any, tau3: Any) -> Any:
        x = x0.copy()
        x[state_idx] = x_loop
        tau = np.zeros(vehicle.n_tau)
        tau[tau_rows] = tau3
        return vehicle.deriv_numpy(x, tau)[state_idx]

    x_eq = x0[state_idx]
    f0 = f(x_eq, np.zeros(3))
    B = np.column_stack([(f(x_eq, e * 1.0) - f(x_eq, -e * 1.0)) / 2.0 for e in np.eye(3)])
    tau_eq = np.asarray(-np.linalg.lstsq(B[3:], f0[3:], rcond=None)[0], dtype=np.float64)
    if not with_a:
        return x_eq, tau_eq, np.zeros((6, 6)), B
    A = np.column_stack([(f(x_eq + e * eps, tau_eq) - f(x_eq - e * eps, tau_eq)) / (2 * eps)
                         for e in np.eye(6)])
    return x_eq, tau_eq, A, B


class LQRController:
    """Discrete LQR with integral action on the heave/roll/pitch model (module docstring)."""

    def __init__(self, vehicle: Vehicle, dt: float, config: LQRConfig | None = None,
                 action_thrusters: Sequence[int] | None = None, faults: FaultModel | None = None) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"LQR dt must be a finite number > 0 (s), got {dt!r}")
        self.config = config or LQRConfig()
        self.dt = float(dt)
        self.vehicle = vehicle
        self.plant = HeaveAttitudePlant(vehicle, action_thrusters,
                                        faults if self.config.fault_aware else None)
        self.int_idx = np.array([CHANNELS.index(c) for c in self.config.integral], dtype=np.intp)
        self._designs: dict[bytes, LQRDesign] = {}
        self._eq_key = b""
        self._eq: tuple[FloatArray, FloatArray] = (np.zeros(6), np.zeros(3))
        self.clock = RestartClock()
        self.reset(1)

    def design(self, target: FloatArray) -> LQRDesign:
        """The LQR design at ``target`` [z, phi, theta] (cached)."""
        try:
            import control
        except ImportError as err:  # pragma: no cover - the baselines extra is missing
            raise ImportError(f"controller 'lqr' needs python-control: pip install 'uuvrl[baselines]' "
                              f"({err})") from None

        # designs are shared by targets within DESIGN_GRID (a moving task-2 reference would
        # otherwise re-solve a Riccati equation each step); the equilibrium itself is exact
        target = np.asarray(target, dtype=np.float64)
        key = np.round(target / DESIGN_GRID).tobytes()
        hit = self._designs.get(key)
        if hit is not None:
            return hit
        p = self.plant
        x_eq, tau_eq, A6, B6 = linearise(self.vehicle, target, p.tau_rows, p.state_idx)
        ni = self.int_idx.size
        A = np.zeros((6 + ni, 6 + ni))
        A[:6, :6] = A6
        for k, j in enumerate(self.int_idx):
            A[6 + k, j] = -1.0  # xi_dot = r - y
        B = np.vstack([B6, np.zeros((ni, 3))])
        sys_d = control.c2d(control.ss(A, B, np.eye(6 + ni), np.zeros((6 + ni, 3))), self.dt, "zoh")
        Ad, Bd = np.asarray(sys_d.A), np.asarray(sys_d.B)
        cfg = self.config
        scales = np.concatenate([cfg.x_max, np.asarray(cfg.xi_max)[self.int_idx]])
        Q = np.diag(1.0 / scales**2)
        R = np.diag(1.0 / (cfg.effort * p.capacity) ** 2)
        K, _, _ = control.dlqr(Ad, Bd, Q, R)
        hit = LQRDesign(x_eq, tau_eq, A, B, Ad, Bd, np.asarray(K))
        self._designs[key] = hit
        return hit

    def equilibrium(self, target: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(x_eq (6,), tau_eq (3,))`` at exactly ``target`` (the last one is kept)."""
        key = np.asarray(target, dtype=np.float64).tobytes()
        if self._eq_key != key:
            p = self.plant
            x_eq, tau_eq, _, _ = linearise(self.vehicle, np.asarray(target, dtype=np.float64),
                                           p.tau_rows, p.state_idx, with_a=False)
            self._eq_key, self._eq = key, (x_eq, tau_eq)
        return self._eq

    def reset(self, n_envs: int) -> None:
        self.clock.reset(n_envs)
        self.integral = np.zeros((n_envs, self.int_idx.size))
        self.tau_cmd = np.zeros((n_envs, 3))

    def act(self, obs: FloatArray, info: Mapping[str, Any]) -> FloatArray:
        """Actions (N, n_act) in [-1, 1] from batched ``info`` (``obs`` is not used)."""
        n = self.integral.shape[0]
        state, ref, t = check_info(info, n, self.vehicle.n_state)
        restart = self.clock.restarts(t)
        self.integral[restart] = 0.0
        x = self.plant.loop_state(state)
        goal = targets(ref)
        eff = self.plant.efficiency(t)
        tau = np.empty((n, 3))
        for i in range(n):
            d = self.design(goal[i])
            x_eq, tau_eq = self.equilibrium(goal[i])
            dx = x[i] - x_eq
            dx[1:3] = (dx[1:3] + math.pi) % (2 * math.pi) - math.pi
            tau[i] = tau_eq - d.K @ np.concatenate([dx, self.integral[i]])
        thrust = self.plant.allocate(tau, eff, self.config.attitude_priority)
        delivered = (thrust * eff) @ self.plant.layout.T
        self._integrate(x, goal, tau, delivered)
        self.tau_cmd = tau
        return self.plant.actions(thrust)

    def _integrate(self, x: FloatArray, goal: FloatArray, tau: FloatArray, delivered: FloatArray) -> None:
        if not self.int_idx.size:
            return
        j = self.int_idx
        e = goal[:, j] - x[:, j]
        e = np.where(j > 0, (e + math.pi) % (2 * math.pi) - math.pi, e)
        zone = np.asarray(self.config.integral_zone)[j]
        short = np.abs(tau[:, j] - delivered[:, j]) > 0.01 * self.plant.capacity[j]
        ok = (np.abs(e) < zone) & ~short
        self.integral = np.where(ok, self.integral + e * self.dt, self.integral)
        # clamp: the integral's part of the command within each channel's capacity
        for i in range(x.shape[0]):
            K_i = self.design(goal[i]).K[:, 6:]
            share = np.abs(K_i).sum(axis=0)
            lim = np.where(share > 0, self.plant.capacity[j] / np.maximum(share, 1e-300), np.inf)
            self.integral[i] = np.clip(self.integral[i], -lim, lim)

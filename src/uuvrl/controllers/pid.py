"""The paper's PID experts (eq. 11) for depth, roll and pitch, batched over N environments.

Each loop computes ``u = Kp e + Ki int(e dt) + Kd de/dt`` at an explicit control period ``dt``
with ``e = reference - measurement``:

- the derivative acts on the measurement, ``D = -Kd (y_k - y_{k-1}) / dt`` (a backward
  difference, 0 on an episode's first step), so a reference step or a moving reference gives
  no derivative kick and the term means the same at any ``dt``. As on a real controller, ``y``
  there is the measurement through a first-order low-pass filter of time constant
  ``derivative_filter_s`` (``tau dy_f/dt = y - y_f``, discretised
  ``y_f += dt / (tau + dt) (y - y_f)``, started at the first measurement), so sensor noise is
  not differentiated raw; P and I act on the unfiltered measurement. The paper's PID has no
  filter (``derivative_filter_s = 0``); ``pid:derivative_filter_s=0.2`` turns one on;
- the integral is the rectangle sum ``int += e dt`` with two anti-windup guards: conditional
  integration (no integration on a step whose output is saturated and whose error pushes
  further into the saturation) and a clamp ``|Ki int| <= integral_limit * output_limit``;
- P, I, D and the clipped outputs of the last step are kept in :attr:`PIDController.terms`.

Signs (NED, z down): ``e_z = z_exp - z > 0`` asks for a downward force ``Z > 0``, which the
vertical thrusters give with negative thrust (``Z = -sum F`` on ODIN). A positive roll/pitch
error asks for a positive moment K/M. The loops therefore command (Z, K, M) and the mixer turns
that into thrusts through the layout ``E``.

Two readings of the loop outputs (PAPER_NOTES "Controllers"; the paper does not say which):

- ``"normalized"``: each loop output is an effort clipped to ``[-1, 1]``; thruster i receives the
  heave, roll and pitch efforts with the signs of column i of ``E``; the sum is clipped per
  thruster to ``[-1, 1]`` and that is the action (thrust = action x limit, 60 N on ODIN).
  Default for task 1 (depth-attitude): closest to the paper's PID description there.
- ``"newton"``: outputs are Z [N], K, M [N m], each clipped to what the thrusters can give on
  that channel alone (sum |E_row| x limit), mapped to thrusts by the pseudo-inverse of ``E`` and
  saturated. Default for task 2 (depth-tracking): with Kp = 90 on a normalised effort the loop
  is bang-bang and limit-cycles at the 0.5 s control period.

Attitude priority (both readings, on by default): when the heave part would push a thruster
past its limit, the heave part is scaled down (all thrusters by one factor) so that the roll and
pitch parts are delivered whole; if roll and pitch alone exceed a thruster's limit they are
scaled down together (keeping their ratio) and heave gets nothing. Without priority the
``normalized`` reading clips the per-thruster sum and the ``newton`` reading calls
:func:`uuvrl.thrusters.allocate`; where nothing saturates both equal the priority result.

Vehicles: any vehicle with states named ``z, phi, theta`` and generalised-force rows named
``Z, K, M`` (ODIN's 3-row layout or the 6-DOF rows of the BlueROV2). Only thrusters with a
non-zero Z entry (the vertical ones) are used; the others get action 0.

Task 2 has a depth reference only (``info["reference"]`` of width 1): roll and pitch are then
held at 0 by the task-1 attitude loops, (10, 0.9, 0.01), with the task-2 depth loop (90, 1.2,
0.01); the paper gives no attitude gains for task 2 and an uncontrolled attitude would make the
depth loop's heave command tilt the vehicle whenever a thruster saturates.

Episode restarts are detected per environment from ``info["t"]``: a time that does not move
forward (e.g. 0 after an autoreset) clears that environment's integrator and derivative memory.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from uuvrl.controllers.base import check_info
from uuvrl.thrusters import allocate
from uuvrl.vehicles.base import Vehicle

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
Reading = Literal["normalized", "newton"]
READINGS: tuple[str, ...] = ("normalized", "newton")
TASKS: tuple[str, ...] = ("depth-attitude", "depth-tracking")
LOOP_STATES: tuple[str, ...] = ("z", "phi", "theta")
"""Measured state of each loop: depth, roll, pitch."""
LOOP_TAU: tuple[str, ...] = ("Z", "K", "M")
"""Generalised-force channel each loop commands."""
SETTLING_READING: dict[str, Reading] = {"bluerov2-heavy": "newton"}
"""Task 1's reading per vehicle where the task's default (``normalized``) does not settle: on
the BlueROV2 Heavy it limit-cycles in roll and pitch at 10-20 Hz (docs/deploy.md)."""


@dataclass(frozen=True)
class PIDGains:
    """Gains of one loop of eq. 11 (output per unit error, per error-second, per unit rate)."""

    kp: float
    ki: float
    kd: float

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0):
                raise ValueError(f"PID gain {name} must be a finite number >= 0, got {value!r}")


TASK1_DEPTH = PIDGains(55.0, 1.2, 0.02)
"""Paper, section 5.1: depth loop of task 1."""
TASK1_ROLL = PIDGains(10.0, 0.9, 0.01)
"""Paper, section 5.1: roll loop of task 1 (also used to hold roll at 0 in task 2)."""
TASK1_PITCH = PIDGains(10.0, 0.9, 0.01)
"""Paper, section 5.1: pitch loop of task 1 (also used to hold pitch at 0 in task 2)."""
TASK2_DEPTH = PIDGains(90.0, 1.2, 0.01)
"""Paper, section 5.2: depth loop of task 2."""


@dataclass(frozen=True)
class PIDConfig:
    """Gains and reading of the three-loop PID (depth -> Z, roll -> K, pitch -> M)."""

    depth: PIDGains = TASK1_DEPTH
    """Depth loop gains."""
    roll: PIDGains = TASK1_ROLL
    """Roll loop gains."""
    pitch: PIDGains = TASK1_PITCH
    """Pitch loop gains."""
    reading: Reading = "normalized"
    """``"normalized"`` (efforts in [-1, 1] mixed by the sign pattern of E) or ``"newton"``
    (Z in N, K and M in N m, allocated by the pseudo-inverse of E)."""
    attitude_priority: bool = True
    """Scale the heave part down rather than lose roll/pitch authority when thrusters saturate."""
    integral_limit: float = 1.0
    """Clamp of the integral term as a fraction of the output limit (|Ki int| <= this x limit)."""
    conditional_integration: bool = True
    """Skip integration on steps whose output is saturated in the direction of the error."""
    derivative_filter_s: float = 0.0
    """Time constant of the first-order filter on the measurement the derivative acts on, s
    (0: the raw measurement, the paper's PID; a filter gives the controller memory beyond the
    observation, which behaviour cloning of the PID cannot copy)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.derivative_filter_s) and self.derivative_filter_s >= 0):
            raise ValueError(
                f"PID derivative_filter_s must be finite and >= 0 (s), got {self.derivative_filter_s!r}"
            )
        if self.reading not in READINGS:
            raise ValueError(f"PID reading {self.reading!r} is not one of {list(READINGS)}")
        if not (math.isfinite(self.integral_limit) and self.integral_limit >= 0):
            raise ValueError(
                f"PID integral_limit must be finite and >= 0, got {self.integral_limit!r}"
            )

    @classmethod
    def paper(cls, task: str, reading: Reading | None = None) -> PIDConfig:
        """The paper's gains for ``task`` (``depth-attitude`` or ``depth-tracking``) and its
        default reading (normalized for task 1, newton for task 2) unless ``reading`` is given."""
        if task == "depth-attitude":
            return cls(TASK1_DEPTH, TASK1_ROLL, TASK1_PITCH, reading or "normalized")
        if task == "depth-tracking":
            return cls(TASK2_DEPTH, TASK1_ROLL, TASK1_PITCH, reading or "newton")
        raise ValueError(f"unknown PID task {task!r}; choose one of {list(TASKS)}")


class PIDLoop:
    """C independent PID loops (eq. 11) over a batch of N environments; see the module docstring.

    ``kp, ki, kd, output_limit`` are (C,); ``wrap`` (C,) marks angle channels whose error and
    measurement increments are wrapped to (-pi, pi]; ``derivative_filter_s`` is the time
    constant (s) of the low-pass filter on the measurement the derivative acts on (0: none).
    """

    def __init__(
        self,
        kp: FloatArray,
        ki: FloatArray,
        kd: FloatArray,
        dt: float,
        output_limit: FloatArray,
        integral_limit: float = 1.0,
        conditional_integration: bool = True,
        wrap: BoolArray | None = None,
        derivative_filter_s: float = 0.0,
    ) -> None:
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"PID dt must be a finite number > 0 (s), got {dt!r}")
        if not (math.isfinite(derivative_filter_s) and derivative_filter_s >= 0):
            raise ValueError(f"PID derivative_filter_s must be >= 0 (s), got {derivative_filter_s!r}")
        self.filter_gain = dt / (derivative_filter_s + dt)
        """Weight of the new measurement in the derivative's filter (1: no filter)."""
        self.kp = np.asarray(kp, dtype=np.float64)
        self.ki = np.asarray(ki, dtype=np.float64)
        self.kd = np.asarray(kd, dtype=np.float64)
        self.output_limit = np.asarray(output_limit, dtype=np.float64)
        c = self.kp.shape[0]
        for name in ("ki", "kd", "output_limit"):
            if getattr(self, name).shape != (c,):
                shape = getattr(self, name).shape
                raise ValueError(f"PID {name} must have shape ({c},), got {shape}")
        if np.any(self.output_limit <= 0):
            raise ValueError(f"PID output_limit must be > 0, got {self.output_limit}")
        self.dt = float(dt)
        self.conditional_integration = bool(conditional_integration)
        self.wrap = np.zeros(c, dtype=bool) if wrap is None else np.asarray(wrap, dtype=bool)
        # bound on the integral itself (error-seconds) so that |Ki int| <= integral_limit * limit
        safe_ki = np.where(self.ki > 0, self.ki, 1.0)
        self.integral_max = np.where(self.ki > 0, integral_limit * self.output_limit / safe_ki, 0.0)
        self.reset(1)

    @property
    def n_channels(self) -> int:
        return int(self.kp.shape[0])

    def reset(self, n_envs: int) -> None:
        """Zero the integrators and derivative memory of ``n_envs`` environments."""
        c = self.n_channels
        self.integral = np.zeros((n_envs, c))
        self.prev_measurement = np.zeros((n_envs, c))
        self.has_prev = np.zeros(n_envs, dtype=bool)
        z = np.zeros((n_envs, c))
        self.p_term, self.i_term, self.d_term, self.u_unsat, self.u = z, z, z, z, z

    def _wrapped(self, x: FloatArray) -> FloatArray:
        if not self.wrap.any():
            return x
        return np.where(self.wrap, (x + math.pi) % (2 * math.pi) - math.pi, x)

    def step(
        self, reference: FloatArray, measurement: FloatArray, restart: BoolArray | None = None
    ) -> FloatArray:
        """Clipped outputs (N, C) for references and measurements (N, C); ``restart`` (N,) clears
        the memory of those environments first."""
        y = np.asarray(measurement, dtype=np.float64)
        r = np.asarray(reference, dtype=np.float64)
        if y.shape != self.integral.shape or r.shape != y.shape:
            raise ValueError(
                f"PID step expects reference and measurement of shape {self.integral.shape}, "
                f"got {r.shape} and {y.shape} (call reset(n_envs) first)"
            )
        if restart is not None and np.any(restart):
            self.integral = np.where(restart[:, None], 0.0, self.integral)
            self.has_prev = self.has_prev & ~restart
        e = self._wrapped(r - y)
        p = self.kp * e
        y_f = np.where(self.has_prev[:, None],
                       self.prev_measurement + self.filter_gain * self._wrapped(y - self.prev_measurement), y)
        dy = self._wrapped(y_f - self.prev_measurement) / self.dt
        d = np.where(self.has_prev[:, None], -self.kd * dy, 0.0)
        candidate = self.integral + e * self.dt
        if self.conditional_integration:
            u_try = p + self.ki * candidate + d
            winding = (np.abs(u_try) > self.output_limit) & (np.sign(u_try) == np.sign(e))
            candidate = np.where(winding, self.integral, candidate)
        self.integral = np.clip(candidate, -self.integral_max, self.integral_max)
        i = self.ki * self.integral
        self.p_term, self.i_term, self.d_term = p, i, d
        self.u_unsat = p + i + d
        self.u = np.clip(self.u_unsat, -self.output_limit, self.output_limit)
        self.prev_measurement = y_f
        self.has_prev = np.ones_like(self.has_prev)
        return self.u


def priority_mix(heave: FloatArray, attitude: FloatArray, limit: FloatArray) -> FloatArray:
    """Per-thruster commands (N, n) = attitude part + c x heave part within ``[-limit, limit]``.

    ``attitude`` (N, n) is first scaled down as a whole if any entry exceeds its limit; then the
    largest ``c`` in [0, 1] is taken such that ``attitude + c heave`` fits every thruster.
    """
    limit = np.asarray(limit, dtype=np.float64)
    mag = np.abs(attitude)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(mag > limit, limit / mag, 1.0)
    a = attitude * ratio.min(axis=1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        room = np.where(
            heave > 0, (limit - a) / heave, np.where(heave < 0, (-limit - a) / heave, np.inf)
        )
    c = np.clip(room.min(axis=1, keepdims=True), 0.0, 1.0)
    return np.clip(a + c * heave, -limit, limit)


@dataclass(frozen=True)
class PIDTerms:
    """The PID's internals at its last step, for plots and checks (channels Z, K, M)."""

    p: FloatArray
    """Proportional terms (N, 3) in output units (effort, or N / N m for ``newton``)."""
    i: FloatArray
    """Integral terms (N, 3)."""
    d: FloatArray
    """Derivative (on measurement) terms (N, 3)."""
    u: FloatArray
    """Loop outputs after clipping (N, 3)."""
    tau_n: FloatArray
    """Generalised force the thrust command produces through E (N, 3): Z in N, K and M in N m."""
    action: FloatArray
    """Normalised action (N, n_act) sent to the env."""
    channels: tuple[str, ...] = field(default=LOOP_TAU)


class PIDController:
    """Three-loop PID expert (depth, roll, pitch) implementing the :class:`Controller` protocol."""

    def __init__(
        self,
        vehicle: Vehicle,
        dt: float,
        config: PIDConfig | None = None,
        action_thrusters: Sequence[int] | None = None,
    ) -> None:
        """``action_thrusters``: 0-based thrusters the action vector covers, in order (default:
        all of the vehicle's; an env that drives only the heave thrusters passes its own)."""
        self.vehicle = vehicle
        if action_thrusters is None:
            self.action_thrusters = np.arange(vehicle.n_thrusters, dtype=np.intp)
        else:
            self.action_thrusters = np.asarray(action_thrusters, dtype=np.intp).reshape(-1)
            bad = self.action_thrusters[(self.action_thrusters < 0)
                                        | (self.action_thrusters >= vehicle.n_thrusters)]
            if bad.size:
                raise ValueError(
                    f"action_thrusters {bad.tolist()} are not 0-based thrusters of vehicle "
                    f"{vehicle.name!r} (0..{vehicle.n_thrusters - 1})"
                )
        self.config = config or PIDConfig()
        self.dt = float(dt)
        self.state_idx = np.array([vehicle.state_index(n) for n in LOOP_STATES])
        missing = [n for n in LOOP_TAU if n not in vehicle.tau_names]
        if missing:
            raise ValueError(
                f"vehicle {vehicle.name!r} has no generalised-force rows {missing}; the PID needs "
                f"{list(LOOP_TAU)}, the vehicle has {list(vehicle.tau_names)}"
            )
        rows = [vehicle.tau_names.index(n) for n in LOOP_TAU]
        e_rows = vehicle.layout[rows]
        z_row = np.abs(e_rows[0])
        self.actuated = z_row > 1e-9 * max(float(z_row.max()), 1e-300)
        if not self.actuated.any():
            raise ValueError(f"vehicle {vehicle.name!r} has no thruster with a Z (heave) component")
        self.layout = np.ascontiguousarray(e_rows[:, self.actuated])
        """E restricted to rows Z, K, M and the actuated thrusters (3, n_act)."""
        self.limit_n = vehicle.thrust_limit_n[self.actuated]
        tol = 1e-9 * np.abs(self.layout).max(axis=1, keepdims=True)
        self.sign_pattern = np.where(np.abs(self.layout) > tol, np.sign(self.layout), 0.0)
        self.pinv = np.linalg.pinv(self.layout)
        cfg = self.config
        gains = (cfg.depth, cfg.roll, cfg.pitch)
        if cfg.reading == "normalized":
            out_limit = np.ones(3)
        else:
            out_limit = np.abs(self.layout) @ self.limit_n
            if np.any(out_limit <= 0):
                no_act = [LOOP_TAU[int(k)] for k in np.flatnonzero(out_limit <= 0)]
                raise ValueError(
                    f"vehicle {vehicle.name!r}: its vertical thrusters cannot act on {no_act}"
                )
        self.output_limit = out_limit
        self.loop = PIDLoop(
            np.array([g.kp for g in gains]), np.array([g.ki for g in gains]),
            np.array([g.kd for g in gains]), self.dt, out_limit, cfg.integral_limit,
            cfg.conditional_integration, wrap=np.array([False, True, True]),
            derivative_filter_s=cfg.derivative_filter_s,
        )
        self.reset(1)

    @classmethod
    def paper(cls, task: str, vehicle: Vehicle, dt: float, reading: Reading | None = None,
              action_thrusters: Sequence[int] | None = None, **overrides: Any) -> PIDController:
        """The paper's PID for ``task`` on ``vehicle`` at period ``dt`` (s); ``overrides`` are
        :class:`PIDConfig` fields."""
        config = replace(PIDConfig.paper(task, reading), **overrides)
        return cls(vehicle, dt, config, action_thrusters)

    @classmethod
    def for_env(cls, env: Any, reading: Reading | None = None, task: str | None = None,
                **overrides: Any) -> PIDController:
        """The paper's PID matching a uuvrl env (single or vector): its vehicle, ``dt``, task
        (from ``env.unwrapped.task.name`` unless ``task`` is given) and action thrusters."""
        base = env.unwrapped
        name = task or getattr(getattr(base, "task", None), "name", None)
        if name is None:
            raise ValueError("cannot tell the env's task; pass task='depth-attitude' or 'depth-tracking'")
        return cls.paper(name, base.vehicle, float(base.dt), reading,
                         getattr(base, "actuated_thrusters", None), **overrides)

    @classmethod
    def expert_for_env(cls, env: Any) -> PIDController:
        """The paper's PID as the learners' expert and reference on ``env``: :meth:`for_env` in
        the reading that settles on the env's vehicle (:data:`SETTLING_READING`; the task's
        default elsewhere). The learners' ``paper`` expert, the residual's ``pid`` base and the
        validation's reference PID are this one."""
        base = env.unwrapped
        task = getattr(getattr(base, "task", None), "name", None)
        reading = SETTLING_READING.get(base.vehicle.name) if task == "depth-attitude" else None
        return cls.for_env(env, reading)

    @property
    def n_envs(self) -> int:
        return int(self._last_t.shape[0])

    def reset(self, n_envs: int) -> None:
        """Clear integrators and derivative memory for ``n_envs`` environments."""
        if n_envs < 1:
            raise ValueError(f"n_envs must be >= 1, got {n_envs!r}")
        self.loop.reset(n_envs)
        self._last_t = np.full(n_envs, -np.inf)
        z3 = np.zeros((n_envs, 3))
        self.terms = PIDTerms(z3, z3, z3, z3, z3, np.zeros((n_envs, self.action_thrusters.size)))

    def targets(self, reference: FloatArray) -> FloatArray:
        """Loop set-points (N, 3) = [z, phi, theta] from a task reference (N, 3) or (N, 1)."""
        if reference.shape[1] == 3:
            return reference
        if reference.shape[1] == 1:
            return np.concatenate([reference, np.zeros((reference.shape[0], 2))], axis=1)
        raise ValueError(
            "PID reference must be [z, phi, theta] (width 3) or [z] (width 1), "
            f"got width {reference.shape[1]}"
        )

    def act(self, obs: FloatArray, info: Mapping[str, Any]) -> FloatArray:
        """Actions (N, n_act) in [-1, 1] for the ``action_thrusters`` from batched ``info``
        (``obs`` is not used)."""
        n = self.n_envs
        state, ref, t = check_info(info, n, self.vehicle.n_state)
        restart = t <= self._last_t
        self._last_t = t.copy()
        u = self.loop.step(self.targets(ref), state[:, self.state_idx], restart)
        if self.config.reading == "normalized":
            heave = u[:, :1] * self.sign_pattern[0]
            att = u[:, 1:2] * self.sign_pattern[1] + u[:, 2:3] * self.sign_pattern[2]
            if self.config.attitude_priority:
                a_sub = priority_mix(heave, att, np.ones(self.limit_n.shape))
            else:
                a_sub = np.clip(heave + att, -1.0, 1.0)
            thrust_sub = a_sub * self.limit_n
        else:
            heave = u[:, :1] * self.pinv[:, 0]
            att = u[:, 1:2] * self.pinv[:, 1] + u[:, 2:3] * self.pinv[:, 2]
            if self.config.attitude_priority:
                thrust_sub = priority_mix(heave, att, self.limit_n)
            else:
                thrust_sub = allocate(u, self.layout, self.limit_n)
            thrust_sub = np.clip(thrust_sub, -self.limit_n, self.limit_n)
            a_sub = thrust_sub / self.limit_n
        full = np.zeros((n, self.vehicle.n_thrusters))
        full[:, self.actuated] = a_sub
        action = full[:, self.action_thrusters]
        lp = self.loop
        tau_n = thrust_sub @ self.layout.T
        self.terms = PIDTerms(lp.p_term, lp.i_term, lp.d_term, lp.u, tau_n, action)
        return action

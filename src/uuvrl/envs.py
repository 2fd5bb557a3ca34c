"""Gymnasium adapters over :class:`uuvrl.simulator.Simulator` and a task (:mod:`uuvrl.tasks`).

- :func:`action_to_thrust` / :func:`thrust_to_action`: the one map between actions in [-1, 1]
  and thrust in newtons (clip, then scale by the thruster's limit).
- :class:`UUVEnv`: one vehicle (``gymnasium.Env``).
- :class:`UUVVectorEnv`: N vehicles stepped in one ``Simulator.step`` call
  (``gymnasium.vector.VectorEnv``, next-step autoreset).
- :func:`register_envs`: the ids ``uuvrl/DepthAttitude-v0``, ``uuvrl/DepthTracking-v0`` and
  ``uuvrl/BlueROV2DepthAttitude-v0`` (run on ``import uuvrl``).

Both envs run on the same batched episode engine (:class:`EpisodeEngine`), so a vector env
of N is N single envs by construction; ``docs/envs.md`` lists the options, spaces, info keys and
the reward definitions.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium
import numba
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from uuvrl.domain import DomainRandomisation, World, draw_world, runaway_bounds
from uuvrl.ocean import CurrentProfile, make_current
from uuvrl.rendering import render_frame
from uuvrl.sensing import DelayLine, Sensors, delay_steps, sensor_bias
from uuvrl.simulator import Simulator, StepResult
from uuvrl.tasks import SCENARIOS, TASK_STATE_NAMES, Task, get_task, task_state_indices
from uuvrl.tasks.base import REWARD_TERMS, TaskKernels
from uuvrl.tasks.ids import env_registrations
from uuvrl.thrusters import ThrusterFault
from uuvrl.vehicles import BATTERY_VEHICLES, Vehicle, get_vehicle
from uuvrl.vehicles.perturb import ModelScale, scaled_vehicle

FloatArray = NDArray[np.float64]

ENV_IDS: dict[str, dict[str, str]] = env_registrations()
"""Registered Gymnasium ids and their options (from the one task table, :mod:`uuvrl.tasks.ids`)."""
INFO_KEYS: tuple[str, ...] = (
    "state", "measured_state", "t", "thrust_command_n", "thrust_applied_n", "reference", "reward_terms",
)


@numba.vectorize(["float64(float64, float64)"], cache=True)
def _action_thrust(action, limit_n):  # type: ignore[no-untyped-def]
    """The map of :func:`action_to_thrust` as a ufunc (the envs write it into their buffers)."""
    if action > 1.0:
        action = 1.0
    elif action < -1.0:
        action = -1.0
    return action * limit_n


_ACTION_THRUST: np.ufunc = _action_thrust.ufunc  # the plain numpy ufunc: less call overhead


def action_to_thrust(action: Any, limit_n: Any) -> FloatArray:
    """Thrust (N) for normalised actions: ``clip(action, -1, 1) * limit_n`` (broadcast)."""
    return _ACTION_THRUST(np.asarray(action, dtype=np.float64), np.asarray(limit_n, np.float64))  # type: ignore[no-any-return]


def thrust_to_action(thrust_n: Any, limit_n: Any) -> FloatArray:
    """Normalised action for thrust (N): ``clip(thrust_n / limit_n, -1, 1)`` (inverse of above)."""
    lim = np.asarray(limit_n, dtype=np.float64)
    return np.clip(np.asarray(thrust_n, dtype=np.float64) / lim, -1.0, 1.0)


def actuated_thrusters(vehicle: Vehicle, use_horizontal: bool = False) -> NDArray[np.intp]:
    """0-based indices of the thrusters the actions drive.

    Without ``use_horizontal``: the thrusters that push in heave (a non-zero entry in the ``Z``
    row of ``E``), i.e. ODIN's four and the BlueROV2 Heavy's vertical 5-8; the others are held
    at zero thrust. With it (or on a vehicle without a ``Z`` channel): every thruster.
    """
    if use_horizontal or "Z" not in vehicle.tau_names:
        return np.arange(vehicle.n_thrusters, dtype=np.intp)
    z_row = vehicle.layout[vehicle.tau_names.index("Z")]
    return np.flatnonzero(np.abs(z_row) > 1e-9).astype(np.intp)


@dataclass(frozen=True)
class EnvOptions:
    """The env's keyword options, validated (unknown names are rejected, listing these)."""

    task: str | Task = "depth-attitude"
    """Task name (``depth-attitude``, ``depth-tracking``) or a built :class:`~uuvrl.tasks.Task`."""
    vehicle: str | Vehicle = "odin"
    """Vehicle registry name (``odin``, ``bluerov2-heavy``) or a built vehicle."""
    observation: str | None = None
    """Observation set of the task (None: the task's default, ``errors`` / ``tracking``)."""
    scenario: str = "random"
    """``random`` (training starts and targets drawn per episode) or ``paper`` (the paper's test)."""
    early_termination: bool | None = None
    """End the episode in the reward's terminal case (None: on for ``random``, off for ``paper``)."""
    dt: float | None = None
    """Control period, s (None: the task's default, 0.1 s task 1, 0.5 s task 2)."""
    max_steps: int | None = None
    """Steps before truncation (None: the task's default, 600)."""
    current: str | CurrentProfile | None = None
    """Current profile name (see :func:`uuvrl.ocean.make_current`) or profile; None: no current."""
    current_params: Mapping[str, Any] | None = None
    """Keyword parameters of the named current profile."""
    faults: Sequence[ThrusterFault | str] | str = ()
    """Thruster faults: :class:`~uuvrl.thrusters.ThrusterFault` or specs like ``"4:0.5"``."""
    thruster_lag_s: float = 0.0
    """First-order lag from commanded to produced thrust, s (0: none)."""
    obs_noise_std: float | Sequence[float] = 0.0
    """Std of Gaussian noise on the observation (scalar or one per entry), seeded; the same
    samples reach ``info["measured_state"]`` (:mod:`uuvrl.sensing`)."""
    sensor_bias: float | Sequence[float] = 0.0
    """Sensor offset on ``[z, phi, theta, w, p, q]`` (scalar or 6), as the noise is applied."""
    control_delay_steps: int = 0
    """Control periods from an action to its application (0: none; zero thrust until then)."""
    initial_state: Sequence[float] | None = None
    """Explicit start: 6 task-state values ``[z, phi, theta, w, p, q]`` or a full vehicle
    state (the others 0); one row or one per env. Overrides the scenario's start."""
    target: Sequence[float] | None = None
    """Explicit task 1 target ``[z, phi, theta]`` (one row or one per env)."""
    use_horizontal: bool = False
    """Let the actions drive every thruster, not only the heave thrusters (BlueROV2: 8 actions)."""
    task_params: Mapping[str, Any] | None = None
    """Overrides of the task's settings (fields of the task dataclass)."""
    substeps: int | None = None
    """RK4 sub-steps per control step (None: the simulator's default)."""
    model_scale: Mapping[str, float] | None = None
    """Model mismatch: multipliers ``mass``, ``added_mass``, ``damping``, ``buoyancy`` on the
    registry vehicle's model (:mod:`uuvrl.vehicles.perturb`); None: the nominal model."""
    domain: Mapping[str, Any] | None = None
    """Per-episode draws of current, thruster fault and model (:class:`uuvrl.domain.
    DomainRandomisation`'s fields); None: every episode in the same conditions. One vehicle per
    env (``UUVEnv``, or a vector env of 1)."""
    runaway: Sequence[float] | None = None
    """``[depth_m, angle_rad]``: truncate the episode (no terminal value: the return still counts
    what would follow) once the depth error exceeds ``depth_m`` or a roll or pitch error exceeds
    ``angle_rad``, where the task no longer means anything; None: never."""

    @classmethod
    def from_options(cls, options: Mapping[str, Any]) -> EnvOptions:
        """Build from keyword options, naming unknown ones and listing the allowed."""
        allowed = [f.name for f in dataclasses.fields(cls)]
        bad = sorted(set(options) - set(allowed))
        if bad:
            raise ValueError(f"unknown env option(s) {bad}; allowed are {allowed}")
        return cls(**options)


class EpisodeEngine:
    """Episode state of ``n`` vehicles over one simulator: the batched core of both envs.

    Arrays are (n, ...): vehicle state, time since reset (s), step count, goal, last commanded
    thrust (F_{t-1} of the smoothness term), lagged thrust, and what the last step reported.
    """

    def __init__(self, config: EnvOptions, n: int) -> None:
        self.config = cfg = config
        self.n = int(n)
        self.task: Task = get_task(cfg.task, cfg.task_params)
        self.vehicle: Vehicle = cfg.vehicle if isinstance(cfg.vehicle, Vehicle) else get_vehicle(cfg.vehicle)
        self.model_scale = ModelScale.from_mapping(cfg.model_scale)
        self.domain = DomainRandomisation.from_mapping(cfg.domain)
        if (not self.model_scale.nominal or (self.domain is not None and self.domain.model_spread)) \
                and isinstance(cfg.vehicle, Vehicle):
            raise ValueError("options 'model_scale' and 'domain.model_spread' need a vehicle by "
                             "registry name (odin, bluerov2-heavy), not a built Vehicle")
        if self.domain is not None and n != 1:
            raise ValueError(f"option 'domain' draws one world per episode and needs one vehicle "
                             f"per env (UUVEnv or a vector env of 1), got {n}")
        if not self.model_scale.nominal:
            self.vehicle = scaled_vehicle(self.vehicle.name, self.model_scale)
        if self.domain is not None and self.domain.battery_volts is not None \
                and self.vehicle.name not in BATTERY_VEHICLES:
            raise ValueError(f"option 'domain.battery_volts' needs a vehicle with T200 thrusters "
                             f"{sorted(BATTERY_VEHICLES)}, got {self.vehicle.name!r}")
        self.runaway = None if cfg.runaway is None else runaway_bounds(cfg.runaway)
        self.world: World | None = None
        """This episode's draw under ``domain`` (None without it)."""
        self.observation: str = self.task.default_observation if cfg.observation is None else cfg.observation
        self.observation_names = self.task.check_observation(self.observation)
        self.scenario: str = self.task.check_scenario(cfg.scenario)
        if cfg.early_termination is None:
            self.early_termination = self.task.default_early_termination(self.scenario)
        elif isinstance(cfg.early_termination, (bool, np.bool_)):
            self.early_termination = bool(cfg.early_termination)
        else:
            raise ValueError(
                f"option 'early_termination' must be True, False or None, got {cfg.early_termination!r}"
            )
        self.dt = _positive("dt", self.task.default_dt if cfg.dt is None else cfg.dt)
        steps = self.task.default_max_steps if cfg.max_steps is None else cfg.max_steps
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise ValueError(f"option 'max_steps' must be an integer >= 1, got {steps!r}")
        self.max_steps = int(steps)
        if not isinstance(cfg.use_horizontal, (bool, np.bool_)):
            raise ValueError(f"option 'use_horizontal' must be True or False, got {cfg.use_horizontal!r}")
        try:
            current = make_current(cfg.current, **dict(cfg.current_params or {}))
        except (TypeError, ValueError) as err:
            raise ValueError(f"option 'current': {err}") from None
        lag = cfg.thruster_lag_s
        if not (isinstance(lag, (int, float)) and math.isfinite(lag) and lag >= 0):
            raise ValueError(f"option 'thruster_lag_s' must be a number >= 0, got {lag!r}")
        try:
            self.simulator = Simulator(self.vehicle, dt=self.dt, substeps=cfg.substeps, current=current,
                                       faults=_parse_faults(cfg.faults), thruster_lag_s=float(lag))
        except ValueError as err:
            text = str(err)
            if text.startswith("thruster_lag_s"):
                text = f"option {text}"
            elif not text.startswith("option"):
                text = f"option 'faults'/'substeps': {text}"
            raise ValueError(text) from None
        if self.domain is not None and self.domain.thruster_lag_s is not None:
            lo, hi = self.domain.thruster_lag_s
            floor = self.simulator.substep_s / 2.0
            if hi > 0 and lo < floor:
                raise ValueError(f"option 'domain.thruster_lag_s' = {[lo, hi]}: every drawn lag must be at "
                                 f"least half the RK4 sub-step ({floor:.6g} s), so the low end must be "
                                 f">= {floor:.6g} s (or the range [0, 0])")
        self._base_current, self._base_faults = current, self.simulator.faults.faults
        self._base_lag = float(lag)
        self.state_idx = task_state_indices(self.vehicle)
        self.actuated = actuated_thrusters(self.vehicle, bool(cfg.use_horizontal))
        self.limit_n = np.array(self.vehicle.thrust_limit_n, dtype=np.float64)  # writable: one kernel type
        self.action_limit_n = self.limit_n[self.actuated]
        self.obs_dim = len(self.observation_names)
        self.noise_std = _noise_std(cfg.obs_noise_std, self.obs_dim)
        self._base_bias = sensor_bias(cfg.sensor_bias)  # the fixed offset a drawn one adds to
        self.sensors = Sensors(self.observation_names, self.state_idx, self.noise_std,
                               self._base_bias)
        self.delay = DelayLine(n, len(self.actuated), delay_steps(cfg.control_delay_steps))
        self._initial = None if cfg.initial_state is None else self._initial_rows(cfg.initial_state)
        self._target = None if cfg.target is None else self._target_rows(cfg.target)

        nx, n_thr = self.vehicle.n_state, self.vehicle.n_thrusters
        self.x = np.zeros((n, nx))
        self.t = np.zeros(n)
        self.steps = np.zeros(n, dtype=np.int64)
        self.goal = np.zeros((n, self.task.goal_dim))
        # commanded (F_{t-1}), applied, produced thrust: one block, laid out as StepResult's
        self._thr_rows = np.zeros((3, n, n_thr))
        self.prev_cmd_n, self.applied_n, self.thrust_state_n = self._thr_rows
        self.term_names: tuple[str, ...] = REWARD_TERMS
        self.terms = np.zeros((len(REWARD_TERMS), n))
        """Reward terms of the last step, (len(term_names), n)."""
        self.noise = np.zeros((n, self.max_steps + 1, self.obs_dim)) if self.noise_std.any() else None
        self.runaway_rows = np.zeros(n, dtype=np.bool_)
        """Rows the last step truncated for ``runaway``."""
        # hot-step buffers: the command, what the simulator and the reward write, then commit
        self._obs_code = self.task.observation_code(self.observation)
        self._noise_arg = self.noise if self.noise is not None else np.zeros((n, 0, self.obs_dim))
        self._all_actuated = len(self.actuated) == n_thr
        self._cmd = np.zeros((n, n_thr))
        self._next_thr = np.zeros((3, n, n_thr))
        self._next = StepResult(np.zeros((n, nx)), *self._next_thr)
        self._t_next = np.full(n, self.dt)
        self._all_rows = np.ones(n, dtype=np.bool_)
        self._post_step = _post_step_kernel(self.task.kernels)
        self._ref = np.zeros((n, len(self.task.reference_names)))  # reference at self.t
        self._settings = self.task.settings

    # -- option rows --------------------------------------------------------------------------
    def _initial_rows(self, value: Any) -> FloatArray:
        """Full vehicle start states, (1 or n, n_state), from 6 task-state or n_state values."""
        arr = np.array(value, dtype=np.float64, ndmin=1)
        rows = arr if arr.ndim == 2 else arr[None, :]
        nx = self.vehicle.n_state
        if rows.ndim != 2 or rows.shape[1] not in (6, nx) or rows.shape[0] not in (1, self.n):
            raise ValueError(
                f"option 'initial_state' must have 6 values {list(TASK_STATE_NAMES)} or "
                f"{nx} values {list(self.vehicle.state_names)} (one row or {self.n}), got shape {arr.shape}"
            )
        if not np.isfinite(rows).all() or np.abs(rows).max(initial=0.0) > MAX_ABS_START:
            raise ValueError(f"option 'initial_state' must be finite and within +/-{MAX_ABS_START:g} "
                             f"(m, rad, m/s, rad/s), got {value!r}")
        if rows.shape[1] == nx:
            return rows
        full = np.zeros((rows.shape[0], nx))
        full[:, self.state_idx] = rows
        return full

    def _target_rows(self, value: Any) -> FloatArray:
        arr = np.array(value, dtype=np.float64, ndmin=1)
        if not np.isfinite(arr).all() or np.abs(arr).max(initial=0.0) > MAX_ABS_START:
            raise ValueError(f"option 'target' must be finite and within +/-{MAX_ABS_START:g} "
                             f"(m, rad), got {value!r}")
        n = arr.shape[0] if arr.ndim == 2 else 1
        if n not in (1, self.n):
            raise ValueError(f"option 'target' needs one row or {self.n}, got shape {arr.shape}")
        return self.task.goal_from_target(arr, n)

    @staticmethod
    def _pick(rows_value: FloatArray, rows: NDArray[np.intp]) -> FloatArray:
        return rows_value[np.zeros(len(rows), np.intp)] if rows_value.shape[0] == 1 else rows_value[rows]

    # -- episodes -------------------------------------------------------------------------------
    def reset_rows(
        self, rows: NDArray[np.intp], rngs: Sequence[np.random.Generator],
        options: Mapping[str, Any] | None = None,
    ) -> None:
        """Start new episodes in ``rows``, one generator per row (draws: episode, then noise)."""
        rows = np.asarray(rows, dtype=np.intp)
        options = dict(options or {})
        bad = sorted(set(options) - {"initial_state", "target"})
        if bad:
            raise ValueError(f"unknown reset option(s) {bad}; allowed are ['initial_state', 'target']")
        k = len(rows)
        states, goals, noises = [], [], []
        for rng in rngs:
            ep = self.task.sample_episode(rng, 1, self.scenario)
            states.append(ep.task_state)
            goals.append(ep.goal)
            if self.noise is not None:
                noises.append(rng.standard_normal((self.max_steps + 1, self.obs_dim)))
        full = np.zeros((k, self.vehicle.n_state))
        full[:, self.state_idx] = np.concatenate(states)
        goal = np.concatenate(goals)
        initial = self._initial
        if "initial_state" in options:
            initial = self._initial_rows(options["initial_state"])
        if initial is not None:
            full = self._pick(initial, rows)
        target = self._target_rows(options["target"]) if "target" in options else self._target
        if target is not None:
            goal = self._pick(target, rows)
        self.x[rows] = full
        self.t[rows] = 0.0
        self._t_next[rows] = self.dt  # (steps + 1) * dt
        self.steps[rows] = 0
        self.goal[rows] = goal
        self.prev_cmd_n[rows] = 0.0
        self.thrust_state_n[rows] = 0.0
        self.applied_n[rows] = 0.0
        self.terms[:, rows] = 0.0
        if self.noise is not None:
            self.noise[rows] = np.stack(noises)
        self.delay.clear(rows)
        if self.domain is not None and self.domain.active:
            self._draw_world(rngs[0])
        self.task.reference_into(self.t, self.goal, self._ref)

    def _draw_world(self, rng: np.random.Generator) -> None:
        """Draw this episode's current, fault and model (``domain``) and put them in the simulator."""
        assert self.domain is not None
        world = draw_world(self.domain, rng, self.task.name, self.vehicle.tau_names, self.actuated.tolist(),
                           self.model_scale)
        faults = list(self._base_faults)
        if world.fault is not None and all(f.thruster != world.fault.thruster for f in faults):
            faults.append(world.fault)
        params = None
        if self.domain.model_spread:
            params = scaled_vehicle(self.vehicle.name, world.model).params
        limit = self.limit_n
        if world.battery_volts is not None:  # the produced thrust saturates lower, never higher
            limit = np.minimum(self.limit_n, BATTERY_VEHICLES[self.vehicle.name](world.battery_volts))
        self.simulator.set_conditions(
            params=params, faults=faults,
            current=world.current if world.current is not None else self._base_current,
            thrust_limit_n=limit,
            thruster_lag_s=self._base_lag if world.thruster_lag_s is None else world.thruster_lag_s)
        if self.domain.control_delay_steps is not None:
            self.delay.set_delay(int(world.control_delay_steps or 0))
        if world.sensor_bias is not None:
            self.sensors.set_bias(self._base_bias + np.asarray(world.sensor_bias))
        self.world = world

    def step(
        self, actions: Any, active: NDArray[np.bool_] | None = None
    ) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.bool_]]:
        """Advance the ``active`` rows (default all) by one period under ``actions`` (n, n_act).

        Returns (reward, terminated, truncated), each (n,) and new; inactive rows (about to be
        reset) are left as they were and get 0 / False.
        """
        return self.step_observe(actions, active)[1:]

    def step_observe(
        self, actions: Any, active: NDArray[np.bool_] | None = None
    ) -> tuple[NDArray[np.float32], FloatArray, NDArray[np.bool_], NDArray[np.bool_]]:
        """:meth:`step`, then :meth:`observe`, in one compiled call after the simulator's."""
        a = np.asarray(actions)
        n = self.n
        if a.shape != (n, len(self.actuated)):
            raise ValueError(f"actions must have shape ({n}, {len(self.actuated)}), got {a.shape}")
        a = self.delay.push(a)
        if self._all_actuated:
            _ACTION_THRUST(a, self.action_limit_n, out=self._cmd)
        else:
            self._cmd[:, self.actuated] = _ACTION_THRUST(a, self.action_limit_n)
        # every row goes through the simulator, so that row i stays vehicle i of the batch (a
        # per-vehicle current stream, e.g. gauss-markov, is indexed by it); only active rows keep it
        nxt = self.simulator._step_into(self.x, self._cmd, self.t, self.thrust_state_n, self.steps,
                                        self._next)  # the engine's own kernel-ready buffers
        reward = np.empty(n)
        terminated = np.empty(n, dtype=np.bool_)
        truncated = np.empty(n, dtype=np.bool_)
        obs = np.empty((n, self.obs_dim), dtype=np.float32)
        self._post_step(self._all_rows if active is None else np.asarray(active, dtype=np.bool_),
                        self.state_idx, self.goal, self.limit_n, self._settings, self._obs_code,
                        self.noise_std, self._noise_arg, self.early_termination, self.max_steps,
                        self.dt, self.x, self.t, self._t_next, self.steps, self._thr_rows,
                        self.terms, nxt.state, self._next_thr, reward, terminated, truncated, obs,
                        self._ref)
        self.sensors.add_bias(obs)
        if self.runaway is not None:
            self._truncate_runaway(truncated, active)
        return obs, reward, terminated, truncated

    def _truncate_runaway(self, truncated: NDArray[np.bool_], active: NDArray[np.bool_] | None) -> None:
        """Set ``truncated`` where the depth or an attitude error is beyond ``runaway``; the rows
        are in :attr:`runaway_rows` until the next step."""
        assert self.runaway is not None
        depth_m, angle_rad = self.runaway
        names = self.task.reference_names
        z = self.x[:, self.state_idx[0]] - self._ref[:, 0]
        out = np.abs(z) > depth_m
        for k, name in ((1, "phi"), (2, "theta")):
            ref = self._ref[:, names.index(name)] if name in names else 0.0
            out |= np.abs(self.x[:, self.state_idx[k]] - ref) > angle_rad
        if active is not None:
            out &= np.asarray(active, dtype=np.bool_)
        self.runaway_rows = out
        truncated |= out

    def observe(self) -> NDArray[np.float32]:
        """Observations of every row (n, obs_dim), float32 (new), with the row's noise at its step."""
        obs = np.empty((self.n, self.obs_dim), dtype=np.float32)
        self.task.observe_into(self.x, self.state_idx, self.t, self.goal, self._obs_code,
                               self.noise_std, self._noise_arg, self.steps, obs)
        self.sensors.add_bias(obs)
        return obs

    def reference(self) -> FloatArray:
        """The task's reference of every row at its time, (n, n_ref) (new)."""
        return self._ref.copy()  # kept current by reset_rows and the step

    def info(self) -> dict[str, Any]:
        """Info arrays of every row: the keys of :data:`INFO_KEYS`, each with a leading n axis."""
        return {
            "state": self.x.copy(),
            "measured_state": self.sensors.measured(self.x, self.noise, self.steps),
            "t": self.t.copy(),
            "thrust_command_n": self.prev_cmd_n.copy(),
            "thrust_applied_n": self.applied_n.copy(),
            "reference": self.reference(),
            "reward_terms": dict(zip(self.term_names, self.terms.copy())),
        }

    def row_info(self, i: int) -> dict[str, Any]:
        """One row's info (what :class:`UUVEnv` returns): new arrays for vectors, floats for scalars."""
        thrust = self._thr_rows[:2, i].copy()  # commanded, applied: one copy, two rows
        return {
            "state": self.x[i].copy(),
            "measured_state": self.sensors.measured(
                self.x[i:i + 1], None if self.noise is None else self.noise[i:i + 1], self.steps[i:i + 1])[0],
            "t": float(self.t[i]),
            "thrust_command_n": thrust[0],
            "thrust_applied_n": thrust[1],
            "reference": self._ref[i].copy(),
            "reward_terms": dict(zip(self.term_names, self.terms[:, i].tolist())),
        }


_POST_STEP: dict[TaskKernels, Callable[..., None]] = {}


def _post_step_kernel(kernels: TaskKernels) -> Callable[..., None]:
    """The compiled rest of an env step for one task (memoised): reward, commit, observation.

    The task's kernels are bound into it (as the simulator binds the vehicle's derivative), so
    a step is one call after the simulator's. Arguments: see :meth:`EpisodeEngine.step_observe`;
    ``ref`` receives the reference at the new times (the engine's copy for the info).
    """
    kernel = _POST_STEP.get(kernels)
    if kernel is not None:
        return kernel
    reward_kernel, observe_kernel, reference_kernel = kernels.reward, kernels.observe, kernels.reference

    @numba.njit
    def post_step(active, idx, goal, limit, s, obs_code, noise_std, noise, early_termination,  # type: ignore[no-untyped-def]
                  max_steps, dt, x, t, t_next, steps, thr_rows, terms, new_x, new_thr, reward,
                  terminated, truncated, obs, ref):
        n = x.shape[0]
        new_terms = np.empty(terms.shape)
        new_reward = np.empty(n)
        case = np.empty(n, dtype=np.int8)
        reward_kernel(new_x, idx, t_next, goal, new_thr[0], thr_rows[0], limit, s, new_terms,
                      new_reward, case)
        _commit(active, x, t, t_next, steps, thr_rows, terms, new_x, new_thr, new_terms,
                new_reward, case, early_termination, max_steps, dt, reward, terminated, truncated)
        observe_kernel(x, idx, t, goal, s, obs_code, noise_std, noise, steps, obs)
        reference_kernel(t, goal, s, ref)

    _POST_STEP[kernels] = post_step
    return post_step  # type: ignore[no-any-return]


@numba.njit(cache=True)
def _commit(active, x, t, t_next, steps, thr_rows, terms, new_x, new_thr, new_terms,  # type: ignore[no-untyped-def]
            new_reward, case, early_termination, max_steps, dt, reward, terminated, truncated):
    """Keep the step's results in the active rows and count their steps; write reward and flags.

    Terminated: the attitude left the model's range (case 0) or the terminal case (2) with early
    termination on; truncated: the step count reached ``max_steps``. Inactive rows: 0 / False.
    """
    for i in range(x.shape[0]):
        if not active[i]:
            reward[i] = 0.0
            terminated[i] = False
            truncated[i] = False
            continue
        for j in range(x.shape[1]):
            x[i, j] = new_x[i, j]
        for r in range(thr_rows.shape[0]):
            for c in range(thr_rows.shape[2]):
                thr_rows[r, i, c] = new_thr[r, i, c]
        for k in range(terms.shape[0]):
            terms[k, i] = new_terms[k, i]
        reward[i] = new_reward[i]
        terminated[i] = case[i] == 0 or (case[i] == 2 and early_termination)
        truncated[i] = steps[i] + 1 >= max_steps
        steps[i] += 1
        t[i] = t_next[i]
        t_next[i] = float(steps[i] + 1) * dt


def _positive(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) \
            or not math.isfinite(value) or value <= 0:
        raise ValueError(f"option {name!r} must be a finite number > 0, got {value!r}")
    return float(value)


MAX_ABS_START = 1e4
"""Largest magnitude of an explicit start state or target entry (m, rad, m/s, rad/s): beyond
it the model's squares overflow and the episode's metrics would not be finite."""


def _noise_std(value: Any, obs_dim: int) -> FloatArray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(obs_dim, float(arr))
    if arr.shape != (obs_dim,) or not np.isfinite(arr).all() or (arr < 0).any():
        raise ValueError(
            f"option 'obs_noise_std' must be a number >= 0 or {obs_dim} of them, got {value!r}"
        )
    return arr


def _parse_faults(faults: Any) -> list[ThrusterFault]:
    items = [faults] if isinstance(faults, (str, ThrusterFault)) else list(faults or ())
    out = []
    for item in items:
        if isinstance(item, ThrusterFault):
            out.append(item)
        elif isinstance(item, str):
            try:
                out.append(ThrusterFault.parse(item))
            except ValueError as err:
                raise ValueError(f"option 'faults': {err}") from None
        else:
            raise ValueError(
                f"option 'faults' takes ThrusterFault objects or strings like '4:0.5', got {item!r}"
            )
    return out


def _spaces(engine: EpisodeEngine) -> tuple[Any, Any]:
    # unbounded in principle (roll has no restoring moment, depth no floor): the float32 range,
    # finite so that checkers and wrappers that scale by the bounds do not meet infinities
    big = float(np.finfo(np.float32).max)
    obs = spaces.Box(-big, big, shape=(engine.obs_dim,), dtype=np.float32)
    act = spaces.Box(-1.0, 1.0, shape=(len(engine.actuated),), dtype=np.float32)
    return obs, act


class _EngineAccess:
    """The attributes controllers and learners read (``env.unwrapped.dt`` etc.)."""

    engine: EpisodeEngine

    @property
    def task(self) -> Task:
        return self.engine.task

    @property
    def vehicle(self) -> Vehicle:
        return self.engine.vehicle

    @property
    def simulator(self) -> Simulator:
        return self.engine.simulator

    @property
    def dt(self) -> float:
        """Control period, s."""
        return self.engine.dt

    @property
    def max_steps(self) -> int:
        return self.engine.max_steps

    @property
    def actuated_thrusters(self) -> NDArray[np.intp]:
        """0-based indices of the thrusters the actions drive (action j -> thruster actuated[j])."""
        return self.engine.actuated

    @property
    def early_termination(self) -> bool:
        return self.engine.early_termination


class UUVEnv(_EngineAccess, gymnasium.Env[NDArray[np.float32], NDArray[np.float32]]):
    """One vehicle on one task; options are the fields of :class:`EnvOptions` (``docs/envs.md``)."""

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r} is not allowed; choose None or 'rgb_array'")
        self.engine = EpisodeEngine(EnvOptions.from_options(options), 1)
        self.render_mode = render_mode
        self.metadata = {**type(self).metadata, "render_fps": max(1, round(1.0 / self.dt))}
        self.observation_space, self.action_space = _spaces(self.engine)
        self._action_shape = self.action_space.shape
        self._reset_done = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start an episode; ``options`` may hold ``initial_state`` and ``target`` for this one."""
        super().reset(seed=seed)
        self.engine.reset_rows(np.zeros(1, np.intp), [self.np_random], options)
        self._reset_done = True
        return self.engine.observe()[0], self.engine.row_info(0)

    def step(
        self, action: Any
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        if not self._reset_done:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action)
        if a.shape != self._action_shape:
            raise ValueError(f"action must have shape {self._action_shape}, got {a.shape}")
        e = self.engine
        obs, reward, term, trunc = e.step_observe(a[None, :])
        return obs[0], float(reward[0]), bool(term[0]), bool(trunc[0]), e.row_info(0)

    def render(self) -> NDArray[np.uint8] | None:  # type: ignore[override]
        """An RGB picture (H, W, 3) of the attitude and depth (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            gymnasium.logger.warn("render() called without render_mode; pass render_mode='rgb_array'")
            return None
        e = self.engine
        return render_frame(e.x[0, e.state_idx], e.reference()[0],
                            float(e.t[0]), e.task.reference_names)


class UUVVectorEnv(_EngineAccess, gymnasium.vector.VectorEnv):
    """``num_envs`` vehicles on one task, stepped in one simulator call.

    Autoreset: Gymnasium's default next-step mode. The step after a sub-env ends resets it
    (its action is ignored, reward 0, terminated and truncated False, info the reset info).
    Seeding: ``reset(seed=s)`` gives sub-env ``i`` its own generator seeded ``s + i`` (or
    ``seed[i]`` for a list), as ``SyncVectorEnv`` does; infos are dicts of arrays with a
    leading N axis and Gymnasium's ``_key`` masks (all True: every sub-env reports every key).
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}  # noqa: RUF012

    def __init__(self, num_envs: int = 1, **options: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self.engine = EpisodeEngine(EnvOptions.from_options(options), self.num_envs)
        self.single_observation_space, self.single_action_space = _spaces(self.engine)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rngs: list[np.random.Generator] | None = None
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)

    def reset(
        self, *, seed: int | Sequence[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Reset every sub-env; ``options`` (``initial_state``, ``target``) apply to this reset."""
        if seed is None:
            seeds: list[int | None] = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            super().reset(seed=int(seed))
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed list must have {self.num_envs} entries, got {len(seeds)}")
        old = self._rngs
        # a None seed keeps the sub-env's generator (a fresh one from OS entropy the first time)
        self._rngs = [
            old[i] if (s is None and old is not None) else seeding.np_random(s)[0]
            for i, s in enumerate(seeds)
        ]
        rows = np.arange(self.num_envs, dtype=np.intp)
        self.engine.reset_rows(rows, self._rngs, options)
        self._autoreset[:] = False
        return self.engine.observe(), _with_masks(self.engine.info(), self.num_envs)

    def step(
        self, actions: Any
    ) -> tuple[NDArray[np.float32], FloatArray, NDArray[np.bool_], NDArray[np.bool_], dict[str, Any]]:
        if self._rngs is None:
            raise RuntimeError("call reset() before step()")
        done = self._autoreset
        any_done = bool(done.any())
        obs, reward, term, trunc = self.engine.step_observe(actions, ~done if any_done else None)
        if any_done:
            rows = np.flatnonzero(done)
            self.engine.reset_rows(rows, [self._rngs[i] for i in rows])
            obs = self.engine.observe()
        self._autoreset = term | trunc
        return obs, reward, term, trunc, _with_masks(self.engine.info(), self.num_envs)


def _with_masks(info: dict[str, Any], n: int) -> dict[str, Any]:
    """Add Gymnasium's ``_key`` masks (all True) at every level of a vector info dict."""
    out: dict[str, Any] = {}
    for key, val in info.items():
        out[key] = _with_masks(val, n) if isinstance(val, dict) else val
        out[f"_{key}"] = np.ones(n, dtype=np.bool_)
    return out


def register_envs() -> None:
    """Register the uuvrl env ids with Gymnasium (idempotent); each has a vector entry point."""
    for env_id, kwargs in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="uuvrl.envs:UUVEnv",
            vector_entry_point="uuvrl.envs:UUVVectorEnv",
            kwargs=dict(kwargs),
        )


__all__ = [
    "ENV_IDS",
    "INFO_KEYS",
    "SCENARIOS",
    "EnvOptions",
    "EpisodeEngine",
    "UUVEnv",
    "UUVVectorEnv",
    "action_to_thrust",
    "actuated_thrusters",
    "register_envs",
    "render_frame",
    "thrust_to_action",
]

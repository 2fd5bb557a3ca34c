"""The episode runner: a controller on an env, recorded into an :class:`EpisodeRecord`.

This module owns the episode record (what metrics, plots, demonstrations and the evaluation's
``timeseries.csv`` are made from) and the loop that fills it. :func:`run_episode` works with
any :class:`uuvrl.controllers.Controller` (PID, a learned policy, an ONNX policy) on a single
Gymnasium env built by :mod:`uuvrl.envs`; :func:`run_episodes` does the same over a Gymnasium
vector env and returns one record per sub-env (its first episode).
The record is frozen and checked: times (T+1,), states and references (T+1, ...) including the
start, per-step actions, thrusts, rewards (T, ...).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uuvrl.controllers.base import CONTROLLER_INFO_KEYS, MEASURED_STATE_KEY, Controller, batch_info

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class EpisodeRecord:
    """One episode of a controller on an env; arrays are read-only.

    Time index k = 0..T: ``t[k]``, ``states[k]``, ``references[k]``, ``observations[k]`` are
    at the start of step k (k = T: after the last step); ``actions[k]``, thrusts, rewards and
    reward terms belong to step k = 0..T-1.
    """

    t: FloatArray
    """Times (T+1,), s."""
    states: FloatArray
    """Physical states (T+1, n_x) in ``state_names`` order (ODIN: m, rad, rad, m/s, rad/s, rad/s)."""
    references: FloatArray
    """Task references (T+1, k) in ``reference_names`` order (task 1 ``[z, phi, theta]``,
    task 2 ``[z]``), m / rad."""
    observations: FloatArray
    """Policy observations (T+1, obs_dim)."""
    actions: FloatArray
    """Normalised actions (T, n_act) in [-1, 1], one per ``action_names`` thruster."""
    thrust_command_n: FloatArray
    """Commanded thrust after saturation (T, n_thr), N."""
    thrust_applied_n: FloatArray
    """Thrust after faults (T, n_thr), N."""
    rewards: FloatArray
    """Rewards (T,)."""
    reward_terms: Mapping[str, FloatArray]
    """Named reward terms, each (T,), summing to ``rewards``."""
    terminated: bool
    """The episode ended in a terminal state."""
    truncated: bool
    """The episode ended by its time limit."""
    state_names: tuple[str, ...]
    reference_names: tuple[str, ...]
    """Names of the state entries each reference column targets (e.g. ``("z", "phi", "theta")``)."""
    thruster_names: tuple[str, ...]
    action_names: tuple[str, ...]
    """Thrusters the actions drive (ODIN: all four; BlueROV2: the vertical ones by default)."""
    dt: float
    """Control period, s."""
    label: str = ""
    """Who acted (e.g. ``"PID"``, ``"IL-TD3"``), for legends."""
    controller_terms: Mapping[str, FloatArray] = field(default_factory=dict)
    """Optional controller internals per step (T, ...), e.g. the PID's ``p``, ``i``, ``d``, ``u``."""

    def __post_init__(self) -> None:
        n = self.t.shape[0] - 1
        if n < 0 or self.t.ndim != 1:
            raise ValueError(f"EpisodeRecord.t must have shape (T+1,), got {self.t.shape}")
        expect = {
            "states": (n + 1, len(self.state_names)),
            "references": (n + 1, len(self.reference_names)),
            "actions": (n, len(self.action_names)),
            "thrust_command_n": (n, len(self.thruster_names)),
            "thrust_applied_n": (n, len(self.thruster_names)),
            "rewards": (n,),
        }
        for name, shape in expect.items():
            arr = getattr(self, name)
            if arr.shape != shape:
                raise ValueError(f"EpisodeRecord.{name} must have shape {shape}, got {arr.shape}")
        if self.observations.ndim != 2 or self.observations.shape[0] != n + 1:
            raise ValueError(
                f"EpisodeRecord.observations must have shape ({n + 1}, obs_dim), "
                f"got {self.observations.shape}"
            )
        for key, arr in {**self.reward_terms, **self.controller_terms}.items():
            if arr.shape[:1] != (n,):
                raise ValueError(f"EpisodeRecord term {key!r} must have {n} rows, got {arr.shape}")
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
        for mapping in (self.reward_terms, self.controller_terms):
            for arr in mapping.values():
                arr.setflags(write=False)

    @property
    def n_steps(self) -> int:
        return int(self.actions.shape[0])

    @property
    def episode_return(self) -> float:
        return float(self.rewards.sum())

    def state(self, name: str) -> FloatArray:
        """One state's time series (T+1,), by name."""
        try:
            return self.states[:, self.state_names.index(name)]
        except ValueError:
            raise KeyError(f"no state {name!r}; states are {list(self.state_names)}") from None

    def tracked(self) -> FloatArray:
        """The states the references target (T+1, k)."""
        return np.stack([self.state(n) for n in self.reference_names], axis=1)

    def errors(self) -> FloatArray:
        """Tracking errors ``reference - state`` (T+1, k), angles wrapped to (-pi, pi]."""
        e = self.references - self.tracked()
        angle = np.array([n in ("phi", "theta", "psi") for n in self.reference_names])
        return np.where(angle, (e + math.pi) % (2 * math.pi) - math.pi, e)

    def with_label(self, label: str) -> EpisodeRecord:
        return dataclasses.replace(self, label=label)

    def columns(self) -> dict[str, FloatArray]:
        """Per-step table (T+1 rows) for CSV: time, states, references, then per-step actions,
        thrusts and rewards (NaN in the last row, which has no step)."""
        n = self.n_steps
        pad = np.full(1, np.nan)
        cols: dict[str, FloatArray] = {"t_s": self.t}
        for j, name in enumerate(self.state_names):
            cols[name] = self.states[:, j]
        for j, name in enumerate(self.reference_names):
            cols[f"{name}_ref"] = self.references[:, j]
        for j, name in enumerate(self.action_names):
            cols[f"action_{name}"] = np.concatenate([self.actions[:, j], pad])
        for j, name in enumerate(self.thruster_names):
            cols[f"{name}_command_n"] = np.concatenate([self.thrust_command_n[:, j], pad])
        for j, name in enumerate(self.thruster_names):
            cols[f"{name}_applied_n"] = np.concatenate([self.thrust_applied_n[:, j], pad])
        cols["reward"] = np.concatenate([self.rewards, pad])
        for key, arr in self.reward_terms.items():
            cols[f"reward_{key}"] = np.concatenate([arr, pad])
        assert all(c.shape == (n + 1,) for c in cols.values())
        return cols


def env_metadata(env: Any) -> dict[str, Any]:
    """What a record needs from an env: state, reference, thruster and action names, ``dt``."""
    base = env.unwrapped
    vehicle = base.vehicle
    task = getattr(base, "task", None)
    ref_names = getattr(task, "reference_names", None)
    act = getattr(base, "actuated_thrusters", None)
    names = tuple(vehicle.thruster_names)
    return {
        "state_names": tuple(vehicle.state_names),
        "thruster_names": names,
        "action_names": names if act is None else tuple(names[int(i)] for i in act),
        "reference_names": tuple(ref_names) if ref_names is not None else None,
        "dt": float(base.dt),
    }


def _reference_names(meta: Mapping[str, Any], k: int) -> tuple[str, ...]:
    names = meta["reference_names"]
    if names is not None:
        if len(names) != k:
            raise ValueError(f"task reference_names {names} do not match a reference of width {k}")
        return tuple(names)
    if k == 3:
        return ("z", "phi", "theta")
    if k == 1:
        return ("z",)
    raise ValueError(f"cannot name a reference of width {k}; give the task a reference_names")


def check_dt(controller: Controller, dt: float) -> None:
    """Refuse a controller designed for another control period than the env's."""
    c_dt = getattr(controller, "dt", None)
    if c_dt is not None and not math.isclose(float(c_dt), dt, rel_tol=1e-9, abs_tol=1e-12):
        raise ValueError(f"controller dt = {c_dt} s but the env steps with dt = {dt} s")


def _terms_row(controller: Controller, row: int) -> dict[str, FloatArray]:
    terms = getattr(controller, "terms", None)
    if terms is None or not dataclasses.is_dataclass(terms):
        return {}
    out: dict[str, FloatArray] = {}
    for f in dataclasses.fields(terms):
        value = getattr(terms, f.name)
        if isinstance(value, np.ndarray) and value.ndim >= 1:
            out[f.name] = np.array(value[row], dtype=np.float64)
    return out


class _Recorder:
    """Accumulates one episode's arrays, then freezes them into an :class:`EpisodeRecord`."""

    def __init__(self, obs: FloatArray, info: Mapping[str, Any]) -> None:
        self.t = [float(info["t"])]
        self.states = [np.asarray(info["state"], dtype=np.float64)]
        self.refs = [np.asarray(info["reference"], dtype=np.float64).reshape(-1)]
        self.obs = [np.asarray(obs, dtype=np.float64).reshape(-1)]
        self.actions: list[FloatArray] = []
        self.cmd: list[FloatArray] = []
        self.applied: list[FloatArray] = []
        self.rewards: list[float] = []
        self.terms: dict[str, list[float]] = {}
        self.ctrl: dict[str, list[FloatArray]] = {}
        self.terminated = False
        self.truncated = False

    def add(self, action: FloatArray, obs: FloatArray, reward: float, terminated: bool,
            truncated: bool, info: Mapping[str, Any], ctrl: Mapping[str, FloatArray]) -> None:
        self.actions.append(np.asarray(action, dtype=np.float64))
        self.obs.append(np.asarray(obs, dtype=np.float64).reshape(-1))
        self.rewards.append(float(reward))
        self.t.append(float(info["t"]))
        self.states.append(np.asarray(info["state"], dtype=np.float64))
        self.refs.append(np.asarray(info["reference"], dtype=np.float64).reshape(-1))
        self.cmd.append(np.asarray(info["thrust_command_n"], dtype=np.float64))
        self.applied.append(np.asarray(info["thrust_applied_n"], dtype=np.float64))
        for key, value in dict(info.get("reward_terms", {})).items():
            if not key.startswith("_"):
                self.terms.setdefault(key, []).append(float(value))
        for key, value in ctrl.items():
            self.ctrl.setdefault(key, []).append(value)
        self.terminated, self.truncated = bool(terminated), bool(truncated)

    def freeze(self, meta: Mapping[str, Any], label: str) -> EpisodeRecord:
        refs = np.array(self.refs)
        n_thr = len(meta["thruster_names"])
        empty = np.zeros((0, n_thr))
        n_act = len(meta["action_names"])
        return EpisodeRecord(
            t=np.array(self.t),
            states=np.array(self.states),
            references=refs,
            observations=np.array(self.obs),
            actions=np.array(self.actions) if self.actions else np.zeros((0, n_act)),
            thrust_command_n=np.array(self.cmd) if self.cmd else empty,
            thrust_applied_n=np.array(self.applied) if self.applied else empty,
            rewards=np.array(self.rewards),
            reward_terms={k: np.array(v) for k, v in self.terms.items()},
            terminated=self.terminated,
            truncated=self.truncated,
            state_names=meta["state_names"],
            reference_names=_reference_names(meta, refs.shape[1]),
            thruster_names=meta["thruster_names"],
            action_names=meta["action_names"],
            dt=meta["dt"],
            label=label,
            controller_terms={k: np.array(v) for k, v in self.ctrl.items()},
        )


def run_episode(
    controller: Controller,
    env: Any,
    seed: int | None = None,
    options: Mapping[str, Any] | None = None,
    label: str = "",
    max_steps: int | None = None,
) -> EpisodeRecord:
    """Run ``controller`` on a single ``env`` from ``env.reset(seed=seed, options=options)`` until
    it terminates or truncates (or after ``max_steps``) and return the record."""
    meta = env_metadata(env)
    check_dt(controller, meta["dt"])
    obs, info = env.reset(seed=seed, options=dict(options) if options else None)
    controller.reset(1)
    rec = _Recorder(obs, info)
    steps = 0
    while True:
        obs_b = np.asarray(obs, dtype=np.float64).reshape(1, -1)
        action = np.asarray(controller.act(obs_b, batch_info(info)), dtype=np.float64)[0]
        ctrl = _terms_row(controller, 0)
        obs, reward, terminated, truncated, info = env.step(action)
        rec.add(action, obs, float(reward), terminated, truncated, info, ctrl)
        steps += 1
        if terminated or truncated or (max_steps is not None and steps >= max_steps):
            break
    return rec.freeze(meta, label)


def _info_row(info: Mapping[str, Any], i: int) -> dict[str, Any]:
    """Sub-env ``i``'s entries of a Gymnasium vector-env info dict (nested dicts included)."""
    out: dict[str, Any] = {}
    for key, value in info.items():
        if key.startswith("_"):
            continue
        if isinstance(value, Mapping):
            out[key] = _info_row(value, i)
        else:
            out[key] = np.asarray(value)[i]
    return out


def run_episodes(
    controller: Controller,
    vec_env: Any,
    seed: int | None = None,
    options: Mapping[str, Any] | None = None,
    label: str = "",
) -> list[EpisodeRecord]:
    """The first episode of every sub-env of a Gymnasium vector env, acted on as one batch.

    Steps the vector env until every sub-env has ended one episode; what a sub-env does after
    its episode ended (autoreset) is not recorded.
    """
    meta = env_metadata(vec_env.envs[0]) if hasattr(vec_env, "envs") else env_metadata(vec_env)
    check_dt(controller, meta["dt"])
    n = int(vec_env.num_envs)
    obs, info = vec_env.reset(seed=seed, options=dict(options) if options else None)
    controller.reset(n)
    recs = [_Recorder(obs[i], _info_row(info, i)) for i in range(n)]
    done = np.zeros(n, dtype=bool)
    while not done.all():
        batched = {k: np.asarray(info[k]) for k in CONTROLLER_INFO_KEYS}
        if MEASURED_STATE_KEY in info:
            batched[MEASURED_STATE_KEY] = np.asarray(info[MEASURED_STATE_KEY])
        batched["t"] = batched["t"].reshape(n)
        actions = np.asarray(controller.act(np.asarray(obs, dtype=np.float64).reshape(n, -1), batched))
        ctrl_rows = [_terms_row(controller, i) for i in range(n)]
        obs, reward, terminated, truncated, info = vec_env.step(actions)
        final = info.get("final_info")  # SAME_STEP autoreset: the done rows' last info
        for i in (int(k) for k in np.flatnonzero(~done)):
            ended = bool(terminated[i] or truncated[i])
            row = _info_row(final, i) if (ended and final is not None) else _info_row(info, i)
            last_obs = info["final_obs"][i] if (ended and "final_obs" in info) else obs[i]
            recs[i].add(actions[i], last_obs, float(reward[i]), terminated[i], truncated[i], row,
                        ctrl_rows[i])
            done[i] |= ended
    return [r.freeze(meta, label) for r in recs]


__all__ = ["EpisodeRecord", "check_dt", "env_metadata", "run_episode", "run_episodes"]

"""Expert demonstrations: record a controller (the PID) on an env, save to NPZ / HDF5, load back.

A demonstration set is a flat table of T transitions from whole episodes, in episode order.
Field names, shapes and units (also in ``docs/pid.md``, and inside every file):

| field | shape | dtype | unit / meaning |
|---|---|---|---|
| ``observations`` | (T, obs_dim) | float64 | policy observation at the step start |
| ``next_observations`` | (T, obs_dim) | float64 | observation after the step (never a reset one) |
| ``actions`` | (T, n_act) | float64 | normalised action in [-1, 1] (thrust = action x limit) |
| ``rewards`` | (T,) | float64 | reward of the step |
| ``terminated`` | (T,) | bool | the step ended its episode in a terminal state |
| ``truncated`` | (T,) | bool | the step ended its episode by the time limit |
| ``states`` | (T, n_x) | float64 | physical state at the step start (ODIN: m, rad, rad, m/s, rad/s, rad/s) |
| ``next_states`` | (T, n_x) | float64 | physical state after the step |
| ``thrust_command_n`` | (T, n_thr) | float64 | commanded thrust after saturation, N |
| ``thrust_applied_n`` | (T, n_thr) | float64 | thrust after faults, N |
| ``references`` | (T, k) | float64 | reference at the step start (task 1 [z, phi, theta]; task 2 [z]) |
| ``t`` | (T,) | float64 | time since the episode start at the step start, s |
| ``episode_ids`` | (T,) | int64 | 0-based episode number, non-decreasing |

Metadata (``meta``, a JSON object; in NPZ the 0-d string array ``meta_json``, in HDF5 the file
attribute ``meta_json``): ``format``, ``format_version``, ``state_names``, ``reference_names``,
``thruster_names``, ``action_names``, ``dt``, ``n_episodes``, and what produced it (``env_id``,
``env_options``, ``controller``, ``seed``).

Files hold plain numeric and string arrays only: an NPZ loads with
``np.load(path, allow_pickle=False)`` and an HDF5 with any HDF5 reader, without uuvrl. Nothing is
ever pickled.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uuvrl.controllers.base import Controller
from uuvrl.rollout import EpisodeRecord, run_episode, run_episodes

FORMAT = "uuvrl-demonstrations"
FORMAT_VERSION = 1

FIELDS: dict[str, tuple[str, str]] = {
    "observations": ("(T, obs_dim)", "policy observation at the step start"),
    "next_observations": ("(T, obs_dim)", "observation after the step"),
    "actions": ("(T, n_act)", "normalised action in [-1, 1]; thrust = action x limit"),
    "rewards": ("(T,)", "reward of the step"),
    "terminated": ("(T,)", "the step ended its episode in a terminal state"),
    "truncated": ("(T,)", "the step ended its episode by the time limit"),
    "states": ("(T, n_x)", "physical state at the step start, vehicle units (m, rad, m/s, rad/s)"),
    "next_states": ("(T, n_x)", "physical state after the step"),
    "thrust_command_n": ("(T, n_thr)", "commanded thrust after saturation, N"),
    "thrust_applied_n": ("(T, n_thr)", "thrust after faults, N"),
    "references": ("(T, k)", "task reference at the step start, m / rad"),
    "t": ("(T,)", "time since the episode start at the step start, s"),
    "episode_ids": ("(T,)", "0-based episode number, non-decreasing"),
}
"""Every array field: (shape, meaning and unit)."""
_BOOL = ("terminated", "truncated")
_INT = ("episode_ids",)
_META_KEYS = ("state_names", "reference_names", "thruster_names", "action_names", "dt")


class DemonstrationError(ValueError):
    """A demonstration set or file is malformed; the message names the field."""


@dataclass(frozen=True)
class Demonstrations:
    """A validated, read-only demonstration set (see the module docstring for the fields)."""

    observations: NDArray[np.float64]
    next_observations: NDArray[np.float64]
    actions: NDArray[np.float64]
    rewards: NDArray[np.float64]
    terminated: NDArray[np.bool_]
    truncated: NDArray[np.bool_]
    states: NDArray[np.float64]
    next_states: NDArray[np.float64]
    thrust_command_n: NDArray[np.float64]
    thrust_applied_n: NDArray[np.float64]
    references: NDArray[np.float64]
    t: NDArray[np.float64]
    episode_ids: NDArray[np.int64]
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in FIELDS:
            raw = getattr(self, name)
            dtype = np.bool_ if name in _BOOL else np.int64 if name in _INT else np.float64
            arr = np.array(raw, dtype=dtype, copy=True)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        meta = dict(self.meta)
        meta.setdefault("format", FORMAT)
        meta.setdefault("format_version", FORMAT_VERSION)
        object.__setattr__(self, "meta", meta)
        self.validate()

    def validate(self) -> None:
        """Check shapes, finiteness, action range and episode structure (raises naming the field)."""
        n = self.rewards.shape[0] if self.rewards.ndim == 1 else -1
        if n < 0:
            raise DemonstrationError(
                f"demonstrations: rewards must have shape (T,), got {self.rewards.shape}"
            )
        widths = {"obs_dim": self.observations, "n_x": self.states, "n_thr": self.thrust_command_n,
                  "n_act": self.actions, "k": self.references}
        for label, arr in widths.items():
            if arr.ndim != 2 or arr.shape[0] != n:
                raise DemonstrationError(
                    f"demonstrations: a field of width {label} must have shape ({n}, {label}), "
                    f"got {arr.shape}"
                )
        pairs = {"next_observations": self.observations, "next_states": self.states,
                 "thrust_applied_n": self.thrust_command_n}
        for name, like in pairs.items():
            if getattr(self, name).shape != like.shape:
                raise DemonstrationError(
                    f"demonstrations: {name} must have shape {like.shape}, got {getattr(self, name).shape}"
                )
        for name in ("terminated", "truncated", "t", "episode_ids"):
            if getattr(self, name).shape != (n,):
                raise DemonstrationError(
                    f"demonstrations: {name} must have shape ({n},), got {getattr(self, name).shape}"
                )
        for name in FIELDS:
            arr = getattr(self, name)
            if arr.dtype == np.float64 and not np.isfinite(arr).all():
                row = int(np.argwhere(~np.isfinite(arr))[0][0])
                raise DemonstrationError(f"demonstrations: {name} is not finite at transition {row}")
        if np.any(np.abs(self.actions) > 1.0 + 1e-9):
            row = int(np.argwhere(np.abs(self.actions) > 1.0 + 1e-9)[0][0])
            raise DemonstrationError(f"demonstrations: actions outside [-1, 1] at transition {row}")
        ids = self.episode_ids
        if n and (ids[0] < 0 or np.any(np.diff(ids) < 0)):
            raise DemonstrationError("demonstrations: episode_ids must be >= 0 and non-decreasing")
        done = self.terminated | self.truncated
        last = np.ones(n, dtype=bool)
        if n:
            last[:-1] = ids[1:] != ids[:-1]
        if np.any(done & ~last):
            row = int(np.flatnonzero(done & ~last)[0])
            raise DemonstrationError(
                f"demonstrations: transition {row} ends its episode (terminated/truncated) but "
                f"episode {int(ids[row])} goes on"
            )
        if np.any(last & ~done):
            row = int(np.flatnonzero(last & ~done)[0])
            raise DemonstrationError(
                f"demonstrations: episode {int(ids[row])} ends at transition {row} without "
                "terminated or truncated (only whole episodes are stored)"
            )
        for key in _META_KEYS:
            if key not in self.meta:
                raise DemonstrationError(f"demonstrations: meta lacks {key!r}")
        checks = {"state_names": self.states, "thruster_names": self.thrust_command_n,
                  "action_names": self.actions, "reference_names": self.references}
        for key, arr in checks.items():
            if len(self.meta[key]) != arr.shape[1]:
                raise DemonstrationError(
                    f"demonstrations: meta {key} has {len(self.meta[key])} names for {arr.shape[1]} columns"
                )

    @property
    def n_transitions(self) -> int:
        return int(self.rewards.shape[0])

    @property
    def n_episodes(self) -> int:
        return int(np.unique(self.episode_ids).size)

    def arrays(self) -> dict[str, NDArray[Any]]:
        return {name: getattr(self, name) for name in FIELDS}

    def episode(self, episode_id: int) -> dict[str, NDArray[Any]]:
        """The rows of one episode, by id."""
        rows = self.episode_ids == episode_id
        if not rows.any():
            raise KeyError(f"no episode {episode_id}; ids are {np.unique(self.episode_ids).tolist()}")
        return {name: arr[rows] for name, arr in self.arrays().items()}

    # -- files ---------------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Write to ``.npz`` or ``.h5``/``.hdf5`` (by suffix); returns the path."""
        path = Path(path)
        suffix = path.suffix.lower()
        path.parent.mkdir(parents=True, exist_ok=True)
        meta_json = json.dumps(dict(self.meta), sort_keys=True)
        if suffix == ".npz":
            arrays: dict[str, Any] = {"meta_json": np.array(meta_json), **self.arrays()}
            np.savez_compressed(path, **arrays)
        elif suffix in (".h5", ".hdf5"):
            try:
                import h5py
            except ImportError:
                raise DemonstrationError("writing HDF5 needs h5py (pip install 'uuvrl[data]')") from None
            with h5py.File(path, "w") as fh:
                fh.attrs["meta_json"] = meta_json
                for name, arr in self.arrays().items():
                    ds = fh.create_dataset(name, data=arr, compression="gzip")
                    ds.attrs["shape"], ds.attrs["description"] = FIELDS[name]
        else:
            raise DemonstrationError(f"demonstration file {path}: suffix must be .npz, .h5 or .hdf5")
        return path


def load_demonstrations(path: str | Path) -> Demonstrations:
    """Read a demonstration file written by :meth:`Demonstrations.save` (validated)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if not path.exists():
        raise FileNotFoundError(f"demonstration file {path} does not exist")
    if suffix == ".npz":
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
        meta_raw = arrays.pop("meta_json", None)
        meta_text = None if meta_raw is None else str(meta_raw)
    elif suffix in (".h5", ".hdf5"):
        import h5py

        with h5py.File(path, "r") as fh:
            arrays = {name: fh[name][()] for name in fh}
            meta_text = fh.attrs.get("meta_json")
    else:
        raise DemonstrationError(f"demonstration file {path}: suffix must be .npz, .h5 or .hdf5")
    if meta_text is None:
        raise DemonstrationError(f"{path}: no meta_json; not a uuvrl demonstration file")
    meta = json.loads(meta_text)
    if meta.get("format") != FORMAT or int(meta.get("format_version", -1)) > FORMAT_VERSION:
        raise DemonstrationError(
            f"{path}: format {meta.get('format')!r} version {meta.get('format_version')!r}; "
            f"this reader knows {FORMAT!r} up to version {FORMAT_VERSION}"
        )
    missing = [name for name in FIELDS if name not in arrays]
    if missing:
        raise DemonstrationError(f"{path}: missing fields {missing}")
    extra = sorted(set(arrays) - set(FIELDS))
    if extra:
        raise DemonstrationError(f"{path}: unexpected fields {extra}; allowed are {list(FIELDS)}")
    return Demonstrations(**arrays, meta=meta)


def from_episodes(records: Sequence[EpisodeRecord], meta: Mapping[str, Any] | None = None) -> Demonstrations:
    """Flatten whole episodes into one demonstration set (episode ids 0..len-1 in order)."""
    if not records:
        raise DemonstrationError("from_episodes needs at least one episode")
    first = records[0]
    parts: dict[str, list[NDArray[Any]]] = {name: [] for name in FIELDS}
    for i, rec in enumerate(records):
        for key in ("state_names", "reference_names", "thruster_names", "action_names"):
            if getattr(rec, key) != getattr(first, key):
                raise DemonstrationError(f"episode {i}: {key} differ from episode 0's")
        n = rec.n_steps
        if n == 0:
            raise DemonstrationError(f"episode {i} has no step")
        end = np.zeros(n, dtype=bool)
        parts["observations"].append(rec.observations[:-1])
        parts["next_observations"].append(rec.observations[1:])
        parts["actions"].append(rec.actions)
        parts["rewards"].append(rec.rewards)
        parts["terminated"].append(np.where(np.arange(n) == n - 1, rec.terminated, end))
        # an episode cut short by the recorder counts as truncated at its last step
        parts["truncated"].append(np.where(np.arange(n) == n - 1, not rec.terminated, end))
        parts["states"].append(rec.states[:-1])
        parts["next_states"].append(rec.states[1:])
        parts["thrust_command_n"].append(rec.thrust_command_n)
        parts["thrust_applied_n"].append(rec.thrust_applied_n)
        parts["references"].append(rec.references[:-1])
        parts["t"].append(rec.t[:-1])
        parts["episode_ids"].append(np.full(n, i, dtype=np.int64))
    info = {
        "state_names": list(first.state_names), "reference_names": list(first.reference_names),
        "thruster_names": list(first.thruster_names), "action_names": list(first.action_names),
        "dt": first.dt, "n_episodes": len(records), **(meta or {}),
    }
    return Demonstrations(**{k: np.concatenate(v) for k, v in parts.items()}, meta=info)


def _describe(controller: Controller) -> dict[str, Any]:
    cfg = getattr(controller, "config", None)
    out: dict[str, Any] = {"class": type(controller).__name__, "dt": getattr(controller, "dt", None)}
    if cfg is not None and dataclasses.is_dataclass(cfg) and not isinstance(cfg, type):
        out["config"] = dataclasses.asdict(cfg)
    return out


def record_demonstrations(
    controller: Controller,
    env: Any,
    n_episodes: int,
    seed: int | None = None,
    options: Mapping[str, Any] | None = None,
    meta: Mapping[str, Any] | None = None,
) -> Demonstrations:
    """Run ``controller`` for ``n_episodes`` whole episodes on ``env`` and collect them.

    ``env`` is a single Gymnasium env or a vector env (``num_envs`` attribute): a vector env runs
    its sub-envs as one batch and contributes the first episode of each per round. The first
    reset uses ``seed``; later resets continue the env's generators, so episodes differ where the
    scenario is random.
    """
    if isinstance(n_episodes, bool) or not isinstance(n_episodes, int) or n_episodes < 1:
        raise ValueError(f"n_episodes must be an integer >= 1, got {n_episodes!r}")
    records: list[EpisodeRecord] = []
    vector = hasattr(env, "num_envs")
    next_seed = seed
    while len(records) < n_episodes:
        if vector:
            records.extend(run_episodes(controller, env, seed=next_seed, options=options))
        else:
            records.append(run_episode(controller, env, seed=next_seed, options=options))
        next_seed = None
    spec = getattr(env, "spec", None)
    produced = {
        "env_id": getattr(spec, "id", None),
        "env_options": _jsonable(getattr(spec, "kwargs", {}) or {}),
        "controller": _jsonable(_describe(controller)),
        "seed": seed,
    }
    return from_episodes(records[:n_episodes], {**produced, **(meta or {})})


def _jsonable(value: Any) -> Any:
    """A JSON-safe copy (tuples -> lists, numpy scalars -> Python, other objects -> str)."""
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return str(value)

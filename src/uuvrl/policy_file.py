"""``policy.json``: the one definition of what a trained policy carries besides its weights.

This module owns the file: :class:`PolicyFile` lists every field, :meth:`PolicyFile.write`
writes it atomically and :func:`read_policy_file` reads and validates it (every error names the
file and the field). The training run writes it next to ``actor.safetensors`` and ``actor.onnx``;
evaluation, the ONNX / torch policies and deployment read it through :func:`read_policy_file`
only. Pure standard library plus :mod:`uuvrl.io` (no torch, no numpy arrays): safe to import on a
deployment computer.

The file (format ``uuvrl-policy-1``) is a JSON object::

    {"format": "uuvrl-policy-1", "algorithm": "il-td3", "task": "depth-attitude",
     "env_id": "uuvrl/DepthAttitude-v0", "env_options": {...}, "dt_s": 0.1,
     "observation": {"names": [...], "shape": [n], "dtype": "float32"},
     "action": {"names": ["F1", ...], "range": [-1.0, 1.0], "thrust_limit_n": [60.0, ...],
                "mapping": "thrust_n = action * thrust_limit_n"},
     "onnx": {"file": "actor.onnx", "input": "obs", "output": "thrust_n"},
     "observation_set": "errors", "vehicle": "odin", "actuated_thrusters": [1, 2, 3, 4],
     "episodes": 400, "env_steps": 235760, "seed": 0}

The keys after ``onnx`` are optional; other keys are kept as :attr:`PolicyFile.extra`.

A residual policy (``uuvrl.learning.residual``) adds ``"residual": {"base": "pid", "scale": 0.3,
"pid_reading": "normalized", "mapping": RESIDUAL_MAPPING}``: its ONNX graph is then a correction,
not a controller, and the action is ``clip(base_action + scale * thrust_n / thrust_limit_n, -1, 1)``
with the base the file names: the paper's PID of the task (``pid``) or a named controller
(``lqr``, ``pid-tuned``, ...; :class:`uuvrl.controllers.residual.ResidualController`). Files
without the key are plain policies, as before. A gated residual (``algo.residual_gate``) adds
``"gate": [...]`` (one scale >= 0 per observation entry) and the mapping RESIDUAL_GATED_MAPPING:
the correction is multiplied by ``g`` (:func:`uuvrl.controllers.residual.residual_gate`).
A residual whose actor also reads its base's action (``algo.residual_observe_base``) adds
``"observe_base": true``: the graph's input is then the task's observation followed by the base's
action of the step, one entry per thruster, named ``BASE_INPUT_PREFIX + thruster`` at the end of
``observation.names`` (:attr:`PolicyFile.env_observation_names` are the entries before them, what
the env or the vehicle provides).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import InitVar, dataclass, field
from pathlib import Path
from typing import Any

from uuvrl.io import FileFormatError, read_json, write_json

POLICY_FILE = "policy.json"
"""The file's name inside a run (or deployment) folder."""
POLICY_FORMAT = "uuvrl-policy-1"
"""The ``format`` value this module writes and reads."""
ACTION_RANGE = (-1.0, 1.0)
ACTION_MAPPING = "thrust_n = action * thrust_limit_n"
OBSERVATION_DTYPE = "float32"
RESIDUAL_BASES = ("pid", "pid-tuned", "lqr", "mpc")
"""Controllers a residual policy can correct (``residual.base``: one of these names, with options
as ``NAME:KEY=VALUE,...``; :mod:`uuvrl.controllers.registry`)."""
RESIDUAL_MAPPING = "action = clip(base_action + scale * thrust_n / thrust_limit_n, -1, 1)"
BASE_INPUT_PREFIX = "base_action:"
"""Prefix of the observation names of a residual's base action (``base_action:F1``, ...)."""
RESIDUAL_GATED_MAPPING = ("action = clip(base_action + scale * g * thrust_n / thrust_limit_n, -1, 1), "
                          "g = min(1, norm(obs_i / gate_i over gate_i > 0))")



def gate_problem(gate: Any, obs_dim: int | None = None) -> str | None:
    """Why ``gate`` is not a residual gate (``residual.gate``, ``algo.residual_gate``): it must be
    a list of finite numbers >= 0, at least one > 0, and (with ``obs_dim``) one per observation
    entry. None when it is one."""
    if not (isinstance(gate, (list, tuple)) and gate
            and all(_is_number(v) and math.isfinite(v) and v >= 0 for v in gate)
            and any(v > 0 for v in gate)):
        return ("must be a list of finite numbers >= 0 with at least one > 0 (one per observation "
                f"entry; 0: the entry does not count), got {gate!r}")
    if obs_dim is not None and len(gate) != obs_dim:
        return f"has {len(gate)} entries; the observation has {obs_dim}"
    return None


_OPTIONAL_KEYS = ("observation_set", "vehicle", "actuated_thrusters", "episodes", "env_steps", "seed",
                  "residual")
_KNOWN_KEYS = ("format", "algorithm", "task", "env_id", "env_options", "dt_s", "observation", "action",
               "onnx", *_OPTIONAL_KEYS)


class PolicyFileError(FileFormatError):
    """A ``policy.json`` is malformed; the message names the file and the field."""


@dataclass(frozen=True)
class PolicyFile:
    """The contents of one ``policy.json`` (validated on construction)."""

    observation_names: tuple[str, ...]
    """Names of the observation entries, in the order the actor reads them (``observation.names``);
    the observation is float32 of shape (obs_dim,) = (len(names),)."""
    thruster_names: tuple[str, ...]
    """Thrusters the actions drive, one per action entry (``action.names``, e.g. F5..F8)."""
    thrust_limit_n: tuple[float, ...]
    """Thrust limit of each of those thrusters, N (finite, > 0): ``thrust_n = action * limit``
    with actions in [-1, 1] (``action.thrust_limit_n``)."""
    dt_s: float
    """Control period the policy was trained at, s (finite, > 0)."""
    task: str
    """The env's task name (``depth-attitude``, ``depth-tracking``)."""
    env_id: str
    """Gymnasium id of the training env (``uuvrl/DepthAttitude-v0``)."""
    env_options: Mapping[str, Any]
    """Keyword options the training env was made with (JSON values)."""
    algorithm: str
    """Learner that produced the policy (``il-td3``, ``td3``, ``ddpg``, ``bc``, ...)."""
    observation_set: str | None = None
    """The task's observation set the names come from (``errors``, ``tracking``, ``paper``...).
    Read from the ``observation_set`` key, else from ``env_options["observation"]``; None: the
    task's default set. See :meth:`resolved_observation_set`."""
    vehicle: str | None = None
    """Vehicle registry name of the training env (``odin``, ``bluerov2-heavy``)."""
    actuated_thrusters: tuple[int, ...] | None = None
    """1-based vehicle thruster numbers of the action entries (same count as
    :attr:`thruster_names`); None: find them by name."""
    episodes: int | None = None
    """Training episodes behind the policy."""
    env_steps: int | None = None
    """Training env steps behind the policy."""
    seed: int | None = None
    """Training seed."""
    residual: Mapping[str, Any] | None = None
    """A residual policy's base controller (``residual`` key): ``base`` (``"pid"``, the paper's
    PID of :attr:`task` at :attr:`dt_s` on :attr:`vehicle`), ``scale`` (> 0: the residual's bound
    in action units), ``pid_reading`` (the PID's reading, optional) and ``mapping`` (the formula,
    for the reader). None: a plain policy whose graph is the whole controller."""
    onnx_file: str = "actor.onnx"
    """The ONNX graph's file name, beside ``policy.json``."""
    onnx_input: str = "obs"
    """The graph's input: observations (B, obs_dim) float32."""
    onnx_output: str = "thrust_n"
    """The graph's output: thrust (B, n_thr) in N (= tanh(MLP(obs)) * thrust_limit_n)."""
    format: str = POLICY_FORMAT
    """File format and version (``uuvrl-policy-1``)."""
    extra: Mapping[str, Any] = field(default_factory=dict)
    """Any further top-level keys, written after the others and kept on a round trip."""
    source: InitVar[str] = "PolicyFile"
    """Where the values come from, for error messages (the file's path when read)."""

    def __post_init__(self, source: str) -> None:
        for key in ("observation_names", "thruster_names", "thrust_limit_n", "actuated_thrusters"):
            value = getattr(self, key)
            if isinstance(value, list):
                object.__setattr__(self, key, tuple(value))
        self._check(source)
        object.__setattr__(self, "dt_s", float(self.dt_s))
        object.__setattr__(self, "thrust_limit_n", tuple(float(v) for v in self.thrust_limit_n))

    # -- derived -----------------------------------------------------------------------------
    @property
    def obs_dim(self) -> int:
        return len(self.observation_names)

    @property
    def act_dim(self) -> int:
        return len(self.thruster_names)

    @property
    def observes_base(self) -> bool:
        """A residual policy whose graph reads its base's action after the observation
        (``residual.observe_base``)."""
        return self.residual is not None and self.residual.get("observe_base") is True

    @property
    def env_observation_names(self) -> tuple[str, ...]:
        """The observation entries the env (or the vehicle's telemetry) provides: every name but
        the base-action inputs of a residual that observes its base."""
        return self.observation_names[:-self.act_dim] if self.observes_base else self.observation_names

    def resolved_observation_set(self, default: str) -> str:
        """The observation set to build the env or the deployment's observation with: the file's
        (:attr:`observation_set`) or, if it names none, ``default`` (the task's default set)."""
        return self.observation_set if self.observation_set is not None else default

    def thruster_indices(self, vehicle_thrusters: Sequence[str]) -> list[int]:
        """0-based indices into ``vehicle_thrusters`` of the action entries: from
        :attr:`actuated_thrusters` where given (checked against the names), else by name."""
        names = list(vehicle_thrusters)
        if self.actuated_thrusters is not None:
            idx = [n - 1 for n in self.actuated_thrusters]
            bad = [n for n in self.actuated_thrusters if n > len(names)]
            if bad:
                raise ValueError(f"policy actuated_thrusters {bad} exceed the vehicle's {len(names)} "
                                 f"thrusters ({names})")
            given = [names[i] for i in idx]
            if given != list(self.thruster_names):
                raise ValueError(f"policy actuated_thrusters {list(self.actuated_thrusters)} are the "
                                 f"vehicle's {given}, but its action names are {list(self.thruster_names)}")
            return idx
        missing = [n for n in self.thruster_names if n not in names]
        if missing:
            raise ValueError(f"policy thrusters {missing} are not thrusters of the vehicle ({names})")
        return [names.index(n) for n in self.thruster_names]

    # -- dict and file -----------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The JSON object, keys in the order of format 1; fields that are None are left out."""
        out: dict[str, Any] = {
            "format": self.format,
            "algorithm": self.algorithm,
            "task": self.task,
            "env_id": self.env_id,
            "env_options": dict(self.env_options),
            "dt_s": float(self.dt_s),
            "observation": {"names": list(self.observation_names), "shape": [self.obs_dim],
                            "dtype": OBSERVATION_DTYPE},
            "action": {"names": list(self.thruster_names), "range": list(ACTION_RANGE),
                       "thrust_limit_n": [float(v) for v in self.thrust_limit_n],
                       "mapping": ACTION_MAPPING},
            "onnx": {"file": self.onnx_file, "input": self.onnx_input, "output": self.onnx_output},
        }
        for key in _OPTIONAL_KEYS:
            value = getattr(self, key)
            if isinstance(value, Mapping):
                out[key] = dict(value)
            elif value is not None:
                out[key] = list(value) if isinstance(value, tuple) else value
        out.update(self.extra)
        return out

    @classmethod
    def from_dict(cls, data: Any, source: str | Path = "policy.json") -> PolicyFile:
        """Validate a parsed ``policy.json``; errors are :class:`PolicyFileError` naming ``source``
        and the field."""
        where = str(source)

        def fail(key: str, why: str) -> PolicyFileError:
            return PolicyFileError(f"{where}: field {key!r} {why}")

        if not isinstance(data, Mapping):
            raise PolicyFileError(f"{where}: expected a JSON object, got {type(data).__name__}")

        def need(mapping: Mapping[str, Any], key: str, prefix: str = "") -> Any:
            if key not in mapping:
                raise fail(prefix + key, "is missing")
            return mapping[key]

        def section(key: str) -> Mapping[str, Any]:
            value = need(data, key)
            if not isinstance(value, Mapping):
                raise fail(key, f"must be an object, got {type(value).__name__}")
            return value

        fmt = need(data, "format")
        if fmt != POLICY_FORMAT:
            raise fail("format", f"is {fmt!r}; this reader knows {POLICY_FORMAT!r}")
        obs, act = section("observation"), section("action")
        onnx = data.get("onnx", {})
        if not isinstance(onnx, Mapping):
            raise fail("onnx", f"must be an object, got {type(onnx).__name__}")
        env_options = need(data, "env_options")
        if not isinstance(env_options, Mapping):
            raise fail("env_options", f"must be an object, got {type(env_options).__name__}")
        obs_set = data.get("observation_set")
        from_env = env_options.get("observation")
        if obs_set is None:
            obs_set = from_env
        elif from_env is not None and from_env != obs_set:
            raise fail("observation_set", f"is {obs_set!r} but env_options.observation is {from_env!r}")
        kwargs: dict[str, Any] = {
            "observation_names": need(obs, "names", "observation."),
            "thruster_names": need(act, "names", "action."),
            "thrust_limit_n": need(act, "thrust_limit_n", "action."),
            "dt_s": need(data, "dt_s"),
            "task": need(data, "task"),
            "env_id": need(data, "env_id"),
            "env_options": dict(env_options),
            "algorithm": need(data, "algorithm"),
            "observation_set": obs_set,
            "vehicle": data.get("vehicle"),
            "actuated_thrusters": data.get("actuated_thrusters"),
            "episodes": data.get("episodes"),
            "env_steps": data.get("env_steps"),
            "seed": data.get("seed"),
            "residual": data.get("residual"),
            "onnx_file": onnx.get("file", "actor.onnx"),
            "onnx_input": onnx.get("input", "obs"),
            "onnx_output": onnx.get("output", "thrust_n"),
            "format": fmt,
            "extra": {k: v for k, v in data.items() if k not in _KNOWN_KEYS},
        }
        pf = cls(**kwargs, source=where)
        shape = obs.get("shape")
        if shape is not None and shape != [pf.obs_dim]:
            raise fail("observation.shape", f"is {shape!r} for {pf.obs_dim} observation names")
        return pf

    def write(self, path: str | Path) -> Path:
        """Write the file atomically; a folder means ``policy.json`` inside it. Returns the path."""
        p = Path(path)
        if p.is_dir():
            p = p / POLICY_FILE
        write_json(p, self.to_dict())
        return p

    @classmethod
    def read(cls, path: str | Path) -> PolicyFile:
        """:func:`read_policy_file`."""
        return read_policy_file(path)

    # -- validation --------------------------------------------------------------------------
    def _check(self, where: str) -> None:
        def fail(key: str, why: str) -> PolicyFileError:
            return PolicyFileError(f"{where}: field {key!r} {why}")

        for key, label in (("observation_names", "observation.names"), ("thruster_names", "action.names")):
            value = getattr(self, key)
            if not isinstance(value, tuple) or not value:
                raise fail(label, f"must be a non-empty list of strings, got {value!r}")
            bad = [v for v in value if not isinstance(v, str) or not v]
            if bad:
                raise fail(label, f"must hold non-empty strings, got {bad!r}")
            if len(set(value)) != len(value):
                raise fail(label, f"has repeated names {value!r}")
        limits = self.thrust_limit_n
        if not isinstance(limits, tuple) or not all(_is_number(v) for v in limits):
            raise fail("action.thrust_limit_n", f"must be a list of numbers (N), got {limits!r}")
        if not all(math.isfinite(v) and v > 0 for v in limits):
            raise fail("action.thrust_limit_n", f"must be finite and > 0 (N), got {list(limits)}")
        if len(limits) != len(self.thruster_names):
            raise fail("action.thrust_limit_n", f"has {len(limits)} entries for "
                       f"{len(self.thruster_names)} thrusters {list(self.thruster_names)}")
        if not _is_number(self.dt_s) or not (math.isfinite(self.dt_s) and self.dt_s > 0):
            raise fail("dt_s", f"must be a finite number > 0 (s), got {self.dt_s!r}")
        for key in ("task", "env_id", "algorithm", "format", "onnx_file", "onnx_input", "onnx_output"):
            value = getattr(self, key)
            if not isinstance(value, str) or not value:
                label = f"onnx.{key[5:]}" if key.startswith("onnx_") else key
                raise fail(label, f"must be a non-empty string, got {value!r}")
        if not isinstance(self.env_options, Mapping):
            raise fail("env_options", f"must be an object, got {type(self.env_options).__name__}")
        for key in ("observation_set", "vehicle"):
            value = getattr(self, key)
            if value is not None and (not isinstance(value, str) or not value):
                raise fail(key, f"must be a non-empty string, got {value!r}")
        for key in ("episodes", "env_steps", "seed"):
            value = getattr(self, key)
            if value is not None and not (_is_int(value) and value >= 0):
                raise fail(key, f"must be an integer >= 0, got {value!r}")
        act = self.actuated_thrusters
        if act is not None:
            if not isinstance(act, tuple) or not all(_is_int(v) and v >= 1 for v in act):
                raise fail("actuated_thrusters", f"must be a list of 1-based thruster numbers, got {act!r}")
            if len(act) != len(self.thruster_names) or len(set(act)) != len(act):
                raise fail("actuated_thrusters", f"{list(act)} must name each of the "
                           f"{len(self.thruster_names)} thrusters {list(self.thruster_names)} once")
        if self.residual is not None:
            self._check_residual(fail)
        if not isinstance(self.extra, Mapping):
            raise fail("extra", f"must be a mapping, got {type(self.extra).__name__}")
        clash = sorted(set(self.extra) & set(_KNOWN_KEYS))
        if clash:
            raise fail(clash[0], "is a field of its own, not an extra key")

    def _check_residual(self, fail: Any) -> None:
        res = self.residual
        if not isinstance(res, Mapping):
            raise fail("residual", f"must be an object, got {type(res).__name__}")
        base = res.get("base")
        if not isinstance(base, str) or base.partition(":")[0] not in RESIDUAL_BASES:
            raise fail("residual.base", f"must be one of {list(RESIDUAL_BASES)} (with options as "
                       f"NAME:KEY=VALUE,...), got {base!r}")
        scale: Any = res.get("scale")
        if not _is_number(scale) or not (math.isfinite(scale) and scale > 0):
            raise fail("residual.scale", f"must be a finite number > 0, got {scale!r}")
        observe = res.get("observe_base", False)
        if not isinstance(observe, bool):
            raise fail("residual.observe_base", f"must be true or false, got {observe!r}")
        if observe:
            want = [BASE_INPUT_PREFIX + t for t in self.thruster_names]
            if list(self.observation_names[-len(want):]) != want or len(self.observation_names) <= len(want):
                raise fail("residual.observe_base", f"is true, so observation.names must end with {want} "
                           f"after the env's entries, got {list(self.observation_names)}")
        env_names = list(self.env_observation_names)
        gate = res.get("gate")
        problem = None if gate is None else gate_problem(gate, len(env_names))
        if problem is not None:
            raise fail("residual.gate", f"{problem} ({env_names})")
        reading = res.get("pid_reading")
        if reading is not None and (not isinstance(reading, str) or not reading):
            raise fail("residual.pid_reading", f"must be a non-empty string, got {reading!r}")
        if self.vehicle is None:
            raise fail("vehicle", "is needed by a residual policy (its base is built for the vehicle)")

    @property
    def residual_scale(self) -> float | None:
        """``residual.scale`` of a residual policy; None for a plain one."""
        return None if self.residual is None else float(self.residual["scale"])


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def policy_path(path: str | Path) -> Path:
    """The ``policy.json`` a path means: the file itself, or the one inside a folder."""
    p = Path(path)
    return p / POLICY_FILE if p.is_dir() else p


def read_policy_file(path: str | Path) -> PolicyFile:
    """Read and validate a ``policy.json`` (a folder means the file inside it).

    Raises FileNotFoundError if there is none, and :class:`PolicyFileError` (a ValueError) naming
    the file and the field for malformed JSON, a missing key, a wrong type, a non-finite or
    non-positive thrust limit or dt, or a thrust-limit count that differs from the thruster count.
    """
    p = policy_path(path)
    if not p.is_file():
        raise FileNotFoundError(f"no policy.json at {p}")
    return PolicyFile.from_dict(read_json(p, PolicyFileError), p)


def write_policy_file(policy: PolicyFile, path: str | Path) -> Path:
    """Write ``policy`` atomically (a folder means ``policy.json`` inside it); returns the path."""
    return policy.write(path)


__all__ = [
    "POLICY_FILE",
    "POLICY_FORMAT",
    "PolicyFile",
    "PolicyFileError",
    "policy_path",
    "read_policy_file",
    "write_policy_file",
]

"""Classical controllers by name: ``pid``, ``lqr``, ``mpc`` (with options), one registry.

A spec is ``NAME`` or ``NAME:KEY=VALUE,KEY=VALUE`` (values read as YAML scalars or lists), e.g.
``lqr``, ``mpc:fault_aware=true``, ``mpc:horizon=10,solver=ipopt``, ``pid:reading=newton``.
Each name maps to a factory ``build(vehicle, dt, task, action_thrusters, faults, **options)``;
the options are the fields of the controller's config dataclass, and a bad name or option gets
an error listing the choices. :func:`controller_for_env` builds one for a uuvrl env (its vehicle,
control period, task, action thrusters and fault model).
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from uuvrl.controllers.base import Controller
from uuvrl.controllers.mixing import env_parts
from uuvrl.thrusters import FaultModel
from uuvrl.vehicles.base import Vehicle

Factory = Callable[..., Controller]


@dataclass(frozen=True)
class ControllerEntry:
    """One registered controller."""

    name: str
    label: str
    """Legend label (``"LQR"``)."""
    description: str
    options: tuple[str, ...]
    """Accepted option names."""
    build: Factory
    """``build(vehicle, dt, task, action_thrusters, faults, **options) -> Controller``."""
    tasks: tuple[str, ...] = ("depth-attitude", "depth-tracking")


def _fields(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


def _config(cls: type, name: str, options: Mapping[str, Any]) -> Any:
    kw = {k: tuple(v) if isinstance(v, list) else v for k, v in options.items()}
    try:
        return cls(**kw)
    except TypeError as err:
        raise ValueError(f"controller {name!r}: {err}") from None


def _build_pid(vehicle: Vehicle, dt: float, task: str | None, action_thrusters: Sequence[int] | None,
               faults: FaultModel | None, **options: Any) -> Controller:
    from uuvrl.controllers.pid import PIDController, PIDGains

    if task is None:
        raise ValueError("controller 'pid' needs the task (depth-attitude or depth-tracking)")
    opts = dict(options)
    reading = opts.pop("reading", None)
    for loop in ("depth", "roll", "pitch"):
        if loop in opts and not isinstance(opts[loop], PIDGains):
            opts[loop] = PIDGains(*opts[loop])
    return PIDController.paper(task, vehicle, dt, reading, action_thrusters, **opts)


TUNED_FILE = "pid_tuned.json"
"""The tuned PID gains per vehicle and task (``uuvrl/data/pid_tuned.json``, written by
``uuvrl tune-pid``): ``{"vehicles": {NAME: {"command": ..., "tasks": {TASK: gains}}}}``."""


def tuned_file_vehicles(data: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """The per-vehicle entries of a gains file. A file without ``vehicles`` is the first layout,
    ``{"command": ..., "tasks": {...}}``, which held ODIN's gains only: it reads as ODIN's entry."""
    if "vehicles" in data:
        return {str(k): dict(v) for k, v in data["vehicles"].items()}
    if "tasks" in data:
        return {"odin": {"command": data.get("command", ""), "tasks": dict(data["tasks"])}}
    return {}


def _read_tuned(path: str | Path | None) -> dict[str, dict[str, Any]]:
    import json
    from importlib import resources

    ref: Any = Path(path) if path is not None else resources.files("uuvrl") / "data" / TUNED_FILE
    try:
        return tuned_file_vehicles(json.loads(ref.read_text()))
    except FileNotFoundError:
        raise ValueError(f"controller 'pid-tuned': no gains file {ref}; run uuvrl tune-pid") from None


def tuned_vehicles(path: str | Path | None = None) -> tuple[str, ...]:
    """Vehicles the gains file (default: the committed one) has tuned gains for."""
    return tuple(_read_tuned(path))


def tuned_gains(task: str, vehicle: str = "odin", path: str | Path | None = None) -> dict[str, Any]:
    """The tuned gains of ``task`` on ``vehicle`` (depth, roll, pitch as [kp, ki, kd], reading,
    objectives, settings) from the gains file (default: the committed one); raises naming the
    vehicles, or the vehicle's tasks, that the file has."""
    vehicles = _read_tuned(path)
    if vehicle not in vehicles:
        raise ValueError(f"controller 'pid-tuned' has gains tuned on {list(vehicles)} only, not on "
                         f"vehicle {vehicle!r}; use 'pid', 'lqr' or 'mpc' there (or tune it: "
                         "uuvrl tune-pid --vehicle)")
    tasks = vehicles[vehicle].get("tasks", {})
    if task not in tasks:
        raise ValueError(f"controller 'pid-tuned' has no gains for task {task!r} on vehicle "
                         f"{vehicle!r}; tuned tasks there: {sorted(tasks)}")
    return dict(tasks[task])


def _build_pid_tuned(vehicle: Vehicle, dt: float, task: str | None,
                     action_thrusters: Sequence[int] | None, faults: FaultModel | None,
                     **options: Any) -> Controller:
    if task is None:
        raise ValueError("controller 'pid-tuned' needs the task (depth-attitude or depth-tracking)")
    gains = tuned_gains(task, vehicle.name)
    base = {"depth": gains["depth"], "roll": gains["roll"], "pitch": gains["pitch"],
            "reading": gains.get("reading", "newton")}
    return _build_pid(vehicle, dt, task, action_thrusters, faults, **{**base, **options})


def _build_lqr(vehicle: Vehicle, dt: float, task: str | None, action_thrusters: Sequence[int] | None,
               faults: FaultModel | None, **options: Any) -> Controller:
    from uuvrl.controllers.lqr import LQRConfig, LQRController

    return LQRController(vehicle, dt, _config(LQRConfig, "lqr", options), action_thrusters, faults)


def _build_mpc(vehicle: Vehicle, dt: float, task: str | None, action_thrusters: Sequence[int] | None,
               faults: FaultModel | None, **options: Any) -> Controller:
    try:
        from uuvrl.controllers.mpc import MPCConfig, MPCController
    except ImportError as err:  # pragma: no cover - casadi missing
        raise ImportError(f"controller 'mpc' needs casadi: pip install 'uuvrl[baselines]' ({err})") from None
    return MPCController(vehicle, dt, _config(MPCConfig, "mpc", options), action_thrusters, faults)


def _entries() -> dict[str, ControllerEntry]:
    from uuvrl.controllers.lqr import LQRConfig
    from uuvrl.controllers.pid import PIDConfig

    mpc_options = ("horizon", "x_scale", "effort", "smoothness", "terminal_weight", "solver",
                   "max_iter", "levenberg", "disturbance_gain", "fault_aware")
    return {
        "pid": ControllerEntry("pid", "PID", "the paper's PID (eq. 11) with its task gains",
                               _fields(PIDConfig), _build_pid),
        "pid-tuned": ControllerEntry("pid-tuned", "PID (tuned)", "the paper's PID structure with "
                                     "gains tuned by Optuna per vehicle (uuvrl/data/pid_tuned.json)",
                                     _fields(PIDConfig), _build_pid_tuned),
        "lqr": ControllerEntry("lqr", "LQR", "discrete LQR with integral action, model linearised "
                               "at the target", _fields(LQRConfig), _build_lqr),
        "mpc": ControllerEntry("mpc", "MPC", "nonlinear MPC on the vehicle's model (ODIN's eq. 25, "
                               "the BlueROV2's 6-DOF; CasADi), thrust bounds", mpc_options, _build_mpc),
    }


REGISTRY: dict[str, ControllerEntry] = _entries()


def controller_names() -> list[str]:
    """Names that ``--controller`` accepts besides a run folder or an .onnx file."""
    return list(REGISTRY)


def is_controller_spec(spec: str) -> bool:
    """Whether ``spec`` names a registered controller (``NAME`` or ``NAME:options``)."""
    return spec.partition(":")[0] in REGISTRY


def parse_spec(spec: str) -> tuple[ControllerEntry, dict[str, Any]]:
    """``NAME[:KEY=VALUE,...]`` -> (entry, options); errors list the names and the options."""
    name, _, rest = spec.partition(":")
    entry = REGISTRY.get(name)
    if entry is None:
        raise ValueError(f"unknown controller {name!r}; choose one of {controller_names()}, "
                         "a run folder or an .onnx file")
    options: dict[str, Any] = {}
    for item in (s for s in re.split(r",(?![^\[]*\])", rest) if s.strip()):
        key, eq, value = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise ValueError(f"controller spec {spec!r}: option {item!r} must be KEY=VALUE")
        if key not in entry.options:
            raise ValueError(f"controller {name!r} has no option {key!r}; options are {list(entry.options)}")
        try:
            options[key] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise ValueError(f"controller spec {spec!r}: cannot read the value of {key!r}") from None
        items = options[key] if isinstance(options[key], list) else [options[key]]
        if any(isinstance(v, float) and not math.isfinite(v) for v in items):
            raise ValueError(f"controller spec {spec!r}: option {key!r} = {value.strip()!r} is not "
                             "a finite number")
    return entry, options


def spec_label(spec: str) -> str:
    """Legend label of a spec: the entry's label, with ``(fault-aware)`` when so set."""
    entry, options = parse_spec(spec)
    return entry.label + (" (fault-aware)" if options.get("fault_aware") else "")


def build_controller(spec: str, vehicle: Vehicle, dt: float, task: str | None = None,
                     action_thrusters: Sequence[int] | None = None, faults: FaultModel | None = None,
                     **extra: Any) -> Controller:
    """The controller a spec names, for ``vehicle`` at period ``dt`` (s); ``extra`` options are
    defaults that the spec's own options override."""
    entry, options = parse_spec(spec)
    bad = sorted(set(extra) - set(entry.options))
    if bad:
        raise ValueError(f"controller {entry.name!r} has no option(s) {bad}; "
                         f"options are {list(entry.options)}")
    return entry.build(vehicle, float(dt), task, action_thrusters, faults, **{**extra, **options})


def controller_for_env(spec: str, env: Any, task: str | None = None, **extra: Any) -> Controller:
    """The controller a spec names, matching a uuvrl env (single or vector)."""
    parts = env_parts(env)
    return build_controller(spec, parts["vehicle"], parts["dt"], task or parts["task"],
                            parts["action_thrusters"], parts["faults"], **extra)


__all__ = ["REGISTRY", "ControllerEntry", "build_controller", "controller_for_env", "controller_names",
           "is_controller_spec", "parse_spec", "spec_label"]

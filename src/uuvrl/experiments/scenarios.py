"""Evaluation scenarios: the paper's six by name, or a YAML file, validated, mapped to env options.

A scenario fixes the task, vehicle, start, target (task 1) or reference (task 2), current,
faults with onset times, duration, control period, sensor noise and the window over which
errors are averaged. Named scenarios (PAPER_NOTES):

| name | task | start | disturbance |
|---|---|---|---|
| ``task1-normal`` | depth-attitude | s1 = [0.2, 1.0, -1.0, 0, 0, 0], target [5, 0, 0] | none |
| ``task1-current`` | depth-attitude | same | eq. 28 (``paper-task1``) |
| ``task1-fault`` | depth-attitude | same | thruster 4 at 50 % from t = 0 |
| ``task2-normal`` | depth-tracking | z = 2.0, w = 0 | none |
| ``task2-current`` | depth-tracking | same | ``paper-task2`` (30 cos(pi t / 50) on Z) |
| ``task2-fault`` | depth-tracking | same | thruster 4 dead from t = 0 |

A scenario file may also name its ``group`` (``nominal``, ``currents``, ``faults``, ``mismatch``,
``sensing``: how the benchmark reads results, :mod:`uuvrl.experiments.benchmark`), a
``model_scale`` (the plant's mass, added mass, damping and buoyancy as multipliers of the
vehicle's parameters, while the controller keeps the nominal model), ``sensor_bias``,
``thruster_lag_s`` and ``control_delay_steps`` (the env options of the same names).

Task 1 runs 60 s at 0.1 s; its errors are averaged over [10, 60] s (the paper quotes "from 10
to 60 s" for IL-TD3 under current). Task 2 runs 600 steps of 0.5 s (300 s); errors over the
whole run.

A scenario file is checked field by field before anything runs: ``name`` a plain file name
(letters, digits, ``._+-``; it names output folders), every number finite, ``duration_s`` in
[1e-4, 1e5] s, ``dt`` in [1e-4, 10] s, at most 10^6 steps, start and target depths within
+/-1000 m, angles within +/-pi rad, rates within +/-10 (m/s, rad/s), sensor noise in [0, 100].
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uuvrl.io import load_yaml
from uuvrl.ocean import CURRENT_NAMES, make_current
from uuvrl.tasks.ids import TASK_SPECS, task_spec
from uuvrl.thrusters import ThrusterFault
from uuvrl.vehicles.perturb import MODEL_SCALE_KEYS, SCALE_RANGE

TASK_ENV_IDS: dict[tuple[str, str], str] = {
    (t.name, vehicle): eid for t in TASK_SPECS for vehicle, eid in t.env_ids.items()
}
"""(task name, vehicle) -> Gymnasium id, from the one task table (:mod:`uuvrl.tasks.ids`)."""


"""Keys of a scenario's ``model_scale`` (multipliers of the plant's parameters, default 1)."""
GROUP_PATTERN = re.compile(r"^[a-z][a-z0-9-]*$")
"""What a scenario's ``group`` may be: lower-case letters, digits and hyphens."""


class ScenarioError(ValueError):
    """A scenario (name or file) is invalid; the message names the field and what is allowed."""


MAX_DURATION_S = 1e5
"""Longest scenario, s."""
MAX_STEPS = 10**6
"""Most control steps of a scenario (``duration_s / dt``)."""
MAX_DT_S = 10.0
"""Longest control period, s."""
MIN_DT_S = 1e-4
"""Shortest control period (and duration), s."""
STATE_BOUNDS = (1000.0, math.pi, math.pi, 10.0, 10.0, 10.0)
"""Largest magnitude of each task-state entry ``[z, phi, theta, w, p, q]`` at the start (m, rad,
rad, m/s, rad/s, rad/s); the target ``[z, phi, theta]`` takes the first three."""
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]{0,99}")
"""A name that is safe as one folder or file name (no ``/``, no leading dot, at most 100)."""


def safe_name(value: Any, what: str) -> str:
    """``value`` if it is a plain name (:data:`NAME_PATTERN`, no ``..``), else ValueError naming
    ``what``: names from files become folder names, so none may climb out of ``--out``."""
    text = str(value) if isinstance(value, int) and not isinstance(value, bool) else value
    text = text if isinstance(text, str) else None
    if text is None or not NAME_PATTERN.fullmatch(text) or ".." in text:
        raise ValueError(f"{what} {value!r} must be a plain name: 1-100 letters, digits or ._+- "
                         "(no '/', no '..', not starting with '.')")
    return text


@dataclass(frozen=True)
class Scenario:
    """One evaluation setting (see the module docstring)."""

    name: str
    task: str = "depth-attitude"
    """``depth-attitude`` (task 1) or ``depth-tracking`` (task 2)."""
    vehicle: str = "odin"
    """``odin`` or ``bluerov2-heavy`` (task 1 only)."""
    initial_state: tuple[float, ...] | None = None
    """Task state ``[z, phi, theta, w, p, q]`` at t = 0 (None: the paper's start)."""
    target: tuple[float, float, float] | None = None
    """Task 1 target ``[z, phi, theta]`` (None: the paper's [5, 0, 0])."""
    reference: Mapping[str, Any] = field(default_factory=dict)
    """Task 2 reference settings: ``ref_amplitude_m``, ``ref_mean_m``, ``ref_time_scale_s``,
    ``ref_clip_m`` (defaults: eq. 29)."""
    current: str = "none"
    """Current profile name (``uuvrl.ocean.make_current``)."""
    current_params: Mapping[str, Any] = field(default_factory=dict)
    """Parameters of the current profile."""
    faults: tuple[str, ...] = ()
    """Thruster faults as ``THRUSTER:EFFICIENCY[@ONSET_S]``, ``THRUSTER:dead[@ONSET_S]``, ..."""
    duration_s: float | None = None
    """Length of the run, s (None: the task's 600 steps)."""
    dt: float | None = None
    """Control period, s (None: 0.1 task 1, 0.5 task 2)."""
    obs_noise_std: float | tuple[float, ...] = 0.0
    """Std of Gaussian sensor noise on the observation."""
    window_s: tuple[float, float] | None = None
    """[start, end] of the error-averaging window, s (None: task 1 [10, end], task 2 whole)."""
    group: str = "nominal"
    """What the scenario varies, for results read per group (``nominal``, ``currents``, ...)."""
    model_scale: Mapping[str, float] = field(default_factory=dict)
    """Plant parameter multipliers by key of :data:`MODEL_SCALE_KEYS` (missing keys: 1)."""
    sensor_bias: float | tuple[float, ...] = 0.0
    """Constant sensor offset on ``[z, phi, theta, w, p, q]`` (scalar or 6; m, rad, m/s, rad/s)."""
    thruster_lag_s: float = 0.0
    """First-order lag from commanded to produced thrust, s."""
    control_delay_steps: int = 0
    """Control periods from an action to its application."""

    @property
    def env_id(self) -> str:
        return TASK_ENV_IDS[(self.task, self.vehicle)]

    @property
    def control_period_s(self) -> float:
        if self.dt is not None:
            return self.dt
        return task_spec(self.task).dt_s

    @property
    def n_steps(self) -> int:
        if self.duration_s is None:
            return 600
        return max(1, round(self.duration_s / self.control_period_s))

    @property
    def window(self) -> tuple[float, float]:
        end = self.n_steps * self.control_period_s
        if self.window_s is not None:
            return (float(self.window_s[0]), float(self.window_s[1]))
        return (task_spec(self.task).window_start_s, end)

    def env_kwargs(self) -> dict[str, Any]:
        """Keyword options for ``gymnasium.make(self.env_id, **kwargs)``."""
        kw: dict[str, Any] = {
            "scenario": "paper",
            "early_termination": False,
            "max_steps": self.n_steps,
            "current": None if self.current == "none" else self.current,
            "faults": list(self.faults),
            "obs_noise_std": self.obs_noise_std,
        }
        if self.current_params:
            kw["current_params"] = dict(self.current_params)
        if self.dt is not None:
            kw["dt"] = self.dt
        if self.initial_state is not None:
            kw["initial_state"] = list(self.initial_state)
        if self.target is not None:
            kw["target"] = list(self.target)
        if self.reference:
            kw["task_params"] = dict(self.reference)
        # only where set, so that a scenario without them runs on any env version
        if any(v != 1.0 for v in self.model_scale.values()):
            kw["model_scale"] = dict(self.model_scale)
        if self.sensor_bias != 0.0:
            kw["sensor_bias"] = self.sensor_bias
        if self.thruster_lag_s:
            kw["thruster_lag_s"] = self.thruster_lag_s
        if self.control_delay_steps:
            kw["control_delay_steps"] = self.control_delay_steps
        return kw

    def to_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in out.items()}


PAPER_SCENARIOS: dict[str, Scenario] = {
    "task1-normal": Scenario("task1-normal", "depth-attitude"),
    "task1-current": Scenario("task1-current", "depth-attitude", current="paper-task1"),
    "task1-fault": Scenario("task1-fault", "depth-attitude", faults=("4:0.5",)),
    "task2-normal": Scenario("task2-normal", "depth-tracking"),
    "task2-current": Scenario("task2-current", "depth-tracking", current="paper-task2"),
    "task2-fault": Scenario("task2-fault", "depth-tracking", faults=("4:dead",)),
}

_FIELDS = {f.name: f for f in dataclasses.fields(Scenario)}


def _numbers(key: str, value: Any, length: int | None, src: str) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value
    ):
        raise ScenarioError(f"{src}: field '{key}' must be a list of finite numbers, got {value!r}")
    if length is not None and len(value) != length:
        raise ScenarioError(f"{src}: field '{key}' must have {length} numbers, got {len(value)}")
    return tuple(float(v) for v in value)


def _positive(key: str, value: Any, src: str, lo: float, hi: float) -> float:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or not lo <= value <= hi:
        raise ScenarioError(f"{src}: field '{key}' must be a number in [{lo:g}, {hi:g}], got {value!r}")
    return float(value)


def _bounded(key: str, values: tuple[float, ...], bounds: Sequence[float], src: str) -> None:
    names = ("z", "phi", "theta", "w", "p", "q")
    for name, v, b in zip(names, values, bounds):
        if abs(v) > b:
            raise ScenarioError(f"{src}: field '{key}': {name} = {v!r} is out of range; allowed: "
                                f"[-{b:g}, {b:g}]")


def _plain_numbers(key: str, mapping: Mapping[str, Any], src: str) -> dict[str, Any]:
    """A mapping of names to finite numbers (or lists of them), |v| <= 1e6."""
    out: dict[str, Any] = {}
    for k, v in mapping.items():
        items = v if isinstance(v, (list, tuple)) else [v]
        if isinstance(v, str) and key == "current_params":  # e.g. trig: sin
            out[str(k)] = v
            continue
        if not items or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                and math.isfinite(x) and abs(x) <= 1e6 for x in items):
            raise ScenarioError(f"{src}: field '{key}.{k}' must be a finite number (or a list of "
                                f"them) within +/-1e6, got {v!r}")
        out[str(k)] = tuple(v) if isinstance(v, list) else v
    return out


def _fault_text(item: Any, src: str) -> str:
    if isinstance(item, str):
        ThrusterFault.parse(item)
        return item
    if isinstance(item, Mapping):
        try:
            f = ThrusterFault(**item)
        except TypeError as err:
            raise ScenarioError(
                f"{src}: a fault entry has bad keys ({err}); allowed: thruster, efficiency, "
                "onset_s, kind, stuck_thrust_n"
            ) from None
        if f.kind == "stuck":
            return f"{f.thruster}:stuck={f.stuck_thrust_n}@{f.onset_s}"
        return f"{f.thruster}:{'dead' if f.kind == 'dead' else f.efficiency}@{f.onset_s}"
    raise ScenarioError(f"{src}: each fault must be a string like '4:0.5@10' or a mapping, got {item!r}")


def scenario_from_dict(data: Mapping[str, Any], src: str = "scenario") -> Scenario:
    """Validate a scenario mapping; every error names the field and what is allowed."""
    if not isinstance(data, Mapping):
        raise ScenarioError(f"{src}: must be a mapping of fields, got {type(data).__name__}")
    unknown = sorted(set(data) - set(_FIELDS))
    if unknown:
        raise ScenarioError(f"{src}: unknown field(s) {unknown}; allowed are {sorted(_FIELDS)}")
    try:
        name = safe_name(data.get("name", Path(src).stem), "field 'name'")
    except ValueError as err:
        raise ScenarioError(f"{src}: {err}") from None
    kw: dict[str, Any] = {"name": name}
    task = data.get("task", "depth-attitude")
    vehicle = data.get("vehicle", "odin")
    if (task, vehicle) not in TASK_ENV_IDS:
        raise ScenarioError(
            f"{src}: task {task!r} with vehicle {vehicle!r} is not available; choose one of "
            f"{[f'{t}/{v}' for t, v in TASK_ENV_IDS]}"
        )
    kw["task"], kw["vehicle"] = task, vehicle
    if data.get("initial_state") is not None:
        kw["initial_state"] = _numbers("initial_state", data["initial_state"], 6, src)
        _bounded("initial_state", kw["initial_state"], STATE_BOUNDS, src)
    if data.get("target") is not None:
        if task != "depth-attitude":
            raise ScenarioError(f"{src}: field 'target' is for task depth-attitude; use 'reference'")
        kw["target"] = _numbers("target", data["target"], 3, src)
        _bounded("target", kw["target"], STATE_BOUNDS[:3], src)
    if data.get("reference"):
        if task != "depth-tracking":
            raise ScenarioError(f"{src}: field 'reference' is for task depth-tracking; use 'target'")
        ref = data["reference"]
        allowed = ("ref_amplitude_m", "ref_mean_m", "ref_time_scale_s", "ref_clip_m")
        if not isinstance(ref, Mapping) or set(ref) - set(allowed):
            raise ScenarioError(f"{src}: field 'reference' must be a mapping with keys from {list(allowed)}")
        kw["reference"] = _plain_numbers("reference", ref, src)
    current = data.get("current", "none")
    if current not in CURRENT_NAMES:
        raise ScenarioError(f"{src}: field 'current' is {current!r}; choose one of {list(CURRENT_NAMES)}")
    kw["current"] = current
    if data.get("current_params"):
        if not isinstance(data["current_params"], Mapping):
            raise ScenarioError(f"{src}: field 'current_params' must be a mapping")
        kw["current_params"] = _plain_numbers("current_params", data["current_params"], src)
        try:
            make_current(current, **kw["current_params"])
        except (TypeError, ValueError) as err:
            raise ScenarioError(f"{src}: field 'current_params': {err}") from None
    faults = data.get("faults") or []
    if not isinstance(faults, (list, tuple)):
        raise ScenarioError(f"{src}: field 'faults' must be a list")
    try:
        kw["faults"] = tuple(_fault_text(f, src) for f in faults)
    except ValueError as err:
        raise ScenarioError(f"{src}: field 'faults': {err}") from None
    for key, lo, hi in (("duration_s", MIN_DT_S, MAX_DURATION_S), ("dt", MIN_DT_S, MAX_DT_S)):
        if data.get(key) is not None:
            kw[key] = _positive(key, data[key], src, lo, hi)
    noise = data.get("obs_noise_std", 0.0)
    noise_values = noise if isinstance(noise, (list, tuple)) else [noise]
    if not noise_values or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                   and math.isfinite(v) and 0 <= v <= 100 for v in noise_values):
        raise ScenarioError(f"{src}: field 'obs_noise_std' must be a number in [0, 100] or a list "
                            f"of them, got {noise!r}")
    kw["obs_noise_std"] = tuple(float(v) for v in noise) if isinstance(noise, (list, tuple)) \
        else float(noise)
    if data.get("window_s") is not None:
        w = _numbers("window_s", data["window_s"], 2, src)
        if not 0 <= w[0] < w[1] <= MAX_DURATION_S:
            raise ScenarioError(f"{src}: field 'window_s' must be [start, end] with 0 <= start < end "
                                f"<= {MAX_DURATION_S:g} s, got {list(w)}")
        kw["window_s"] = w
    kw.update(_extra_fields(data, src))
    scenario = Scenario(**kw)
    if scenario.n_steps > MAX_STEPS:
        raise ScenarioError(f"{src}: duration_s / dt = {scenario.n_steps} steps; at most {MAX_STEPS}")
    end = scenario.n_steps * scenario.control_period_s
    if scenario.window_s is not None and scenario.window_s[0] >= end:
        raise ScenarioError(f"{src}: field 'window_s' starts at {scenario.window_s[0]} s, after the "
                            f"run's end ({end:g} s)")
    if scenario.window_s is None and scenario.window[0] >= end:
        raise ScenarioError(f"{src}: the run ends at {end:g} s, before the task's error window "
                            f"starts ({scenario.window[0]:g} s); give a longer duration_s or a "
                            "'window_s'")
    return scenario


def _extra_fields(data: Mapping[str, Any], src: str) -> dict[str, Any]:
    """The fields ``group``, ``model_scale``, ``sensor_bias``, ``thruster_lag_s`` and
    ``control_delay_steps`` of a scenario mapping, validated."""
    kw: dict[str, Any] = {}
    group = data.get("group", "nominal")
    if not isinstance(group, str) or not GROUP_PATTERN.match(group):
        raise ScenarioError(f"{src}: field 'group' must be a lower-case name (letters, digits, '-'), "
                            f"e.g. nominal, currents, faults, mismatch, sensing; got {group!r}")
    kw["group"] = group
    scale = data.get("model_scale") or {}
    if not isinstance(scale, Mapping):
        raise ScenarioError(f"{src}: field 'model_scale' must be a mapping with keys from "
                            f"{list(MODEL_SCALE_KEYS)}, got {scale!r}")
    bad = sorted(set(scale) - set(MODEL_SCALE_KEYS))
    if bad:
        raise ScenarioError(f"{src}: field 'model_scale' has unknown key(s) {bad}; allowed are "
                            f"{list(MODEL_SCALE_KEYS)}")
    kw["model_scale"] = {k: _positive(f"model_scale.{k}", v, src, *SCALE_RANGE) for k, v in scale.items()}
    bias = data.get("sensor_bias", 0.0)
    if isinstance(bias, (list, tuple)):
        kw["sensor_bias"] = _numbers("sensor_bias", bias, 6, src)
    elif isinstance(bias, (int, float)) and not isinstance(bias, bool) and math.isfinite(bias):
        kw["sensor_bias"] = float(bias)
    else:
        raise ScenarioError(f"{src}: field 'sensor_bias' must be a number or 6 numbers "
                            f"[z, phi, theta, w, p, q], got {bias!r}")
    lag = data.get("thruster_lag_s", 0.0)
    if isinstance(lag, bool) or not isinstance(lag, (int, float)) or not math.isfinite(lag) or lag < 0:
        raise ScenarioError(f"{src}: field 'thruster_lag_s' must be a number >= 0 (s), got {lag!r}")
    kw["thruster_lag_s"] = float(lag)
    delay = data.get("control_delay_steps", 0)
    if isinstance(delay, bool) or not isinstance(delay, int) or delay < 0:
        raise ScenarioError(f"{src}: field 'control_delay_steps' must be an integer >= 0, got {delay!r}")
    kw["control_delay_steps"] = delay
    return kw


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A named paper scenario, or a YAML scenario file."""
    key = str(name_or_path)
    if key in PAPER_SCENARIOS:
        return PAPER_SCENARIOS[key]
    path = Path(key)
    if path.suffix not in (".yaml", ".yml") and not path.exists():
        raise ScenarioError(f"unknown scenario {key!r}; named ones are {sorted(PAPER_SCENARIOS)}, "
                            "or give a .yaml file")
    if not path.exists():
        raise ScenarioError(f"scenario file {key} does not exist")
    try:
        data = load_yaml(path, "scenario file")
    except ValueError as err:
        raise ScenarioError(str(err)) from None
    return scenario_from_dict(data, key)


def scenario_names() -> Sequence[str]:
    return sorted(PAPER_SCENARIOS)

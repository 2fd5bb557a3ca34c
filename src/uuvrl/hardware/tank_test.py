"""The paper's tank test (section 6) on the software twin: controllers flown over MAVLink.

Each flight wires a :class:`~uuvrl.hardware.sitl.SitlTwin` and a
:class:`~uuvrl.hardware.deploy.Deployment` through pymavlink on UDP loopback (``udpout`` /
``udpin`` on a free port of 127.0.0.1), the path ``uuvrl sitl`` + ``uuvrl deploy`` take, with the
safety layer on and ``--configure-outputs`` behaviour (the twin boots with ArduSub's mixer on the
motors; the deployment switches them to RC pass-through, arms, flies, disarms and restores). Both
run on one simulated clock (:class:`~uuvrl.hardware.mavlink_link.SimClock`), so a 30 s flight
takes a few seconds and no wall-clock time enters the result.

**Conditions** (:data:`CONDITIONS`) are twins that differ from the model a controller was designed
on, as a real vehicle does: every one has a thruster lag and noisy sensors; ``perturbed-heavy`` /
``perturbed-light`` scale mass, added mass, damping and buoyancy by 20 % in the two directions that
are hardest (heavier and slower with less damping and more net buoyancy, and the reverse), with a
sensor bias and a low or full battery; ``current`` adds a constant water current; the ``+current``
conditions combine both.

**Metrics** (:func:`flight_metrics`), from the twin's true state (not what the sensors said), time
from the deployment's first control cycle:

- ``time_to_depth_s``: the first time the depth is within ``depth_band_m`` (0.1 m) of the target;
- ``depth_error_m``, ``roll_error_rad``, ``pitch_error_rad``: mean absolute error over the hold
  window (from ``window_s`` = 10 s to the end), as the paper's tank figures state them;
- ``*_oscillation``: half the peak-to-peak of that channel in the hold window;
- ``thrust_abs_mean_n`` / ``thrust_abs_peak_n``: the sum over the eight motors of the ESC's |thrust|
  (the T200 curve at the PWM the vehicle received), mean and peak over the flight;
- ``pwm_min_us`` / ``pwm_max_us``, ``neutral_cycles``, ``alarms``: what the safety layer did.

The paper's tank numbers (:data:`PAPER_TANK`) sit beside them in the report.
"""

from __future__ import annotations

import csv
import json
import math
import socket
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uuvrl.hardware.deploy import DeployConfig, Deployment, deploy_controller
from uuvrl.hardware.logplot import save_figure
from uuvrl.hardware.mavlink_link import MavLink, MavutilTransport, SimClock
from uuvrl.hardware.safety import SafetyLimits
from uuvrl.hardware.sitl import SensorModel, SitlTwin, TwinConfig
from uuvrl.io import atomic_write_text
from uuvrl.vehicles import get_vehicle

FloatArray = NDArray[np.float64]
VEHICLE = "bluerov2-heavy"
TASK = "depth-attitude"
START: tuple[float, ...] = (0.2, 0.1, -0.1, 0.0, 0.0, 0.0)
"""Start [z, phi, theta, w, p, q]: near the surface, slightly rolled and pitched."""
TARGET: tuple[float, float, float] = (1.5, 0.0, 0.0)
"""Target [z (m), phi, theta (rad)]: a tank's depth, level."""
PAPER_TANK: dict[str, float] = {"time_to_depth_s": 2.0, "depth_error_m": 0.25, "pitch_error_rad": 0.05,
                                "roll_error_rad": 0.02}
"""The paper's section 6 (IL-TD3 on the real BlueROV2 Heavy, Figs. 23-25), each 'about'."""
BARS: dict[str, float] = {"time_to_depth_s": 3.0, "depth_error_m": 0.1, "pitch_error_rad": 0.02,
                          "roll_error_rad": 0.02}
"""What a committed learned flight must meet under every condition (better than the paper's tank)."""

_SENSORS = {"depth_noise_m": 0.005, "attitude_noise_rad": 0.003, "rate_noise_radps": 0.01,
            "velocity_noise_mps": 0.02}
CONDITIONS: dict[str, dict[str, Any]] = {
    "nominal": {"thruster_lag_s": 0.04, "sensors": _SENSORS},
    "perturbed-heavy": {
        "thruster_lag_s": 0.06, "battery_volts": 14.0,
        "model_scale": {"mass": 1.2, "added_mass": 1.2, "damping": 0.8, "buoyancy": 1.2},
        "sensors": {**_SENSORS, "depth_bias_m": 0.02, "attitude_bias_rad": (0.005, -0.005)}},
    "perturbed-light": {
        "thruster_lag_s": 0.02, "battery_volts": 16.8,
        "model_scale": {"mass": 0.8, "added_mass": 0.8, "damping": 1.2, "buoyancy": 0.8},
        "sensors": {**_SENSORS, "depth_bias_m": -0.02, "attitude_bias_rad": (-0.005, 0.005)}},
    "current": {"thruster_lag_s": 0.04, "sensors": _SENSORS, "current": "constant",
                "current_params": {"velocity_ned": [0.2, 0.0, 0.1]}},
}
CONDITIONS["perturbed-heavy+current"] = {**CONDITIONS["perturbed-heavy"],
                                         "current": "constant",
                                         "current_params": {"velocity_ned": [0.2, 0.0, 0.1]}}
"""Twin settings per condition (fields of :class:`TwinConfig`; ``sensors`` of :class:`SensorModel`)."""


@dataclass(frozen=True)
class FlightSettings:
    """How each flight is flown."""

    rate_hz: float = 20.0
    duration_s: float = 30.0
    start: tuple[float, ...] = START
    target: tuple[float, float, float] = TARGET
    window_s: float = 10.0
    """Start of the hold window, s after the first control cycle."""
    depth_band_m: float = 0.1
    """Band around the target depth that counts as reached, m."""
    max_thrust_n: float = 40.0
    """The safety layer's thrust limit per motor, N (``uuvrl deploy --max-thrust``)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate_hz) and 0 < self.rate_hz <= 200):
            raise ValueError(f"rate_hz must be in (0, 200], got {self.rate_hz!r}")
        if not (math.isfinite(self.duration_s) and self.window_s < self.duration_s <= 3600):
            raise ValueError(f"duration_s must be above window_s ({self.window_s} s) and at most "
                             f"3600 s, got {self.duration_s!r}")


@dataclass
class Flight:
    """One flight: who flew, under what, the twin's true history and the deploy log's path."""

    controller: str
    label: str
    condition: str
    t: FloatArray
    """Time since the first control cycle, s (T,)."""
    state: FloatArray
    """The twin's true [z, phi, theta] (T, 3)."""
    thrust_n: FloatArray
    """ESC thrust per motor (T, 8), N."""
    pwm_us: FloatArray
    metrics: dict[str, Any] = field(default_factory=dict)
    log_path: Path | None = None


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def twin_config(condition: str, start: Sequence[float] = START) -> TwinConfig:
    """The twin of ``condition`` (a key of :data:`CONDITIONS`), starting at ``start``."""
    if condition not in CONDITIONS:
        raise ValueError(f"unknown tank-test condition {condition!r}; choose from {list(CONDITIONS)}")
    spec = dict(CONDITIONS[condition])
    sensors = SensorModel(**spec.pop("sensors", {}))
    return TwinConfig(vehicle=VEHICLE, initial_state=list(start), sensors=sensors, **spec)


def actor_origin(spec: str) -> dict[str, Any] | None:
    """Which checkpoint a run folder's actor is, from the run's ``validation.csv``: the best
    (``best`` = 1, its episode and score; episode 0 is the untrained actor, for a residual its
    base exactly) or, for a ``last/`` folder, the last; None for anything else."""
    path = Path(spec)
    if not path.is_dir():
        return None
    last = path.name == "last"
    table = (path.parent if last else path) / "validation.csv"
    if not table.is_file():
        return None
    with table.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    if not rows or "best" not in rows[0]:
        return None
    row = rows[-1] if last else [r for r in rows if r["best"] == "1"][-1]
    return {"checkpoint": "last" if last else "best", "episode": int(row["episode"]),
            "score": float(row["score"])}


def fly(controller: str, condition: str, settings: FlightSettings | None = None,
        log_path: str | Path | None = None, label: str | None = None) -> Flight:
    """Fly ``controller`` (a ``uuvrl deploy --controller`` spec: ``pid``, ``pid-tuned``, a run
    folder or an ``.onnx``) on the twin of ``condition`` over UDP loopback; the flight and its
    metrics (module docstring)."""
    s = settings or FlightSettings()
    vehicle = get_vehicle(VEHICLE)
    adapter = deploy_controller(controller, vehicle, TASK, 1.0 / s.rate_hz)
    clock = SimClock()
    port = _free_udp_port()
    deploy_end = MavutilTransport(f"udpin:127.0.0.1:{port}")
    twin_end = MavutilTransport(f"udpout:127.0.0.1:{port}")
    twin = SitlTwin(MavLink(twin_end, 1, 1), twin_config(condition, s.start))
    clock.add_callback(twin.advance_to)
    cfg = DeployConfig(target=s.target, task=TASK, rate_hz=s.rate_hz, arm=True, configure_outputs=True,
                       duration_s=s.duration_s, limits=SafetyLimits(max_thrust_n=s.max_thrust_n))
    dep = Deployment(MavLink(deploy_end, 255, 190, accept_systems=[1]), adapter, vehicle, clock, cfg,
                     log_path)
    try:
        result = dep.run()
    finally:
        deploy_end.close()
        twin_end.close()
    hist = [h for h in twin.history if h[0] >= dep.t_start]
    t = np.array([h[0] for h in hist]) - dep.t_start
    idx = [vehicle.state_index(n) for n in ("z", "phi", "theta")]
    state = np.array([h[1][idx] for h in hist])
    pwm = np.array([h[2] for h in hist])
    thrust = twin.esc_sign() * twin.curve.thrust_from_pwm(pwm, twin.config.battery_volts)
    flight = Flight(controller, label or Path(controller).name, condition, t, state, thrust, pwm,
                    log_path=None if log_path is None else Path(log_path))
    end = t <= s.duration_s + 1e-9
    flight.metrics = flight_metrics(t[end], state[end], thrust[end], pwm[end], s)
    flight.metrics.update({"cycles": result.cycles, "neutral_cycles": result.neutral_cycles,
                           "alarms": dict(result.alarms), "stop_reason": result.stop_reason,
                           "controller_dt_s": float(adapter.controller.dt),
                           "actor": actor_origin(controller)})
    return flight


def flight_metrics(t: FloatArray, state: FloatArray, thrust_n: FloatArray, pwm_us: FloatArray,
                   settings: FlightSettings) -> dict[str, Any]:
    """The metrics of the module docstring from the twin's history (time from the first cycle)."""
    err = state - np.asarray(settings.target)[None, :]
    inside = np.flatnonzero(np.abs(err[:, 0]) <= settings.depth_band_m)
    hold = t >= settings.window_s
    out: dict[str, Any] = {"time_to_depth_s": float(t[inside[0]]) if inside.size else None}
    for j, name, unit in ((0, "depth", "m"), (1, "roll", "rad"), (2, "pitch", "rad")):
        e = err[hold, j]
        out[f"{name}_error_{unit}"] = float(np.mean(np.abs(e))) if e.size else None
        out[f"{name}_oscillation_{unit}"] = float(0.5 * (e.max() - e.min())) if e.size else None
    total = np.abs(thrust_n).sum(axis=1)
    out.update({"thrust_abs_mean_n": float(total.mean()), "thrust_abs_peak_n": float(total.max()),
                "pwm_min_us": float(pwm_us.min()), "pwm_max_us": float(pwm_us.max())})
    return out


def meets_bars(metrics: Mapping[str, Any]) -> dict[str, bool]:
    """Which of :data:`BARS` a flight's metrics meet (a missing value fails)."""
    return {k: metrics.get(k) is not None and float(metrics[k]) <= bar for k, bar in BARS.items()}


def plot_condition(flights: Sequence[Flight], out_path: str | Path, settings: FlightSettings) -> Path:
    """Depth, pitch and roll against time with the target, and the summed |thrust| (the layout of
    the paper's Figs. 23-25), one line per flight of one condition; a label's seeds share a colour."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 1, figsize=(7.5, 9.0), sharex=True)
    labels = list(dict.fromkeys(f.label for f in flights))
    colours = {lab: f"C{i}" for i, lab in enumerate(labels)}
    shown: set[str] = set()
    for f in flights:
        kw: dict[str, Any] = {"color": colours[f.label], "lw": 1.0, "alpha": 0.85}
        if f.label not in shown:
            kw["label"] = f.label
            shown.add(f.label)
        for ax, j in zip(axes[:3], (0, 2, 1)):
            ax.plot(f.t, f.state[:, j], **kw)
        axes[3].plot(f.t, np.abs(f.thrust_n).sum(axis=1), **{k: v for k, v in kw.items() if k != "label"})
    for ax, j, name in zip(axes[:3], (0, 2, 1), ("depth z (m)", "pitch (rad)", "roll (rad)")):
        ax.axhline(settings.target[j], color="k", ls="--", lw=0.8)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[0].invert_yaxis()
    axes[0].legend(loc="lower right", fontsize=8)
    axes[3].set_ylabel("sum |thrust| (N)")
    axes[3].set_xlabel("time (s)")
    axes[3].grid(alpha=0.3)
    fig.suptitle(f"tank test on the twin: {flights[0].condition}" if flights else "tank test")
    return save_figure(fig, out_path, 110)


def write_results(flights: Sequence[Flight], out_dir: str | Path, settings: FlightSettings,
                  command: str) -> Path:
    """``metrics.json`` (every flight's metrics and bar checks), ``REPORT.md`` and one figure per
    condition in ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = [{"controller": f.controller, "label": f.label, "condition": f.condition,
             **f.metrics, "meets": meets_bars(f.metrics),
             "log": None if f.log_path is None else str(f.log_path.relative_to(out))
             if f.log_path.is_relative_to(out) else str(f.log_path)} for f in flights]
    used = dict.fromkeys(f.condition for f in flights)
    doc = {"command": command, "settings": {**settings.__dict__}, "paper_tank": PAPER_TANK,
           "bars": BARS, "conditions": {k: CONDITIONS[k] for k in used}, "flights": rows}
    text = json.dumps(doc, indent=1, default=list) + "\n"
    atomic_write_text(out / "metrics.json", text)
    for cond in dict.fromkeys(f.condition for f in flights):
        plot_condition([f for f in flights if f.condition == cond], out / f"flight-{cond}.png", settings)
    atomic_write_text(out / "REPORT.md", render_report(json.loads(text)))
    return out / "metrics.json"



def _fmt(v: Any, digits: int = 3) -> str:
    if v is None:
        return "never"
    return f"{float(v):.{digits}f}"


def _short(spec: str) -> str:
    """A controller spec as the report names it: a path by its last two parts."""
    parts = Path(spec).parts
    return "/".join(parts[-2:]) if len(parts) > 1 else spec


def render_report(doc: Mapping[str, Any]) -> str:
    """REPORT.md of a tank test (``metrics.json``'s content): per condition, every flight beside
    the paper's tank numbers, and whether each learned flight meets :data:`BARS`."""
    flights = doc["flights"]
    bars = doc["bars"]
    paper = doc["paper_tank"]
    s = doc["settings"]
    lines = [
        "# Tank test on the twin (paper section 6)",
        "",
        f"Command: `{doc['command']}`",
        "",
        f"Each flight: the controller in `uuvrl deploy`'s loop at {s['rate_hz']:g} Hz with the safety layer "
        f"on (thrust within {s['max_thrust_n']:g} N per motor, PWM 1100-1900 us, slew limit), over MAVLink "
        "(pymavlink, UDP on 127.0.0.1) to `uuvrl sitl`'s twin of the BlueROV2 Heavy, on one simulated clock; "
        f"{s['duration_s']:g} s from {list(s['start'][:3])} (z m, roll, pitch rad) to the target "
        f"{list(s['target'])}. Errors are the twin's true state, mean absolute over "
        f"{s['window_s']:g} s to the end; oscillation is half the peak-to-peak there; time to depth "
        f"is the first time within {s['depth_band_m']:g} m of the target; thrust is the sum over the "
        "eight motors of the ESC's absolute thrust.",
        "",
        f"Bars for a learned flight (every condition): time to depth <= {bars['time_to_depth_s']:g} s, "
        f"depth error <= {bars['depth_error_m']:g} m, roll and pitch error <= {bars['roll_error_rad']:g} "
        "rad. The paper's tank test (real vehicle, IL-TD3, Figs. 23-25, each 'about'): depth reached in "
        f"{paper['time_to_depth_s']:g} s, "
        f"depth error {paper['depth_error_m']:g} m, pitch {paper['pitch_error_rad']:g} rad, roll "
        f"{paper['roll_error_rad']:g} rad, 'large oscillation'.",
        "",
        "Conditions (the twin's settings; `uuvrl.hardware.tank_test.CONDITIONS`):",
        "",
    ]
    for name, spec in doc["conditions"].items():
        lines.append(f"- `{name}`: {json.dumps(spec, default=list)}")
    header = ("| controller | flight | time to depth (s) | depth err (m) | pitch err (rad) | roll err (rad) "
              "| osc depth / pitch / roll | sum abs F mean / peak (N) | safety | bars |")
    for cond in dict.fromkeys(f["condition"] for f in flights):
        lines += ["", f"## {cond}", "", f"![{cond}](flight-{cond}.png)", "", header,
                  "|---|---|---|---|---|---|---|---|---|---|"]
        if cond == "nominal":
            lines.append(f"| paper, real tank (IL-TD3) | - | ~{paper['time_to_depth_s']:g} | "
                         f"~{paper['depth_error_m']:g} | ~{paper['pitch_error_rad']:g} | "
                         f"~{paper['roll_error_rad']:g} | large | - | - | - |")
        for f in (f for f in flights if f["condition"] == cond):
            met = f["meets"]
            missed = [k for k, ok in met.items() if not ok]
            verdict = "missed: " + ", ".join(missed) if missed else "all met"
            safety = f"{f['neutral_cycles']} neutral; PWM {f['pwm_min_us']:.0f}-{f['pwm_max_us']:.0f}"
            origin = f.get("actor")
            which = ""
            if origin:
                which = (" (untrained: its base)" if origin["episode"] == 0 else
                         f" ({origin['checkpoint']}, episode {origin['episode']})")
            lines.append(
                f"| {f['label']} | {_short(f['controller'])}{which} | {_fmt(f['time_to_depth_s'], 2)} | "
                f"{_fmt(f['depth_error_m'])} | {_fmt(f['pitch_error_rad'])} | {_fmt(f['roll_error_rad'])} | "
                f"{_fmt(f['depth_oscillation_m'])} / {_fmt(f['pitch_oscillation_rad'])} / "
                f"{_fmt(f['roll_oscillation_rad'])} | {f['thrust_abs_mean_n']:.1f} / "
                f"{f['thrust_abs_peak_n']:.0f} | {safety} | {verdict} |")
    return "\n".join(lines) + "\n"


__all__ = ["BARS", "CONDITIONS", "PAPER_TANK", "Flight", "FlightSettings", "actor_origin", "flight_metrics",
           "fly", "meets_bars", "plot_condition", "render_report", "twin_config", "write_results"]

"""Domain randomisation: a new world (current, thruster fault, model mismatch) every episode.

A controller trained on one start, no current and the nominal model is judged on others. With
the env option ``domain`` (a mapping of :class:`DomainRandomisation`'s fields) every reset
draws, from the episode's generator and after the start and target:

- **current** (probability ``current_probability``): one of ``current_kinds``, its size a
  multiple ``U(current_scale)`` of the task's paper profile (task 1: 30 N, 15 N m, 15 N m on
  Z, K, M; task 2: 30 N on Z):

  - ``paper``: the paper's sinusoid at a random phase;
  - ``sine``: a sinusoid of random period in ``sine_period_s`` and per-channel amplitude and sign;
  - ``constant-force``: a constant force, per channel ``U(-1, 1)`` times the size;
  - ``gauss-markov``: a water velocity (Fossen's first-order Gauss-Markov process), mean per
    axis ``U(-1, 1) x 0.2 m/s`` and std ``0.1 m/s`` times the size, a fresh realisation each time;

- **fault** (probability ``fault_probability``): one actuated thruster, chosen uniformly, at
  efficiency ``U(fault_efficiency)`` (0 is dead) from ``U(fault_onset_s)`` on;
- **model** (always, when any spread is non-zero): each of mass, added mass, damping and
  buoyancy scaled by ``U(1 - spread, 1 + spread)`` (:mod:`uuvrl.vehicles.perturb`);
- **sim-to-real** (each when its range is set): the thruster lag ``U(thruster_lag_s)`` (it
  replaces the env's fixed ``thruster_lag_s``), the battery voltage ``U(battery_volts)`` (the
  thrusters then saturate at the T200's bollard thrust at that voltage, never above the
  vehicle's nominal limit: what the deploy loop's PWM map gives, since it converts thrust to
  PWM at the measured voltage), the control delay, a whole number of periods drawn uniformly
  from ``control_delay_steps`` (inclusive; it replaces the env's fixed delay), and a constant
  sensor offset on ``[z, phi, theta, w, p, q]`` of ``U(-w, w)`` per entry for the half-widths
  ``sensor_bias`` (added to the env's fixed ``sensor_bias``).

These add to the env's fixed ``current``, ``faults`` and ``model_scale``: an episode without a
drawn current keeps the fixed one, a drawn fault is added to the fixed ones (unless it hits a
thruster that already has one), the drawn model multiplies the fixed scale. The world of the
current episode is in ``env.unwrapped.world``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uuvrl.ocean import CurrentProfile, SinusoidalForce, make_current
from uuvrl.thrusters import ThrusterFault
from uuvrl.vehicles.perturb import MODEL_SCALE_KEYS, ModelScale, known_keys

CURRENT_KINDS: tuple[str, ...] = ("paper", "sine", "constant-force", "gauss-markov")

PAPER_CURRENT: dict[str, dict[str, float]] = {
    "depth-attitude": {"Z": 30.0, "K": 15.0, "M": 15.0},
    "depth-tracking": {"Z": 30.0},
}
"""The paper's current amplitudes per generalised-force channel (eq. 28, section 5.2)."""
PAPER_TRIG: dict[str, str] = {"depth-attitude": "sin", "depth-tracking": "cos"}


def _pair(name: str, value: Any, lo: float, hi: float) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"domain.{name} must be a pair [low, high], got {value!r}") from None
    if not (math.isfinite(a) and math.isfinite(b) and lo <= a <= b <= hi):
        raise ValueError(f"domain.{name} must satisfy {lo} <= low <= high <= {hi}, got {value!r}")
    return a, b


def _probability(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value <= 1.0:
        raise ValueError(f"domain.{name} must be a probability in [0, 1], got {value!r}")
    return float(value)


@dataclass(frozen=True)
class DomainRandomisation:
    """What is drawn per episode (see the module docstring); the defaults draw nothing."""

    current_probability: float = 0.0
    current_kinds: tuple[str, ...] = CURRENT_KINDS
    current_scale: tuple[float, float] = (0.0, 1.5)
    sine_period_s: tuple[float, float] = (10.0, 200.0)
    fault_probability: float = 0.0
    fault_efficiency: tuple[float, float] = (0.0, 1.0)
    fault_onset_s: tuple[float, float] = (0.0, 30.0)
    model_spread: Mapping[str, float] = field(default_factory=dict)
    """Half-width of the uniform multiplier per model key (``mass``, ``added_mass``, ``damping``,
    ``buoyancy``), e.g. ``{mass: 0.2, buoyancy: 0.01}``; missing keys 0."""
    thruster_lag_s: tuple[float, float] | None = None
    """Range of the first-order thruster lag, s (None: the env's fixed ``thruster_lag_s``). A
    drawn lag must be 0 or at least half the simulator's RK4 sub-step (dt / substeps, 1/240 s by
    default), so the low end must be at least that unless the range is [0, 0]."""
    battery_volts: tuple[float, float] | None = None
    """Range of the battery voltage, V (T200 vehicles; None: the vehicle's nominal limit)."""
    control_delay_steps: tuple[int, int] | None = None
    """Range (inclusive) of the control delay in periods (None: the env's fixed delay)."""
    sensor_bias: tuple[float, ...] | None = None
    """Half-widths of the per-episode sensor offset on ``[z, phi, theta, w, p, q]`` (6 values)."""

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "current_probability", _probability("current_probability", self.current_probability))
        set_(self, "fault_probability", _probability("fault_probability", self.fault_probability))
        kinds = (self.current_kinds,) if isinstance(self.current_kinds, str) else tuple(self.current_kinds)
        bad = [k for k in kinds if k not in CURRENT_KINDS]
        if bad or not kinds:
            raise ValueError(f"domain.current_kinds must be a non-empty list of "
                             f"{list(CURRENT_KINDS)}, got {self.current_kinds!r}")
        set_(self, "current_kinds", kinds)
        set_(self, "current_scale", _pair("current_scale", self.current_scale, 0.0, 10.0))
        set_(self, "sine_period_s", _pair("sine_period_s", self.sine_period_s, 1e-3, 1e6))
        set_(self, "fault_efficiency", _pair("fault_efficiency", self.fault_efficiency, 0.0, 1.0))
        set_(self, "fault_onset_s", _pair("fault_onset_s", self.fault_onset_s, 0.0, 1e6))
        if not isinstance(self.model_spread, Mapping):
            raise ValueError(f"domain.model_spread must be a mapping of {list(MODEL_SCALE_KEYS)}, "
                             f"got {self.model_spread!r}")
        spread = {}
        for key, value in self.model_spread.items():
            if key not in MODEL_SCALE_KEYS:
                raise ValueError(f"unknown domain.model_spread key {key!r}; allowed are "
                                 f"{list(MODEL_SCALE_KEYS)}")
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value <= 0.8:
                raise ValueError(f"domain.model_spread.{key} must be a number in [0, 0.8], "
                                 f"got {value!r}")
            spread[key] = float(value)
        set_(self, "model_spread", spread)
        if self.thruster_lag_s is not None:
            set_(self, "thruster_lag_s", _pair("thruster_lag_s", self.thruster_lag_s, 0.0, 10.0))
        if self.battery_volts is not None:
            set_(self, "battery_volts", _pair("battery_volts", self.battery_volts, 1.0, 60.0))
        if self.control_delay_steps is not None:
            lo, hi = _pair("control_delay_steps", self.control_delay_steps, 0, 100)
            if lo != int(lo) or hi != int(hi):
                raise ValueError(f"domain.control_delay_steps must be whole numbers [low, high], "
                                 f"got {self.control_delay_steps!r}")
            set_(self, "control_delay_steps", (int(lo), int(hi)))
        if self.sensor_bias is not None:
            try:
                widths = tuple(float(v) for v in self.sensor_bias)
            except (TypeError, ValueError):
                widths = ()
            if len(widths) != 6 or not all(math.isfinite(w) and w >= 0 for w in widths):
                raise ValueError(f"domain.sensor_bias must be 6 half-widths >= 0 for [z, phi, theta, "
                                 f"w, p, q], got {self.sensor_bias!r}")
            set_(self, "sensor_bias", widths)

    @classmethod
    def from_mapping(
        cls, value: Mapping[str, Any] | DomainRandomisation | None,
    ) -> DomainRandomisation | None:
        """From the env option (None or a mapping; unknown keys named with the allowed ones)."""
        if value is None or isinstance(value, DomainRandomisation):
            return value
        return cls(**known_keys(value, [f.name for f in dataclasses.fields(cls)], "domain"))

    @property
    def sim_to_real(self) -> bool:
        """Whether any of the sim-to-real ranges is set (they draw a block of their own)."""
        return any(v is not None for v in (self.thruster_lag_s, self.battery_volts,
                                           self.control_delay_steps, self.sensor_bias))

    @property
    def active(self) -> bool:
        return (self.current_probability > 0 or self.fault_probability > 0
                or any(self.model_spread.values()) or self.sim_to_real)


@dataclass(frozen=True)
class World:
    """One episode's draw: the current (None: the env's fixed one), an added fault, the model."""

    current: CurrentProfile | None
    fault: ThrusterFault | None
    model: ModelScale
    thruster_lag_s: float | None = None
    """Drawn thruster lag, s (None: the env's)."""
    battery_volts: float | None = None
    """Drawn battery voltage, V (None: nominal thrust limit)."""
    control_delay_steps: int | None = None
    """Drawn control delay, periods (None: the env's)."""
    sensor_bias: tuple[float, ...] | None = None
    """Drawn sensor offset on ``[z, phi, theta, w, p, q]`` (None: none beyond the env's)."""

    def describe(self) -> dict[str, Any]:
        return {"current": None if self.current is None else self.current.describe(),
                "fault": None if self.fault is None else dataclasses.asdict(self.fault),
                "model": self.model.as_dict(), "thruster_lag_s": self.thruster_lag_s,
                "battery_volts": self.battery_volts, "control_delay_steps": self.control_delay_steps,
                "sensor_bias": None if self.sensor_bias is None else list(self.sensor_bias)}


def draw_world(
    spec: DomainRandomisation, rng: np.random.Generator, task_name: str, tau_names: Sequence[str],
    actuated: Sequence[int], base_model: ModelScale,
) -> World:
    """One :class:`World`; the number of draws is fixed whatever is drawn, so a change of one
    setting does not shift the others' random streams. The sim-to-real block (9 draws) comes
    last and only when one of its ranges is set, so configs without it keep their streams."""
    u = rng.random(8).tolist()
    signs = rng.random(6).tolist()
    gm_seed = int(rng.integers(2**31 - 1))
    current = None
    if u[0] < spec.current_probability:
        kind = spec.current_kinds[min(int(u[1] * len(spec.current_kinds)), len(spec.current_kinds) - 1)]
        size = spec.current_scale[0] + u[2] * (spec.current_scale[1] - spec.current_scale[0])
        current = _current(kind, size, u[3], signs, gm_seed, spec, task_name, tau_names)
    fault = None
    if u[4] < spec.fault_probability and len(actuated):
        thruster = int(actuated[min(int(u[5] * len(actuated)), len(actuated) - 1)]) + 1
        eff_lo, eff_hi = spec.fault_efficiency
        on_lo, on_hi = spec.fault_onset_s
        fault = ThrusterFault(thruster, eff_lo + u[6] * (eff_hi - eff_lo), on_lo + u[7] * (on_hi - on_lo))
    draws = rng.random(len(MODEL_SCALE_KEYS))
    scales = {}
    for key, d in zip(MODEL_SCALE_KEYS, draws):
        s = spec.model_spread.get(key, 0.0)
        scales[key] = getattr(base_model, key) * (1.0 - s + 2.0 * s * d)
    lag = volts = delay = bias = None
    if spec.sim_to_real:
        v = rng.random(9)
        if spec.thruster_lag_s is not None:
            lag = _between(spec.thruster_lag_s, float(v[0]))
        if spec.battery_volts is not None:
            volts = _between(spec.battery_volts, float(v[1]))
        if spec.control_delay_steps is not None:
            lo, hi = spec.control_delay_steps
            delay = min(lo + int(v[2] * (hi - lo + 1)), hi)
        if spec.sensor_bias is not None:
            bias = tuple(w * (2.0 * float(d) - 1.0) for w, d in zip(spec.sensor_bias, v[3:]))
    return World(current, fault, ModelScale(**scales), lag, volts, delay, bias)


def _between(pair: tuple[float, float], u: float) -> float:
    return pair[0] + u * (pair[1] - pair[0])


def _current(kind: str, size: float, u: float, signs: list[float], seed: int, spec: DomainRandomisation,
             task_name: str, tau_names: Sequence[str]) -> CurrentProfile:
    paper = PAPER_CURRENT.get(task_name, PAPER_CURRENT["depth-attitude"])
    channels = tuple(tau_names.index(c) for c in paper if c in tau_names)
    amps = [size * paper[tau_names[c]] for c in channels]
    if kind == "paper":
        return SinusoidalForce(amplitude=tuple(amps), omega=math.pi / 50.0, phase=2 * math.pi * u,
                               trig=PAPER_TRIG.get(task_name, "sin"), channels=channels, name="paper-random")
    if kind == "sine":
        lo, hi = spec.sine_period_s
        period = lo * (hi / lo) ** u  # log-uniform: as many slow as fast periods
        return SinusoidalForce(amplitude=tuple(a * (2 * s - 1) for a, s in zip(amps, signs)),
                               omega=2 * math.pi / period, phase=2 * math.pi * signs[5], channels=channels,
                               name="sine-random")
    if kind == "constant-force":
        value = [0.0] * len(tau_names)
        for c, a, s in zip(channels, amps, signs):
            value[c] = a * (2 * s - 1)
        return make_current("constant-force", value=tuple(value))
    mean = tuple(0.2 * size * (2 * s - 1) for s in signs[:3])
    return make_current("gauss-markov", mean_ned=mean, sigma=(0.1 * size,) * 3, seed=seed, shared=True)


def runaway_bounds(value: Any) -> tuple[float, float]:
    """The env option ``runaway`` checked: ``(depth_m, angle_rad)``."""
    try:
        depth, angle = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"option 'runaway' must be [depth_m, angle_rad], got {value!r}") from None
    if not (math.isfinite(depth) and depth > 0 and math.isfinite(angle) and 0 < angle <= math.pi):
        raise ValueError(f"option 'runaway' needs depth_m > 0 and angle_rad in (0, pi], got {value!r}")
    return depth, angle


__all__ = ["CURRENT_KINDS", "DomainRandomisation", "World", "draw_world", "runaway_bounds"]

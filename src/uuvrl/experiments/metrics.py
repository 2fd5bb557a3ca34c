"""Episode metrics: tracking error, settling time, overshoot, thruster usage, return.

This module is the one definition of each metric: evaluation, ``uuvrl pid``, the reports and the
plots compute them through these functions (a report may choose its own settling band, never its
own formula). Everything works on the tracking error ``e(t) = reference(t) - state(t)`` of each
referenced channel (task 1: z, phi, theta; task 2: z), sampled at the record's times ``t``
(T+1,), s.

- ``mae``: mean |e| over a window ``[t0, t1]`` (inclusive, s); default windows: the whole
  episode (``"episode"``), and each channel's own ``"after_settling"`` window from its settling
  time to the end (None if it never settles).
- ``settling_time_s``: the first sample time after which |e| stays within the channel's band
  (:data:`DEFAULT_BANDS`, or the caller's) until the end of the episode; the first sample's time
  if it never leaves the band; None (JSON null) if the last sample is still outside, i.e. it
  never settles.
- ``overshoot``: the largest excursion past the reference in the direction of travel, >= 0
  (m or rad). The direction of travel is the sign of the reference's rate where it moves,
  carried over the stretches where it is constant (e.g. the clipped plateaus of task 2), and
  the sign of the initial error before it has moved (a set-point step). With a constant
  reference and zero initial error there is no direction: the overshoot is then max |e|.
- ``max_abs_error``: max |e| (m or rad).
- ``thruster_usage_n``: mean over steps of sum |F_applied| (N), :func:`thruster_usage`;
  ``thruster_command_usage_n`` the same for the commanded thrust.
- ``thruster_peak_n``: max over steps of sum |F_applied| (N), :func:`thruster_peak`.
- ``thruster_chatter_n``: mean over steps of sum_i |F_i(k) - F_i(k-1)| of the applied thrust
  (N per step; the first step counts from 0 thrust), :func:`thruster_chatter`.
- ``return``: sum of rewards.

:func:`episode_metrics` returns a plain dict of floats, ints, None and nested dicts, ready for
``json.dump``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uuvrl.rollout import EpisodeRecord

FloatArray = NDArray[np.float64]

DEFAULT_BANDS: dict[str, float] = {"z": 0.05, "phi": 0.05, "theta": 0.05, "psi": 0.05}
"""Settling bands per channel (m for depth, rad for angles) of every ``metrics.json``
(``uuvrl evaluate``, sweeps, campaigns; ``uuvrl pid`` unless ``--band-m``/``--band-rad``):
0.05 m (about 1 % of the paper's 4.8 m task-1 step) and 0.05 rad (about 3 degrees), the
strict reading of "settled" (docs/pid.md)."""
CLAIM_BANDS: dict[str, float] = {"z": 0.15, "phi": 0.05, "theta": 0.05}
"""Settling bands of the campaign report's settling table and claims: 0.15 m for depth (3 % of
the 4.8 m test step; the wider of the two bands docs/pid.md reports, since the PID keeps a
~0.1 m limit cycle that never enters the 0.05 m band), 0.05 rad for angles (as
:data:`DEFAULT_BANDS`)."""


def window_mask(t: FloatArray, window: tuple[float, float]) -> NDArray[np.bool_]:
    """Samples with ``t0 <= t <= t1`` (s)."""
    t0, t1 = window
    if not t0 <= t1:
        raise ValueError(f"metric window must have t0 <= t1, got {window}")
    return (t >= t0 - 1e-9) & (t <= t1 + 1e-9)


def mean_abs_error(t: FloatArray, error: FloatArray, window: tuple[float, float]) -> float | None:
    """Mean |error| over the samples in ``window``; None if the window holds no sample."""
    mask = window_mask(t, window)
    if not mask.any():
        return None
    return float(np.mean(np.abs(error[mask])))


def settling_time(t: FloatArray, error: FloatArray, band: float) -> float | None:
    """First time after which |error| stays <= ``band`` (m or rad, > 0); ``t[0]`` if always inside,
    None if never settles."""
    if not band > 0:
        raise ValueError(f"settling band must be > 0, got {band!r}")
    outside = np.abs(error) > band
    if not outside.any():
        return float(t[0])
    last = int(np.flatnonzero(outside)[-1])
    if last == len(t) - 1:
        return None
    return round(float(t[last + 1]), 9)  # drop float noise of accumulated k * dt


def channel_settling_time(record: EpisodeRecord, channel: str, band: float | None = None
                          ) -> float | None:
    """:func:`settling_time` of one referenced channel of a record (``band`` default:
    :data:`DEFAULT_BANDS`)."""
    try:
        j = record.reference_names.index(channel)
    except ValueError:
        raise KeyError(f"no referenced channel {channel!r}; channels are {list(record.reference_names)}"
                       ) from None
    return settling_time(record.t, record.errors()[:, j], DEFAULT_BANDS[channel] if band is None else band)


def thruster_usage(thrust_n: FloatArray) -> float:
    """Mean over steps of the summed absolute thrust, sum_i |F_i| (N), of a (T, n_thr) array;
    NaN for no step."""
    f = np.asarray(thrust_n, dtype=np.float64)
    if f.shape[0] == 0:
        return math.nan
    return float(np.mean(np.abs(f).sum(axis=1)))


def thruster_peak(thrust_n: FloatArray) -> float:
    """Max over steps of the summed absolute thrust, sum_i |F_i| (N), of a (T, n_thr) array; NaN
    for no step."""
    f = np.asarray(thrust_n, dtype=np.float64)
    if f.shape[0] == 0:
        return math.nan
    return float(np.max(np.abs(f).sum(axis=1)))


def thruster_chatter(thrust_n: FloatArray) -> float:
    """Mean over steps of sum_i |F_i(k) - F_i(k-1)| (N per step) of a (T, n_thr) array, the first
    step measured from zero thrust; NaN for no step."""
    f = np.asarray(thrust_n, dtype=np.float64)
    if f.shape[0] == 0:
        return math.nan
    return float(np.mean(np.abs(np.diff(f, axis=0, prepend=np.zeros((1, f.shape[1])))).sum(axis=1)))


def travel_direction(reference: FloatArray, error0: float) -> FloatArray:
    """Sign (+1/-1/0) of the direction of travel at each sample (see the module docstring)."""
    rate = np.sign(np.diff(reference, prepend=reference[:1]))
    # index of the last sample with a non-zero rate, carried forward over plateaus
    last = np.maximum.accumulate(np.where(rate != 0, np.arange(rate.size), -1))
    return np.where(last >= 0, rate[np.maximum(last, 0)], float(np.sign(error0)))


def overshoot(reference: FloatArray, error: FloatArray) -> float:
    """Largest excursion past the reference in the direction of travel (>= 0)."""
    direction = travel_direction(reference, float(error[0]))
    if not direction.any():
        return float(np.max(np.abs(error)))
    past = -direction * error  # > 0: the state is beyond the reference in the travel direction
    return float(max(0.0, np.max(past)))


def episode_metrics(
    record: EpisodeRecord,
    windows: Mapping[str, tuple[float, float]] | None = None,
    bands: Mapping[str, float] | None = None,
) -> dict[str, Any]:
    """Metrics of one episode as a JSON-ready dict (see the module docstring).

    ``windows``: extra named MAE windows ``{name: (t0_s, t1_s)}`` added to ``"episode"``;
    ``bands``: settling bands per channel name (m or rad) overriding :data:`DEFAULT_BANDS`.
    """
    band_of = {**DEFAULT_BANDS, **(bands or {})}
    t = record.t
    all_windows = {"episode": (float(t[0]), float(t[-1])), **(windows or {})}
    errors = record.errors()
    channels: dict[str, Any] = {}
    for j, name in enumerate(record.reference_names):
        if name not in band_of:
            raise KeyError(f"no settling band for channel {name!r}; give bands={{{name!r}: ...}}")
        e = errors[:, j]
        ts = settling_time(t, e, band_of[name])
        mae = {w: mean_abs_error(t, e, win) for w, win in all_windows.items()}
        mae["after_settling"] = None if ts is None else mean_abs_error(t, e, (ts, float(t[-1])))
        channels[name] = {
            "mae": mae,
            "settling_time_s": ts,
            "settling_band": float(band_of[name]),
            "overshoot": overshoot(record.references[:, j], e),
            "max_abs_error": float(np.max(np.abs(e))),
            "final_abs_error": float(abs(e[-1])),
        }
    n = record.n_steps
    usage = thruster_usage(record.thrust_applied_n)
    usage_cmd = thruster_usage(record.thrust_command_n)
    return {
        "label": record.label,
        "n_steps": n,
        "dt_s": record.dt,
        "duration_s": float(t[-1] - t[0]),
        "terminated": record.terminated,
        "truncated": record.truncated,
        "return": record.episode_return,
        "thruster_usage_n": usage,
        "thruster_command_usage_n": usage_cmd,
        "thruster_peak_n": thruster_peak(record.thrust_applied_n),
        "thruster_chatter_n": thruster_chatter(record.thrust_applied_n),
        "channels": channels,
        "windows": {k: [float(a), float(b)] for k, (a, b) in all_windows.items()},
    }

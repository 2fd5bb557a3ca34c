"""The benchmark's scores and the aggregates over them (rliable, Agarwal et al. 2021).

Definitions (one each, used by the leaderboard, the figures and the tests):

- **episode error** ``e = sum_c lambda_c MAE_c``: the mean absolute error of each tracked
  channel over the scenario's window (:func:`uuvrl.experiments.metrics.mean_abs_error`) weighted
  by the task-1 reward's lambda (eq. 27: 1.5 on depth in m, 5 on roll and pitch in rad), so one
  number per episode; task 2 tracks depth only. An episode that ended early (the attitude left
  the model's range) or has no window has no error: it scores :data:`FAIL_SCORE`.
- **normalised error** ``e / e_PID``: divided by the paper PID's mean error over its episodes
  on the same scenario (1: as good as the PID, lower is better), capped at :data:`FAIL_SCORE`
  so that a diverged run counts as a failure and not as an unbounded number.
- a controller's **score matrix** is (runs, scenarios): a run is one member (training seed)
  and one episode seed.
- **IQM**: the interquartile mean of all the matrix's entries (25 % trimmed from each end),
  with a 95 % stratified-bootstrap percentile interval (runs resampled within each scenario).
- **probability of improvement** over the PID: ``P(X < Y)`` for a run ``X`` of the controller
  and ``Y`` of the PID on the same scenario (ties count half), averaged over scenarios.
- **success rate**: the fraction of runs with a lower error than the PID's on the same scenario
  and episode seed (the same noise and current draws), averaged over scenarios.
- **performance profile**: the fraction of runs with normalised error <= tau, for each tau.

The IQM, the stratified bootstrap and its percentile intervals are shared with the campaign
report and live in :mod:`uuvrl.experiments.stats` (``iqm``, ``iqm_interval``, ``BOOTSTRAP_REPS``).
The probability of improvement is rliable's
(``rliable.metrics.probability_of_improvement``); rliable is an optional dependency (the
``stats`` extra) and :func:`require_rliable` says how to install it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uuvrl.experiments.stats import BOOTSTRAP_REPS, percentile_interval, stratified_resample

FloatArray = NDArray[np.float64]

CHANNEL_WEIGHTS: dict[str, float] = {"z": 1.5, "phi": 5.0, "theta": 5.0}
"""Weights of the channels' MAE in the episode error: eq. 27's lambda (per m, per rad)."""
FAIL_SCORE = 10.0
"""Normalised error of a run that failed (ended early, no window) and the cap of every other."""
ERROR_FLOOR = 1e-6
"""Smallest PID error divided by (a PID that tracks exactly would otherwise divide by zero)."""


def require_rliable() -> Any:
    """The ``rliable.metrics`` module, or an ImportError saying how to install it."""
    try:
        from rliable import metrics
    except ImportError:
        raise ImportError("uuvrl benchmark needs rliable: pip install 'uuvrl[stats]'") from None
    return metrics


def episode_error(mae: Mapping[str, float | None], terminated: bool) -> float:
    """The episode error (module docstring) from the window MAE per channel; NaN for a failure."""
    values = [(ch, v) for ch, v in mae.items() if v is not None and math.isfinite(v)]
    if terminated or len(values) < len(mae):
        return math.nan
    return float(sum(CHANNEL_WEIGHTS.get(ch, 1.0) * float(v) for ch, v in values))


def normalise(errors: ArrayLike, pid_error: float) -> FloatArray:
    """Normalised errors (module docstring): NaN (failure) and large values become FAIL_SCORE."""
    e = np.asarray(errors, dtype=np.float64) / max(pid_error, ERROR_FLOOR)
    return np.where(np.isfinite(e), np.minimum(e, FAIL_SCORE), FAIL_SCORE)


def improvement_probability(scores: ArrayLike, baseline: ArrayLike) -> float:
    """P(a run of ``scores`` has a lower error than one of ``baseline``), ties half, averaged over
    scenarios (matrices (runs, scenarios); run counts may differ): rliable's
    ``probability_of_improvement`` on the negated errors (it counts P(X > Y))."""
    x, y = np.asarray(scores, dtype=np.float64), np.asarray(baseline, dtype=np.float64)
    return float(require_rliable().probability_of_improvement(-x, -y))


def _pairwise_lower(x: FloatArray, y: FloatArray) -> FloatArray:
    """P(X < Y) + P(X = Y) / 2 per scenario and resample: x (reps, n, m), y (reps, k, m) -> (reps,)."""
    diff = x[:, :, None, :] - y[:, None, :, :]
    per_task = np.mean((diff < 0) + 0.5 * (diff == 0), axis=(1, 2))
    return np.asarray(np.mean(per_task, axis=1))


def improvement_interval(scores: ArrayLike, baseline: ArrayLike, reps: int = BOOTSTRAP_REPS,
                         seed: int = 0) -> tuple[float, float, float]:
    """(P, low, high): :func:`improvement_probability` and its 95 % stratified-bootstrap interval
    (both sets of runs resampled independently within each scenario)."""
    x, y = np.asarray(scores, dtype=np.float64), np.asarray(baseline, dtype=np.float64)
    rng = np.random.default_rng(seed)
    chunks = []
    for start in range(0, reps, 200):  # bounded memory: (200, n, k, m) at a time
        r = min(200, reps - start)
        chunks.append(_pairwise_lower(stratified_resample(x, r, rng), stratified_resample(y, r, rng)))
    return (improvement_probability(x, y), *percentile_interval(np.concatenate(chunks)))


def success_rate(scores: ArrayLike, baseline: ArrayLike) -> float:
    """Fraction of runs better than the PID's run of the same episode seed, averaged over
    scenarios: ``scores`` (members x seeds, scenarios) in member-then-seed order, ``baseline``
    (seeds, scenarios)."""
    x, y = np.asarray(scores, dtype=np.float64), np.asarray(baseline, dtype=np.float64)
    if x.shape[0] % y.shape[0]:
        raise ValueError(f"success_rate: {x.shape[0]} runs are not members x {y.shape[0]} seeds")
    paired = np.tile(y, (x.shape[0] // y.shape[0], 1))
    return float(np.mean(np.mean(x < paired, axis=0)))


def performance_profile(scores: ArrayLike, taus: Sequence[float]) -> FloatArray:
    """Fraction of all runs with normalised error <= tau, one per tau (rliable's score
    distribution, read for an error)."""
    x = np.asarray(scores, dtype=np.float64).ravel()
    return np.array([np.mean(x <= t) for t in taus])


PROFILE_TAUS: tuple[float, ...] = tuple(float(t) for t in np.round(np.linspace(0.0, 3.0, 61), 3))
"""Thresholds of the performance profile (normalised error)."""

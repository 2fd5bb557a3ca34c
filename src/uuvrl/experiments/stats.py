"""Statistics over seeds: IQM with bootstrap intervals, t-intervals, block means, convergence
speed, reductions, tests.

- :func:`iqm`: the interquartile mean, the mean of the middle half of the values (25 % trimmed
  from each end, ``scipy.stats.trim_mean``; rliable's ``aggregate_iqm``, Agarwal et al. 2021).
  With 5 seeds it is the mean of the middle 3, so up to one diverged seed at each end does not
  move it.
- :func:`iqm_interval`: the IQM of a (runs, scenarios) matrix with a 95 % stratified-bootstrap
  percentile interval: runs resampled with replacement within each scenario (column),
  :data:`BOOTSTRAP_REPS` times, seeded (rliable's ``get_interval_estimates``, done in numpy:
  ``rliable.library`` needs ``arch``, which does not import under pandas 3). One scenario is
  the plain bootstrap over seeds. :func:`seed_iqm` is the same for one list of per-seed values,
  returned as an :class:`IQMInterval` that keeps the values.
- :func:`curve_iqm`: the IQM and its bootstrap interval per episode over several curves.
- :func:`t_interval`: mean and two-sided Student-t interval of a sample (n seeds, n - 1 degrees
  of freedom); a single value has no interval (NaN half-width). Kept where a mean is set beside
  a mean the paper reports.
- :func:`curve_interval`: the same per episode over several curves (n_seeds, T).
- :func:`block_means`: mean of a per-episode series over consecutive blocks (Table 3: 30
  episodes, Table 4: 20).
- :func:`convergence_episode`: episodes until the smoothed training reward first reaches
  ``fraction`` (0.9) of the way from its first level (mean of the first ``window`` episodes)
  to its final level (mean of the last ``window`` episodes); smoothing is a trailing moving
  average over ``window`` episodes (expanding over the first ones).
- :func:`reduction`: ``1 - err / err_ref`` (the paper's "reduced by 75 %").
- :func:`welch_test`: Welch's unequal-variance t-test between two samples (two-sided p).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

BOOTSTRAP_REPS = 2000
"""Bootstrap resamples for the intervals (rliable's default is 50000; 2000 keep the CLI quick)."""


def iqm(scores: ArrayLike) -> float:
    """The interquartile mean of every entry of ``scores`` (rliable's ``aggregate_iqm``)."""
    from scipy.stats import trim_mean

    return float(trim_mean(np.asarray(scores, dtype=np.float64), 0.25, axis=None))


def stratified_resample(x: FloatArray, reps: int, rng: np.random.Generator) -> FloatArray:
    """``reps`` stratified resamples (reps, runs, scenarios) of ``x`` (runs, scenarios): runs
    drawn with replacement within each scenario (column)."""
    n, m = x.shape
    idx = rng.integers(0, n, size=(reps, n, m))
    return x[idx, np.arange(m)[None, None, :]]


def percentile_interval(values: ArrayLike, level: float = 0.95) -> tuple[float, float]:
    """The central ``level`` percentile interval of bootstrap statistics ``values``."""
    a = (1.0 - level) / 2
    lo, hi = np.quantile(np.asarray(values, dtype=np.float64), [a, 1.0 - a])
    return float(lo), float(hi)


def iqm_interval(scores: ArrayLike, reps: int = BOOTSTRAP_REPS, seed: int = 0,
                 ) -> tuple[float, float, float]:
    """(IQM, low, high): the IQM of a (runs, scenarios) matrix and its 95 % stratified-bootstrap
    percentile interval (module docstring)."""
    from scipy.stats import trim_mean

    x = np.asarray(scores, dtype=np.float64)
    if x.ndim == 1:
        x = x[:, None]
    boot = stratified_resample(x, reps, np.random.default_rng(seed)).reshape(reps, -1)
    return (iqm(x), *percentile_interval(trim_mean(boot, 0.25, axis=1)))


@dataclass(frozen=True)
class IQMInterval:
    """IQM of per-seed ``values`` with its 95 % bootstrap percentile interval [low, high]."""

    iqm: float
    low: float
    high: float
    values: tuple[float, ...]
    """The finite per-seed values it was computed from, in seed order."""

    @property
    def n(self) -> int:
        return len(self.values)

    def fmt(self, digits: int = 3, scale: float = 1.0, unit: str = "") -> str:
        """``iqm [low, high]`` (``iqm`` alone for one value), e.g. ``0.12 [0.1, 0.4] m``."""
        if self.n == 0:
            return "n/a"
        u = f" {unit}" if unit else ""
        if self.n == 1:
            return f"{self.iqm * scale:.{digits}g}{u} (n=1)"
        return (f"{self.iqm * scale:.{digits}g} [{self.low * scale:.{digits}g}, "
                f"{self.high * scale:.{digits}g}]{u}")

    def to_dict(self) -> dict[str, Any]:
        return {"iqm": self.iqm, "low": self.low, "high": self.high, "n": self.n,
                "values": list(self.values)}


def seed_iqm(values: ArrayLike, reps: int = BOOTSTRAP_REPS, seed: int = 0) -> IQMInterval:
    """:func:`iqm_interval` of the finite entries of per-seed ``values`` (NaN for none; a single
    value has no interval)."""
    x = np.asarray(values, dtype=np.float64).ravel()
    x = x[np.isfinite(x)]
    kept = tuple(float(v) for v in x)
    if x.size == 0:
        return IQMInterval(math.nan, math.nan, math.nan, kept)
    if x.size == 1:
        return IQMInterval(kept[0], math.nan, math.nan, kept)
    return IQMInterval(*iqm_interval(x, reps, seed), kept)


def curve_iqm(curves: Sequence[ArrayLike], reps: int = BOOTSTRAP_REPS, seed: int = 0
              ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Per-episode IQM, low and high over curves cut to the shortest: three arrays (T,); the
    interval resamples whole curves (seeds), the same draws for every episode."""
    from scipy.stats import trim_mean

    if not curves:
        raise ValueError("curve_iqm needs at least one curve")
    n_t = min(len(np.asarray(c)) for c in curves)
    y = np.stack([np.asarray(c, dtype=np.float64)[:n_t] for c in curves])
    mid = trim_mean(y, 0.25, axis=0)
    if len(curves) < 2:
        return mid, np.full(n_t, np.nan), np.full(n_t, np.nan)
    idx = np.random.default_rng(seed).integers(0, len(curves), size=(reps, len(curves)))
    boot = trim_mean(y[idx], 0.25, axis=1)  # (reps, T)
    lo, hi = np.quantile(boot, [0.025, 0.975], axis=0)
    return mid, lo, hi


@dataclass(frozen=True)
class Interval:
    """Mean of ``n`` values with a two-sided ``confidence`` Student-t interval [low, high]."""

    mean: float
    low: float
    high: float
    n: int
    confidence: float = 0.95

    @property
    def half_width(self) -> float:
        return (self.high - self.low) / 2

    def contains(self, value: float) -> bool:
        return self.low <= value <= self.high

    def fmt(self, digits: int = 3, scale: float = 1.0, unit: str = "") -> str:
        """``mean ± half`` (``mean`` alone for one value), e.g. ``0.123 ± 0.045 m``."""
        if math.isnan(self.mean):
            return "n/a"
        u = f" {unit}" if unit else ""
        m = self.mean * scale
        if self.n < 2 or math.isnan(self.half_width):
            return f"{m:.{digits}g}{u} (n=1)"
        return f"{m:.{digits}g} ± {self.half_width * scale:.{digits - 1 if digits > 1 else 1}g}{u}"

    def to_dict(self) -> dict[str, float | int]:
        return {"mean": self.mean, "low": self.low, "high": self.high, "n": self.n,
                "confidence": self.confidence}


def t_interval(values: ArrayLike, confidence: float = 0.95) -> Interval:
    """Mean and t-interval of the finite entries of ``values`` (NaN interval for n < 2)."""
    from scipy import stats

    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    x = np.asarray(values, dtype=np.float64).ravel()
    x = x[np.isfinite(x)]
    n = int(x.size)
    if n == 0:
        return Interval(math.nan, math.nan, math.nan, 0, confidence)
    mean = float(np.mean(x))
    if n == 1:
        return Interval(mean, math.nan, math.nan, 1, confidence)
    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1) * np.std(x, ddof=1) / math.sqrt(n))
    return Interval(mean, mean - half, mean + half, n, confidence)


def curve_interval(curves: Sequence[ArrayLike], confidence: float = 0.95
                   ) -> tuple[FloatArray, FloatArray]:
    """Per-episode mean and t half-width over curves cut to the shortest: two arrays (T,)."""
    from scipy import stats

    if not curves:
        raise ValueError("curve_interval needs at least one curve")
    n_t = min(len(np.asarray(c)) for c in curves)
    y = np.stack([np.asarray(c, dtype=np.float64)[:n_t] for c in curves])
    mean = np.mean(y, axis=0)
    if len(curves) < 2:
        return mean, np.full(n_t, np.nan)
    t = stats.t.ppf(0.5 + confidence / 2, len(curves) - 1)
    return mean, t * np.std(y, axis=0, ddof=1) / math.sqrt(len(curves))


def block_means(series: ArrayLike, block: int) -> FloatArray:
    """Means over consecutive blocks of ``block`` entries (a last partial block is dropped)."""
    if block < 1:
        raise ValueError(f"block must be >= 1, got {block}")
    y = np.asarray(series, dtype=np.float64)
    n = y.size // block
    return y[: n * block].reshape(n, block).mean(axis=1) if n else np.zeros(0)


def smooth(series: ArrayLike, window: int) -> FloatArray:
    """Trailing moving average over ``window`` entries (expanding over the first ones)."""
    if window < 1:
        raise ValueError(f"smoothing window must be >= 1, got {window}")
    y = np.asarray(series, dtype=np.float64)
    c = np.concatenate([[0.0], np.cumsum(y)])
    k = np.arange(1, y.size + 1)
    lo = np.maximum(k - window, 0)
    return (c[k] - c[lo]) / (k - lo)


def convergence_episode(rewards: ArrayLike, fraction: float = 0.9, window: int = 10) -> int | None:
    """1-based episode at which the smoothed reward first reaches ``fraction`` of the way from
    its first to its final level (see the module docstring); 1 if the levels are equal; None if
    the curve is shorter than ``window``."""
    if not 0 < fraction <= 1:
        raise ValueError(f"convergence fraction must be in (0, 1], got {fraction}")
    y = np.asarray(rewards, dtype=np.float64)
    if y.size < window or y.size == 0:
        return None
    first, final = float(np.mean(y[:window])), float(np.mean(y[-window:]))
    if math.isclose(first, final, rel_tol=1e-12, abs_tol=1e-12):
        return 1
    level = first + fraction * (final - first)
    s = smooth(y, window)
    reached = s >= level if final > first else s <= level
    return int(np.flatnonzero(reached)[0]) + 1  # the final window reaches it, so there is one


def reduction(error: float, reference: float) -> float:
    """``1 - error / reference``: 0.75 means 75 % less error than the reference (NaN if the
    reference is 0)."""
    return 1.0 - error / reference if reference != 0 else math.nan


def welch_test(a: ArrayLike, b: ArrayLike) -> float:
    """Two-sided p-value of Welch's t-test that ``a`` and ``b`` have equal means (NaN if either
    sample has fewer than 2 values)."""
    from scipy import stats

    x = np.asarray(a, dtype=np.float64)
    y = np.asarray(b, dtype=np.float64)
    if x.size < 2 or y.size < 2:
        return math.nan
    return float(stats.ttest_ind(x, y, equal_var=False).pvalue)

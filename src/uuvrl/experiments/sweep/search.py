"""Random search: a grid's ``search`` section sampled into points, and the ranking of the trials.

``search: {space: {field: {loguniform: [lo, hi]} | {choice: [...]} | {uniform: [lo, hi]} |
{randint: [lo, hi]}}, samples: N, seed: S, metric: COLUMN, mode: max|min}``. The points are
sampled here with numpy (the local backend runs them as ordinary runs); the Ray backend samples
the same space with Ray Tune (:mod:`.backends.ray_tune`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from uuvrl.experiments.sweep.spec import GridError

SEARCH_KEYS = ("space", "samples", "seed", "metric", "mode")
"""Keys a ``search`` section may hold."""
DISTRIBUTIONS = ("choice", "uniform", "loguniform", "randint")
"""Distributions a ``search.space`` field may name."""
MAX_SAMPLES = 10_000
"""Most trials a search may sample."""


def sample_search(search: Any, src: str) -> list[list[tuple[str, Any]]]:
    """N sampled points of a ``search`` section (reproducible from its ``seed``), each an ordered
    list of (field, value) led by ``("trial", i)``; every key and distribution is validated."""
    if not isinstance(search, Mapping) or set(search) - set(SEARCH_KEYS):
        raise GridError(f"{src}: 'search' must be a mapping with keys from {list(SEARCH_KEYS)}")
    space = search.get("space")
    if not isinstance(space, Mapping) or not space:
        raise GridError(f"{src}: search.space must map fields to a distribution "
                        f"({', '.join(DISTRIBUTIONS)})")
    n = search.get("samples", 8)
    if not isinstance(n, int) or isinstance(n, bool) or not 1 <= n <= MAX_SAMPLES:
        raise GridError(f"{src}: search.samples must be an integer in 1..{MAX_SAMPLES}, got {n!r}")
    seed = search.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or not 0 <= seed < 2**32:
        raise GridError(f"{src}: search.seed must be an integer in 0..2^32-1, got {seed!r}")
    if search.get("mode", "max") not in ("max", "min"):
        raise GridError(f"{src}: search.mode must be 'max' or 'min', got {search.get('mode')!r}")
    rng = np.random.default_rng(seed)
    draws: dict[str, list[Any]] = {}
    for key, dist in space.items():
        if not isinstance(dist, Mapping) or len(dist) != 1 or next(iter(dist)) not in DISTRIBUTIONS:
            raise GridError(f"{src}: search.space.{key} must be one of {{choice: [...]}}, "
                            f"{{uniform: [lo, hi]}}, {{loguniform: [lo, hi]}}, {{randint: [lo, hi]}}; "
                            f"got {dist!r}")
        kind, arg = next(iter(dist.items()))
        if not isinstance(arg, list) or not arg:
            raise GridError(f"{src}: search.space.{key}.{kind} needs a non-empty list, got {arg!r}")
        if kind == "choice":
            draws[key] = [arg[int(i)] for i in rng.integers(0, len(arg), n)]
            continue
        if len(arg) != 2 or not all(isinstance(a, (int, float)) and not isinstance(a, bool)
                                    and math.isfinite(a) for a in arg) or not arg[0] < arg[1]:
            raise GridError(f"{src}: search.space.{key}.{kind} needs finite [lo, hi] with lo < hi, "
                            f"got {arg!r}")
        lo, hi = float(arg[0]), float(arg[1])
        if kind == "uniform":
            draws[key] = [float(f"{v:.4g}") for v in rng.uniform(lo, hi, n)]
        elif kind == "loguniform":
            if lo <= 0:
                raise GridError(f"{src}: search.space.{key}.loguniform needs lo > 0, got {lo}")
            draws[key] = [float(f"{v:.4g}") for v in np.exp(rng.uniform(math.log(lo), math.log(hi), n))]
        else:
            draws[key] = [int(v) for v in rng.integers(int(lo), int(hi) + 1, n)]
    return [[("trial", i)] + [(k, draws[k][i]) for k in space] for i in range(n)]


def search_table(rows: Sequence[Mapping[str, Any]], metric: str, mode: str = "max"
                 ) -> list[dict[str, Any]]:
    """Objective ``metric`` (a results.csv column) averaged over seeds for each trial, best first."""
    by: dict[Any, list[Mapping[str, Any]]] = {}
    for r in rows:
        if r.get("kind") == "train" and r.get("status") == "ok" and "trial" in r:
            by.setdefault(r["trial"], []).append(r)
    out = []
    for trial, rs in by.items():
        vals = [float(r[metric]) for r in rs if r.get(metric) not in (None, "")]
        if not vals:
            raise KeyError(f"search metric {metric!r} is not a column of the results "
                           f"(columns: {sorted(rs[0])})")
        point = {k: v for k, v in rs[0].items() if k.startswith(("env.", "algo.", "train."))
                 and k != "train.seed"}
        out.append({"trial": trial, "objective": sum(vals) / len(vals), "n_seeds": len(vals),
                    "seeds": sorted({int(r["seed"]) for r in rs if r.get("seed") is not None}), **point})
    out.sort(key=lambda d: d["objective"], reverse=(mode == "max"))
    return out

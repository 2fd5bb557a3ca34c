"""One call for the whole benchmark: plan, run what is not stored yet, aggregate, write."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uuvrl.experiments.benchmark import leaderboard as lb
from uuvrl.experiments.benchmark.runner import (
    BASELINE,
    BenchController,
    expand_controller,
    plan,
    read_units,
    run_units,
)
from uuvrl.experiments.benchmark.scores import require_rliable
from uuvrl.experiments.benchmark.suite import load_suite
from uuvrl.experiments.stats import BOOTSTRAP_REPS


@dataclass(frozen=True)
class BenchmarkRun:
    """What a benchmark did: units run and skipped (already stored), its table and its files."""

    ran: int
    skipped: int
    seconds: float
    board: list[dict[str, Any]]
    files: list[Path]


def run_benchmark(controllers: Sequence[str], out: Path, suite: str | Path = "robustness",
                  groups: Sequence[str] = (), match: str | None = None, seeds: int = 5, jobs: int = 2,
                  reps: int = BOOTSTRAP_REPS,
                  progress: Callable[[Iterable[Any], int], Iterable[Any]] | None = None) -> BenchmarkRun:
    """Run ``controllers`` (the PID always, as the reference) over the suite into ``out``."""
    require_rliable()
    if seeds < 1:
        raise ValueError(f"--seeds must be >= 1, got {seeds}")
    entries = load_suite(suite, groups, match)
    specs = [BASELINE, *[c for c in controllers if c != BASELINE]]
    ctrls: list[BenchController] = [expand_controller(s) for s in specs]
    keys = [c.key for c in ctrls]
    if len(set(keys)) != len(keys):
        raise ValueError(f"--controller: two controllers share a name {keys}")
    t0 = time.perf_counter()
    todo, done = plan(ctrls, entries, out, seeds)
    run_units(todo, seeds, jobs, progress)
    units = read_units(out, ctrls, entries, seeds)
    results = lb.collect(units, entries)
    board = lb.leaderboard(results, ctrls, entries, reps)
    files = lb.write_outputs(out, results, board, ctrls, entries, seeds, str(suite))
    return BenchmarkRun(len(todo), len(done), time.perf_counter() - t0, board, files)

"""The backend protocol, and what backends share: the skip rule, units of work, the driver, Ray.

A *unit* is a list of :class:`~uuvrl.experiments.sweep.spec.RunSpec` s that run in one process:
one run, or a seed batch (runs that differ only in consecutive ``train.seed``, trained together
by :func:`~uuvrl.experiments.sweep.runner.run_seed_batch`). :func:`run_specs` is the one driver:
it takes out the runs already complete, groups the others into units
(:func:`~uuvrl.experiments.sweep.runner.seed_batches`), hands the units to a
:class:`SweepBackend` and returns one result per spec, in spec order. A backend only schedules.
:func:`import_ray` and :func:`ensure_ray` start the Ray session of the ``ray`` backend and of
Ray Tune's search (:mod:`.ray_tune`).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from uuvrl.experiments.sweep.progress import Progress
from uuvrl.experiments.sweep.runner import completed_result, failed_result, seed_batches
from uuvrl.experiments.sweep.spec import RunSpec

SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1",
                     "OPENBLAS_NUM_THREADS": "1"}
"""Environment of every worker process: one thread each, so N workers use N cores."""

Runner = Callable[[RunSpec, str], dict[str, Any]]
"""Runs a unit of one spec into a sweep folder and returns its result (``run_safely``; tests fake it)."""
BatchRunner = Callable[[list[dict[str, Any]], str], list[dict[str, Any]]]
"""Runs a seed batch, given as its specs' ``to_dict`` data, into a sweep folder and returns a result
per spec (``run_batch_safely``)."""


@dataclass(frozen=True)
class BackendOptions:
    """What the command line sets for any backend; each backend reads the fields it uses."""

    workers: int | None = None
    """Units at once: local processes (default: the cores), or the CPUs of a local Ray."""
    address: str | None = None
    """Ray cluster address (``auto``, ``ray://HOST:10001``); None: start a local Ray."""
    cpus_per_run: float = 1.0
    """CPUs a Ray task (one unit) asks for."""


class SweepBackend(Protocol):
    """Schedules units of work; the runner does the work, :func:`run_specs` the rest."""

    name: str
    """The registry key (``--backend NAME``), recorded in ``summary.json``."""

    def run(self, units: Sequence[Sequence[RunSpec]], out_dir: Path,
            progress: Progress) -> list[dict[str, Any]]:
        """Run every unit into ``out_dir`` and return one result per spec, in any order.

        A unit of one spec runs with ``run_safely(spec, out_dir)``, a longer one with
        ``run_batch_safely(specs, out_dir)``, each in one process. A failed run is a ``failed``
        result (:func:`~uuvrl.experiments.sweep.runner.failed_result`), never an exception. Set
        ``progress.workers`` to the units run at once and report each result with
        ``progress.update(result, running=...)``."""
        ...


@runtime_checkable
class SearchBackend(SweepBackend, Protocol):
    """A backend with its own search engine for a grid's ``search`` section (the Ray backend:
    Ray Tune); a backend without one runs the points sampled by ``sample_search``."""

    def search(self, grid: Mapping[str, Any], root: Path, out_dir: Path, src: str) -> dict[str, Any]:
        """Search the grid's space into ``out_dir``; returns ``{"trials": [...], "results": [...]}``,
        best trial first, having written ``results.csv``, ``summary.json`` and ``search.json``."""
        ...


def default_workers() -> int:
    """Cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def import_ray() -> Any:
    """The ``ray`` module, or an error saying how to install it."""
    try:
        import ray
    except ImportError:
        raise RuntimeError("the Ray backend needs Ray: pip install 'uuvrl[ray]'") from None
    return ray


def ensure_ray(ray: Any, address: str | None, num_cpus: int | None) -> bool:
    """Connect to ``address`` or start a local Ray with ``num_cpus`` (default: the cores) unless
    Ray is already initialised; True when this call started it (the caller shuts it down)."""
    if ray.is_initialized():
        return False
    kw: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
    if address:
        kw["address"] = address
    else:
        kw["num_cpus"] = num_cpus or default_workers()
    ray.init(**kw)
    return True


def unit_call(unit: Sequence[RunSpec], runner: Runner, batch_runner: BatchRunner
              ) -> tuple[Callable[[Any, str], Any], Any]:
    """The function that runs ``unit`` and its first argument: ``runner`` and the spec for one
    run, ``batch_runner`` and the specs' data for a seed batch (the second argument: the folder)."""
    if len(unit) == 1:
        return runner, unit[0]
    return batch_runner, [s.to_dict() for s in unit]


def unit_name(unit: Sequence[RunSpec]) -> str:
    """A unit's name in schedulers' listings: its first run id, ``+N`` for a batch's other seeds."""
    return unit[0].run_id + (f"+{len(unit) - 1}" if len(unit) > 1 else "")


def as_results(value: dict[str, Any] | list[dict[str, Any]]) -> list[dict[str, Any]]:
    """A runner's return (one result) or a batch runner's (a list) as a list."""
    return value if isinstance(value, list) else [value]


def unit_failed(unit: Sequence[RunSpec], err: BaseException) -> list[dict[str, Any]]:
    """``failed`` results for each run of a unit whose process or task raised ``err``."""
    message = f"{type(err).__name__}: {err}".splitlines()[0]
    return [failed_result(spec, message) for spec in unit]


def split_completed(
    specs: Sequence[RunSpec], out: str | Path, prog: Any
) -> tuple[dict[str, dict[str, Any]], list[RunSpec]]:
    """Results of the runs already complete in ``out`` (marked ``skipped``, reported to ``prog``)
    and the runs still to do, in order: the skip rule every backend shares."""
    results: dict[str, dict[str, Any]] = {}
    todo: list[RunSpec] = []
    for spec in specs:
        done = completed_result(spec, out)
        if done is None:
            todo.append(spec)
            continue
        done["skipped"] = True
        results[spec.run_id] = done
        prog.update(done)
    return results, todo


def run_specs(backend: SweepBackend, specs: Sequence[RunSpec], out_dir: str | Path,
              progress: Progress) -> list[dict[str, Any]]:
    """Run ``specs`` into ``out_dir`` on ``backend``: completed runs are skipped without starting
    anything, the others go to the backend as units (seed batches together); one result per
    spec, in spec order."""
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    results, todo = split_completed(specs, out_dir, progress)
    units = seed_batches(todo)
    if units:
        for res in backend.run(units, Path(out_dir), progress):
            results[res["run_id"]] = res
    for spec in todo:
        if spec.run_id not in results:  # a backend's bug, reported as the run's failure
            results[spec.run_id] = failed_result(spec, f"the {backend.name} backend returned no result")
    return [results[s.run_id] for s in specs]

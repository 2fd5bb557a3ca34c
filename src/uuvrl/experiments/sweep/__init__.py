"""Experiment sweeps: a grid (or list) over config fields, seeds and scenarios -> runs -> one table.

A *grid file* (YAML, see ``configs/sweeps/`` and docs/experiments.md) names a base training
config, fixed overrides, the axes to vary and the evaluation scenarios::

    base: ../paper/task1-td3.yaml      # a training config (relative to the grid file)
    set: {train.episodes: 20}          # fixed dotted overrides for every run
    grid:                              # cartesian product over any config field (or `base`)
      algo.actor_lr: [0.001, 0.0003]
      algo.batch_size: [64, 100]
    runs:                              # and/or an explicit list of points (each a mapping)
      - {algo.tau: 0.01}
    seeds: 3                           # train.seed 0..2 (or a list)
    scenarios: [task1-normal, task1-current]   # each run is evaluated on those of its task
    evaluation: {episodes: 1, seed: 0}
    baselines: [pid]                   # controllers evaluated once per task (no training)
    search: {...}                      # optional: sampled points instead of a grid

The modules, in the order of the data:

- :mod:`.spec`: :class:`RunSpec` (one run), its fingerprint, run ids, baseline runs;
- :mod:`.grid`: :func:`expand_grid` / :func:`load_grid` (every config validated up front);
- :mod:`.search`: :func:`sample_search` (random search points) and :func:`search_table`;
- :mod:`.runner`: :func:`run_one`, the only worker (train, resuming a checkpoint, evaluate,
  ``result.json`` last), seed batches (:func:`seed_batches`, :func:`run_seed_batch`), the
  skip rule (:func:`completed_result`) and the ``*_safely`` wrappers;
- :mod:`.backends`: the :class:`SweepBackend` protocol and the registry :data:`BACKENDS`
  (``local``: a spawn process pool; ``ray``: Ray tasks, Ray Tune for a search); each runs
  *units* (one run or one seed batch) and only schedules;
- :mod:`.progress`: the whole-sweep :class:`Progress` line and ``progress.json``;
- :mod:`.results`: ``results.csv`` and ``summary.json``, the same for every backend;
- :mod:`.driver`: :func:`run_sweep`, all of it for one folder.

This package re-exports the names callers use, so ``from uuvrl.experiments.sweep import X`` works.
"""

from __future__ import annotations

from uuvrl.experiments.sweep.backends import (
    BACKENDS,
    BackendFactory,
    BackendOptions,
    LocalBackend,
    RayBackend,
    SearchBackend,
    SweepBackend,
    default_workers,
    get_backend,
    run_local,
    run_ray,
    run_specs,
    run_tune_search,
    split_completed,
)
from uuvrl.experiments.sweep.backends.base import SINGLE_THREAD_ENV, BatchRunner, Runner
from uuvrl.experiments.sweep.backends.local import single_thread_env
from uuvrl.experiments.sweep.driver import run_sweep
from uuvrl.experiments.sweep.grid import GRID_KEYS, expand_grid, load_grid
from uuvrl.experiments.sweep.progress import Progress
from uuvrl.experiments.sweep.results import (
    BASE_COLUMNS,
    collect_results,
    keeps_earlier_results,
    machine_info,
    read_rows_csv,
    result_rows,
    write_rows_csv,
    write_summary,
)
from uuvrl.experiments.sweep.runner import (
    RESULT_FILE,
    RUNS_DIR,
    completed_result,
    failed_result,
    read_json,
    record_failure,
    run_batch_safely,
    run_dir_of,
    run_one,
    run_safely,
    run_seed_batch,
    same_fingerprint,
    seed_batches,
)
from uuvrl.experiments.sweep.search import DISTRIBUTIONS, SEARCH_KEYS, sample_search, search_table
from uuvrl.experiments.sweep.spec import (
    SCENARIO_TASK,
    SWEEP_FIXED,
    GridError,
    RunSpec,
    baseline_spec,
    run_id_for,
    set_values,
)
from uuvrl.io import write_json  # callers that write a sweep's JSON files import it from here

__all__ = [
    "BACKENDS", "BASE_COLUMNS", "DISTRIBUTIONS", "GRID_KEYS", "RESULT_FILE", "RUNS_DIR",
    "SCENARIO_TASK", "SEARCH_KEYS", "SINGLE_THREAD_ENV", "SWEEP_FIXED", "BackendFactory",
    "BackendOptions", "BatchRunner", "GridError", "LocalBackend", "Progress", "RayBackend",
    "RunSpec", "Runner", "SearchBackend", "SweepBackend", "baseline_spec", "collect_results",
    "completed_result", "default_workers", "expand_grid", "failed_result", "get_backend",
    "keeps_earlier_results", "load_grid", "machine_info", "read_json", "read_rows_csv",
    "record_failure", "result_rows",
    "run_batch_safely", "run_dir_of", "run_id_for", "run_local", "run_one", "run_ray",
    "run_safely", "run_seed_batch", "run_specs", "run_sweep", "run_tune_search",
    "same_fingerprint", "sample_search", "search_table", "seed_batches", "set_values",
    "single_thread_env", "split_completed", "write_json", "write_rows_csv", "write_summary",
]

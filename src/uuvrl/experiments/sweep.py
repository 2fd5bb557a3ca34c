"""Experiment sweeps: a grid (or list) over config fields, seeds and scenarios -> runs -> one table.

A *grid file* (YAML, see ``configs/sweeps/``) names a base training config, fixed overrides, the
axes to vary and the evaluation scenarios::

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
    search: {...}                      # optional: sampled points instead of a grid (below)

:func:`expand_grid` turns it into :class:`RunSpec` s (every config validated up front; errors
name the entry and the key). :func:`run_one` is the only worker: train into
``OUT/runs/RUN_ID`` (resuming from ``checkpoint.safetensors`` when there is one) and evaluate on
the run's scenarios, writing ``result.json`` last, atomically; a run whose ``result.json`` matches
its spec is skipped. Backends only schedule it: :func:`run_local` (a spawn process pool, one
thread per worker) and :func:`run_ray` (one Ray task per run). :func:`write_summary` writes
``results.csv`` (one row per run and scenario, every config field a column) and ``summary.json``
(counts, failures with their errors), the same for every backend.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import itertools
import json
import math
import os
import platform
import re
import shutil
import socket
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from uuvrl.io import atomic_write_text, write_json
from uuvrl.tasks.ids import TASK_SPECS

RESULT_FILE = "result.json"
"""Written last by :func:`run_one`: its presence (status ok, same fingerprint) marks a run done."""
RUNS_DIR = "runs"
GRID_KEYS = ("name", "base", "set", "grid", "runs", "seeds", "scenarios", "evaluation", "baselines",
             "search", "workers")
"""Top-level keys a grid file may hold."""
SCENARIO_TASK = {t.key: t.name for t in TASK_SPECS}
"""Config task key -> the scenarios' task name (from :mod:`uuvrl.tasks.ids`)."""
"""Training config ``env.task`` -> the scenario task it is evaluated on."""
SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1",
                     "OPENBLAS_NUM_THREADS": "1"}
"""Environment of every worker process: one thread each, so N workers use N cores."""
SWEEP_FIXED = {"train.progress_bar": False}
"""Overrides every sweep run gets (a progress bar per worker would garble the terminal)."""


class GridError(ValueError):
    """A grid file or run list is invalid; the message names the entry, the key and what is allowed."""


# ---- run specs ------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunSpec:
    """One unit of work: train a config (``kind="train"``) or take a fixed controller
    (``kind="evaluate"``, e.g. ``pid``), then evaluate it on ``scenarios``."""

    run_id: str
    """Folder name under ``OUT/runs``; unique in a sweep, stable when the grid grows."""
    kind: str = "train"
    base: str | None = None
    """Training config file (absolute path); None = the config defaults."""
    overrides: tuple[tuple[str, Any], ...] = ()
    """Dotted config keys and values applied to ``base`` in order."""
    scenarios: tuple[str, ...] = ()
    """Scenario names or files to evaluate on."""
    eval_episodes: int = 1
    eval_seed: int = 0
    controller: str = ""
    """``kind="evaluate"``: the controller spec (``pid``, an ``.onnx`` file, a run folder)."""
    task: str = ""
    """Training task (``task1``/``task2``)."""
    params: tuple[tuple[str, Any], ...] = ()
    """The varied values that define this run (grid axes, seed), for tables and plots."""
    label: str = ""
    """Controller label in tables and figures (default: the algorithm in capitals)."""
    batch: str = ""
    """Train runs with the same non-empty key that differ only in ``train.seed`` are trained
    together as one seed batch (``train.n_seeds``, docs/speed.md) by the local backend; each
    seed still gets its own run folder and result. Not part of the fingerprint."""

    def config(self) -> Any:
        """The resolved training :class:`~uuvrl.learning.config.Config` (``kind="train"`` only)."""
        from uuvrl.learning.config import Config, config_from_dict, config_to_dict, load_config

        cfg = load_config(self.base) if self.base else Config()
        return config_from_dict(set_values(config_to_dict(cfg), dict(self.overrides)))

    def fingerprint(self) -> dict[str, Any]:
        """What a finished result must match to be reused: the resolved config (or controller),
        scenarios and evaluation settings."""
        from uuvrl.learning.config import config_to_dict

        fp: dict[str, Any] = {"kind": self.kind, "scenarios": list(self.scenarios),
                              "eval_episodes": self.eval_episodes, "eval_seed": self.eval_seed}
        if self.kind == "train":
            cfg = config_to_dict(self.config())
            for key in SWEEP_FIXED:
                section, _, name = key.partition(".")
                cfg[section].pop(name, None)
            fp["config"] = cfg
        else:
            fp["controller"] = self.controller
        return json.loads(json.dumps(fp))

    def to_dict(self) -> dict[str, Any]:
        return json.loads(json.dumps(dataclasses.asdict(self)))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunSpec:
        kw = dict(data)
        for key in ("overrides", "params"):
            kw[key] = tuple((str(k), v) for k, v in kw.get(key, ()))
        kw["scenarios"] = tuple(kw.get("scenarios", ()))
        return cls(**kw)


def set_values(data: dict[str, Any], values: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of a nested config dict with dotted ``section.key`` values set (validated later by
    :func:`~uuvrl.learning.config.config_from_dict`)."""
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in data.items()}
    for key, value in values.items():
        section, dot, name = key.partition(".")
        if not dot or not name:
            raise GridError(f"config field {key!r} must be a dotted section.key (e.g. algo.batch_size)")
        out.setdefault(section, {})
        if not isinstance(out[section], dict):
            raise GridError(f"config field {key!r}: section {section!r} is not a mapping")
        out[section][name] = value
    return out


# ---- grid expansion ---------------------------------------------------------------------------
def _slug(value: Any) -> str:
    if isinstance(value, float):
        text = f"{value:g}"
    elif isinstance(value, (list, tuple)):
        text = "x".join(_slug(v) for v in value)
    else:
        text = str(value)
    text = re.sub(r"[^A-Za-z0-9.+-]+", "-", text).strip("-")
    return text or "none"


def run_id_for(params: Sequence[tuple[str, Any]], prefix: str = "") -> str:
    """A readable, stable folder name from the varied values (``actor_lr-0.001_seed-0``)."""
    parts = [prefix] if prefix else []
    for key, value in params:
        short = key.rsplit(".", 1)[-1]
        if key == "base":
            value = Path(str(value)).stem
        parts.append(f"{short}-{_slug(value)}")
    return "_".join(parts) or "run"


def _seeds(value: Any, src: str) -> list[int]:
    if value is None:
        return []
    if isinstance(value, bool):
        raise GridError(f"{src}: 'seeds' must be a count >= 1 or a list of integers, got {value!r}")
    if isinstance(value, int):
        if value < 1:
            raise GridError(f"{src}: 'seeds' must be a count >= 1 or a list of integers, got {value}")
        return list(range(value))
    if isinstance(value, list) and value and all(isinstance(s, int) and not isinstance(s, bool)
                                                 for s in value):
        if len(set(value)) != len(value):
            raise GridError(f"{src}: 'seeds' has repeated values {value}")
        return list(value)
    raise GridError(f"{src}: 'seeds' must be a count >= 1 or a non-empty list of integers, got {value!r}")


def _resolve_path(value: Any, root: Path, src: str, key: str) -> str:
    if not isinstance(value, str) or not value:
        raise GridError(f"{src}: {key!r} must be a config file path, got {value!r}")
    p = Path(value)
    if not p.is_absolute():
        p = (root / p) if (root / p).exists() else Path.cwd() / p
    if not p.exists():
        raise GridError(f"{src}: {key!r}: config file {value} does not exist (looked in {root} and "
                        f"{Path.cwd()})")
    return str(p.resolve())


def _points(grid: Any, runs: Any, src: str) -> list[list[tuple[str, Any]]]:
    """Grid axes x run list -> a list of points, each an ordered list of (key, value)."""
    axes: list[tuple[str, list[Any]]] = []
    if grid is not None:
        if not isinstance(grid, Mapping) or not grid:
            raise GridError(f"{src}: 'grid' must be a non-empty mapping of field: [values], got {grid!r}")
        for key, values in grid.items():
            if not isinstance(values, list) or not values:
                raise GridError(f"{src}: grid field {key!r} must be a non-empty list of values, "
                                f"got {values!r}")
            if key in ("seeds", "train.seed"):
                raise GridError(f"{src}: grid field {key!r}: give seeds with the top-level 'seeds' key")
            try:
                distinct = {json.dumps(v, sort_keys=True) for v in values}
            except TypeError:
                raise GridError(f"{src}: grid field {key!r} holds a value that is not plain data") from None
            if len(distinct) != len(values):
                raise GridError(f"{src}: grid field {key!r} has repeated values {values}")
            axes.append((str(key), list(values)))
    listed: list[list[tuple[str, Any]]] = [[]]
    if runs is not None:
        if not isinstance(runs, list) or not runs:
            raise GridError(f"{src}: 'runs' must be a non-empty list of mappings of field: value")
        listed = []
        for i, entry in enumerate(runs):
            if not isinstance(entry, Mapping) or not entry:
                raise GridError(f"{src}: runs[{i}] must be a non-empty mapping of field: value, "
                                f"got {entry!r}")
            listed.append([(str(k), v) for k, v in entry.items()])
    product = list(itertools.product(*[[(k, v) for v in vals] for k, vals in axes])) if axes else [()]
    return [list(point) + list(extra) for extra in listed for point in product]


def _seed_of(cfg_dict: Mapping[str, Any]) -> int:
    return int(cfg_dict.get("train", {}).get("seed", 0))


def expand_grid(grid: Mapping[str, Any], root: str | Path = ".", src: str = "grid") -> list[RunSpec]:
    """All runs of a grid mapping (see the module docstring); every config is resolved and
    validated here, so a typo fails before anything runs. ``root``: folder of relative paths."""
    from uuvrl.experiments.scenarios import PAPER_SCENARIOS, load_scenario
    from uuvrl.learning.config import Config, config_from_dict, config_to_dict, load_config

    if not isinstance(grid, Mapping):
        raise GridError(f"{src}: a grid must be a mapping with keys from {list(GRID_KEYS)}")
    unknown = sorted(set(grid) - set(GRID_KEYS))
    if unknown:
        raise GridError(f"{src}: unknown key(s) {unknown}; allowed: {', '.join(GRID_KEYS)}")
    root = Path(root)
    base_default = grid.get("base")
    fixed = grid.get("set") or {}
    if not isinstance(fixed, Mapping):
        raise GridError(f"{src}: 'set' must be a mapping of dotted field: value, got {fixed!r}")
    if "search" in grid:
        if "grid" in grid:
            raise GridError(f"{src}: give either 'grid' or 'search', not both")
        points = sample_search(grid["search"], src)
        if grid.get("runs") is not None:
            extra = _points(None, grid["runs"], src)
            points = [p + e for e in extra for p in points]
    else:
        points = _points(grid.get("grid"), grid.get("runs"), src)
        if grid.get("grid") is None and grid.get("runs") is None and base_default is None:
            raise GridError(f"{src}: nothing to run: give 'base', 'grid', 'runs' or 'search'")
    seeds = _seeds(grid.get("seeds"), src)
    ev = grid.get("evaluation") or {}
    if not isinstance(ev, Mapping) or set(ev) - {"episodes", "seed"}:
        raise GridError(f"{src}: 'evaluation' must be a mapping with keys episodes, seed; got {ev!r}")
    episodes, eval_seed = ev.get("episodes", 1), ev.get("seed", 0)
    if not isinstance(episodes, int) or isinstance(episodes, bool) or episodes < 1:
        raise GridError(f"{src}: evaluation.episodes must be an integer >= 1, got {episodes!r}")
    if not isinstance(eval_seed, int) or isinstance(eval_seed, bool):
        raise GridError(f"{src}: evaluation.seed must be an integer, got {eval_seed!r}")
    scen = grid.get("scenarios") or []
    if not isinstance(scen, list) or not all(isinstance(s, str) for s in scen):
        raise GridError(f"{src}: 'scenarios' must be a list of scenario names or files, got {scen!r}")
    scen_task: dict[str, str] = {}
    resolved = []
    for s in scen:
        if s not in PAPER_SCENARIOS and not Path(s).is_absolute() and (root / s).exists():
            s = str((root / s).resolve())
        try:
            scen_task[s] = load_scenario(s).task
        except ValueError as err:
            raise GridError(f"{src}: scenarios: {err}") from None
        resolved.append(s)
    scen = resolved

    specs: list[RunSpec] = []
    used_scenarios: set[str] = set()
    for i, point in enumerate(points):
        values = dict(point)
        base = values.pop("base", base_default)
        values.pop("trial", None)  # a search point's number: a label, not a config field
        where = f"{src}: run {i + 1} ({', '.join(f'{k}={v!r}' for k, v in point)})"
        base_path = _resolve_path(base, root, where, "base") if base is not None else None
        seed_list: list[int | None] = list(seeds) if seeds else [None]
        for seed in seed_list:
            vals = {**fixed, **values, **SWEEP_FIXED}
            params = list(point)
            if seed is not None:
                vals["train.seed"] = seed
                params.append(("seed", seed))
            try:
                cfg0 = load_config(base_path) if base_path else Config()
                cfg_dict = config_to_dict(config_from_dict(set_values(config_to_dict(cfg0), vals)))
            except ValueError as err:
                raise GridError(f"{where}: {err}") from None
            task = cfg_dict["env"]["task"]
            mine = tuple(s for s in scen if scen_task[s] == SCENARIO_TASK.get(task))
            used_scenarios.update(mine)
            if scen and not mine:
                raise GridError(f"{where}: none of the scenarios {scen} is for its task {task!r}")
            if seed is None:
                params.append(("seed", _seed_of(cfg_dict)))
            specs.append(RunSpec(
                run_id=run_id_for(params), kind="train", base=base_path,
                overrides=tuple(vals.items()), scenarios=mine, eval_episodes=episodes,
                eval_seed=eval_seed, task=task, params=tuple(params)))
    unused = [s for s in scen if s not in used_scenarios]
    if unused:
        raise GridError(f"{src}: scenario(s) {unused} match the task of no run")
    baselines = grid.get("baselines") or []
    if not isinstance(baselines, list) or not all(isinstance(b, str) for b in baselines):
        raise GridError(f"{src}: 'baselines' must be a list of controllers (e.g. [pid]), got {baselines!r}")
    for ctrl in baselines:
        for task in sorted({s.task for s in specs}):
            mine = tuple(s for s in scen if scen_task[s] == SCENARIO_TASK[task])
            if mine:
                specs.append(baseline_spec(ctrl, task, mine, episodes, eval_seed))
    ids = [s.run_id for s in specs]
    dup = sorted({r for r in ids if ids.count(r) > 1})
    if dup:
        raise GridError(f"{src}: runs {dup} are the same point twice (repeated grid or runs entries)")
    return specs


def baseline_spec(controller: str, task: str, scenarios: Sequence[str], episodes: int = 1,
                  seed: int = 0) -> RunSpec:
    """A no-training run: evaluate a fixed controller (``pid``) on a task's scenarios."""
    name = Path(controller).stem if controller != "pid" else "pid"
    return RunSpec(run_id=f"{task}_{_slug(name)}", kind="evaluate", controller=controller,
                   scenarios=tuple(scenarios), eval_episodes=episodes, eval_seed=seed, task=task,
                   params=(("controller", controller), ("task", task)),
                   label="PID" if controller == "pid" else "")


def load_grid(path: str | Path) -> tuple[dict[str, Any], list[RunSpec]]:
    """Read and expand a grid file; returns (the mapping, its runs)."""
    p = Path(path)
    if not p.exists():
        raise GridError(f"grid file {p} does not exist")
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except yaml.YAMLError as err:
        raise GridError(f"{p}: not valid YAML: {err}") from None
    if not isinstance(data, dict):
        raise GridError(f"{p}: a grid file must be a mapping with keys from {list(GRID_KEYS)}")
    return data, expand_grid(data, p.parent, str(p))


# ---- search (sampled points, objective averaged over seeds) -----------------------------------
SEARCH_KEYS = ("space", "samples", "seed", "metric", "mode")
DISTRIBUTIONS = ("choice", "uniform", "loguniform", "randint")


def sample_search(search: Any, src: str) -> list[list[tuple[str, Any]]]:
    """``search: {space: {field: {loguniform: [lo, hi]} | {choice: [...]} | ...}, samples: N,
    seed: S, metric: ..., mode: max|min}`` -> N sampled points (reproducible from ``seed``)."""
    import numpy as np

    if not isinstance(search, Mapping) or set(search) - set(SEARCH_KEYS):
        raise GridError(f"{src}: 'search' must be a mapping with keys from {list(SEARCH_KEYS)}")
    space = search.get("space")
    if not isinstance(space, Mapping) or not space:
        raise GridError(f"{src}: search.space must map fields to a distribution "
                        f"({', '.join(DISTRIBUTIONS)})")
    n = search.get("samples", 8)
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise GridError(f"{src}: search.samples must be an integer >= 1, got {n!r}")
    if search.get("mode", "max") not in ("max", "min"):
        raise GridError(f"{src}: search.mode must be 'max' or 'min', got {search.get('mode')!r}")
    rng = np.random.default_rng(int(search.get("seed", 0)))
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
        if len(arg) != 2 or not all(isinstance(a, (int, float)) for a in arg) or not arg[0] < arg[1]:
            raise GridError(f"{src}: search.space.{key}.{kind} needs [lo, hi] with lo < hi, got {arg!r}")
        lo, hi = float(arg[0]), float(arg[1])
        if kind == "uniform":
            draws[key] = [float(f"{v:.4g}") for v in rng.uniform(lo, hi, n)]
        elif kind == "loguniform":
            if lo <= 0:
                raise GridError(f"{src}: search.space.{key}.loguniform needs lo > 0, got {lo}")
            draws[key] = [float(f"{v:.4g}") for v in np.exp(rng.uniform(math.log(lo), math.log(hi), n))]
        else:
            draws[key] = [int(v) for v in rng.integers(int(lo), int(hi) + 1, n)]
    points = [[("trial", i)] + [(k, draws[k][i]) for k in space] for i in range(n)]
    return points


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


# ---- the runner ---------------------------------------------------------------------------------
def run_dir_of(spec: RunSpec, out_dir: str | Path) -> Path:
    return Path(out_dir) / RUNS_DIR / spec.run_id


def read_json(path: Path) -> Any:
    return json.loads(path.read_text(encoding="utf-8"))




def completed_result(spec: RunSpec, out_dir: str | Path) -> dict[str, Any] | None:
    """The stored result of ``spec`` if it is finished with the same fingerprint, else None."""
    path = run_dir_of(spec, out_dir) / RESULT_FILE
    if not path.exists():
        return None
    try:
        res = read_json(path)
    except (OSError, ValueError):
        return None
    if res.get("status") == "ok" and same_fingerprint(res.get("fingerprint") or {}, spec.fingerprint()):
        return dict(res)
    return None


def same_fingerprint(old: Mapping[str, Any], new: Mapping[str, Any]) -> bool:
    """Whether a stored fingerprint still describes ``new``: equal, except that a config key the
    stored one lacks (added to uuvrl since) counts as equal when ``new`` holds its default."""
    from uuvrl.learning.config import Config, config_to_dict

    if {k: v for k, v in old.items() if k != "config"} != {k: v for k, v in new.items() if k != "config"}:
        return False
    oc, nc = old.get("config"), new.get("config")
    if oc is None or nc is None:
        return oc == nc
    defaults = json.loads(json.dumps(config_to_dict(Config())))
    for section in oc.keys() | nc.keys():
        o, n = oc.get(section, {}), nc.get(section, {})
        for key in o.keys() | n.keys():
            if key not in n or (key in o and o[key] != n[key]):
                return False
            if key not in o and n[key] != defaults.get(section, {}).get(key):
                return False
    return True


def _train_summary(progress: Mapping[str, Any]) -> dict[str, Any]:
    import numpy as np

    r = np.asarray(progress["mean_step_reward"], dtype=float)
    tail = r[-max(1, len(r) // 10):]
    return {"episodes": len(r), "final_reward": float(np.mean(tail)),
            "best_reward": float(np.max(r)), "wall_s": float(progress["wall_s"][-1])}


def _start_run(spec: RunSpec, out_dir: str | Path) -> tuple[Path, dict[str, Any]]:
    """Make the run folder fresh for ``spec`` (a stale result of another spec is removed); returns
    it and the result skeleton."""
    run_dir = run_dir_of(spec, out_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    fp = spec.fingerprint()
    write_json(run_dir / "spec.json", {"spec": spec.to_dict(), "fingerprint": fp})  # a checkpoint
    started = time.time()  # of another config is refused by Trainer
    attempt = {"pid": os.getpid(), "host": socket.gethostname(), "started": started}
    write_json(run_dir / "worker.json", attempt)
    (run_dir / "error.json").unlink(missing_ok=True)
    (run_dir / RESULT_FILE).unlink(missing_ok=True)
    return run_dir, {"run_id": spec.run_id, "kind": spec.kind, "task": spec.task,
                     "params": dict(spec.params), "spec": spec.to_dict(), "fingerprint": fp,
                     "started": started, "worker": attempt}


def _evaluate_run(spec: RunSpec, run_dir: Path, result: dict[str, Any], t0: float) -> dict[str, Any]:
    """Evaluate the run's controller on ``spec.scenarios``, write ``result.json`` and return it."""
    from uuvrl.experiments.evaluation import evaluate, load_controller
    from uuvrl.experiments.scenarios import load_scenario

    if spec.kind == "train":
        from uuvrl.experiments.plotting import read_progress
        from uuvrl.learning.config import config_to_dict

        cfg = spec.config()
        result["config"] = config_to_dict(cfg)
        result["train"] = _train_summary(read_progress(run_dir / "progress.csv"))
        loaded = load_controller(run_dir)
        label = spec.label or cfg.algo.name.upper()
    elif spec.kind == "evaluate":
        loaded = load_controller(spec.controller)
        label = spec.label or loaded.label
    else:
        raise ValueError(f"run {spec.run_id}: kind {spec.kind!r} is not known; allowed: train, evaluate")
    result["label"] = label
    evals: dict[str, Any] = {}
    for name in spec.scenarios:
        sc = load_scenario(name)
        records, metrics = evaluate(loaded, sc, spec.eval_episodes, spec.eval_seed, label)
        sdir = run_dir / "eval" / sc.name
        write_json(sdir / "metrics.json", metrics)
        _write_timeseries(sdir / "timeseries.csv", records[0].columns())
        evals[sc.name] = {**metrics["mean"], "terminated_episodes":
                          sum(bool(e["terminated"]) for e in metrics["episodes"])}
    result.update(status="ok", error=None, scenarios=evals, wall_s=time.perf_counter() - t0,
                  finished=time.time(), skipped=False)
    write_json(run_dir / RESULT_FILE, result)
    return result


def run_one(spec: RunSpec | Mapping[str, Any], out_dir: str | Path) -> dict[str, Any]:
    """Train (resuming a checkpoint) and evaluate one spec into ``OUT/runs/RUN_ID``; returns the
    result also written to ``result.json``. A finished run with the same fingerprint is skipped."""
    if not isinstance(spec, RunSpec):
        spec = RunSpec.from_dict(spec)
    done = completed_result(spec, out_dir)
    if done is not None:
        done["skipped"] = True
        return done
    t0 = time.perf_counter()
    run_dir, result = _start_run(spec, out_dir)
    if spec.kind == "train":
        from uuvrl.learning.trainer import CHECKPOINT_FILE, Trainer

        resume = (run_dir / CHECKPOINT_FILE).exists()
        if not resume:  # a crash before the first checkpoint: start the run again
            (run_dir / "progress.csv").unlink(missing_ok=True)
        trainer = Trainer(spec.config(), run_dir, resume=resume)
        result["resumed_from_episode"] = trainer.episode if resume else None
        trainer.run()
        del trainer
    return _evaluate_run(spec, run_dir, result, t0)


def seed_batches(specs: Sequence[RunSpec]) -> list[list[RunSpec]]:
    """``specs`` as units of work: runs sharing a ``batch`` key, in runs of consecutive
    ``train.seed`` (what one seed batch can train), together; every other run alone. Order kept
    by each unit's first run."""
    units: list[list[RunSpec]] = []
    open_: dict[str, tuple[list[RunSpec], int]] = {}  # batch key -> its open unit, last seed
    for spec in specs:
        if spec.kind != "train" or not spec.batch:
            units.append([spec])
            continue
        seed = spec.config().train.seed
        unit, last = open_.get(spec.batch, (None, None))
        if unit is not None and last is not None and seed == last + 1:
            unit.append(spec)
        else:
            unit = [spec]
            units.append(unit)
        open_[spec.batch] = (unit, seed)
    return units


def run_seed_batch(units: Sequence[RunSpec | Mapping[str, Any]], out_dir: str | Path
                   ) -> list[dict[str, Any]]:
    """Train runs that differ only in consecutive ``train.seed`` as one seed batch (one process,
    :class:`~uuvrl.learning.seeds.SeedBatchTrainer`), then file each seed's folder under its own
    run id and evaluate it there. A seed batch keeps no checkpoints: interrupted, it starts again
    (whole); its finished seeds are each a complete run that later sweeps skip."""
    from uuvrl.learning.trainer import Trainer

    specs = [s if isinstance(s, RunSpec) else RunSpec.from_dict(s) for s in units]
    if len(specs) == 1:
        return [run_one(specs[0], out_dir)]
    cfgs = [s.config() for s in specs]
    first = cfgs[0]
    for k, (spec, cfg) in enumerate(zip(specs, cfgs)):
        want = dataclasses.replace(first, train=dataclasses.replace(first.train, seed=first.train.seed + k))
        if cfg != want:
            raise ValueError(f"seed batch {spec.batch!r}: run {spec.run_id} must equal "
                             f"{specs[0].run_id} but for train.seed = {first.train.seed + k}")
    t0 = time.perf_counter()
    batch_dir = Path(out_dir) / "batches" / specs[0].run_id
    if batch_dir.exists():  # the leftovers of an interrupted batch
        shutil.rmtree(batch_dir)
    cfg = dataclasses.replace(first, train=dataclasses.replace(first.train, n_seeds=len(specs)))
    Trainer(cfg, batch_dir).run()
    batch_info = {"runs": [s.run_id for s in specs], "train_wall_s": time.perf_counter() - t0}
    results = []
    for k, spec in enumerate(specs):
        shutil.rmtree(run_dir_of(spec, out_dir), ignore_errors=True)  # any single-run leftovers
        run_dir, result = _start_run(spec, out_dir)
        for item in (batch_dir / f"seed-{first.train.seed + k}").iterdir():
            dest = run_dir / item.name
            if dest.is_dir():
                shutil.rmtree(dest)
            item.replace(dest)
        result["seed_batch"] = batch_info
        results.append(_evaluate_run(spec, run_dir, result, t0))
    shutil.rmtree(batch_dir, ignore_errors=True)
    with contextlib.suppress(OSError):
        batch_dir.parent.rmdir()  # only if no other batch is running
    return results


def run_batch_safely(units: Sequence[RunSpec | Mapping[str, Any]], out_dir: str | Path
                     ) -> list[dict[str, Any]]:
    """:func:`run_seed_batch`, with any exception turned into a ``failed`` result for each run
    that did not finish."""
    specs = [s if isinstance(s, RunSpec) else RunSpec.from_dict(s) for s in units]
    t0 = time.perf_counter()
    try:
        return run_seed_batch(specs, out_dir)
    except Exception as err:  # runs of the batch filed before the error stay done
        wall = time.perf_counter() - t0
        return [completed_result(spec, out_dir) or record_failure(spec, out_dir, err, wall) for spec in specs]


def _write_timeseries(path: Path, columns: Mapping[str, Any]) -> None:
    import numpy as np

    names = list(columns)
    rows = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    for row in rows:
        w.writerow(["" if np.isnan(v) else f"{v:.9g}" for v in row])
    atomic_write_text(path, buf.getvalue())


def run_safely(spec: RunSpec | Mapping[str, Any], out_dir: str | Path) -> dict[str, Any]:
    """:func:`run_one`, with any exception turned into a ``failed`` result (and ``error.json``)."""
    if not isinstance(spec, RunSpec):
        spec = RunSpec.from_dict(spec)
    t0 = time.perf_counter()
    try:
        return run_one(spec, out_dir)
    except Exception as err:  # a crashed run is reported, never stops the others
        return record_failure(spec, out_dir, err, time.perf_counter() - t0)


def record_failure(spec: RunSpec, out_dir: str | Path, err: BaseException, wall_s: float) -> dict[str, Any]:
    """The ``failed`` result of ``spec`` for the exception being handled, also written to the run's
    ``error.json``."""
    res = failed_result(spec, f"{type(err).__name__}: {err}", traceback.format_exc(), wall_s)
    with contextlib.suppress(OSError):
        write_json(run_dir_of(spec, out_dir) / "error.json", res)
    return res


def failed_result(spec: RunSpec, error: str, tb: str = "", wall_s: float = math.nan) -> dict[str, Any]:
    return {"run_id": spec.run_id, "kind": spec.kind, "task": spec.task, "params": dict(spec.params),
            "spec": spec.to_dict(), "status": "failed", "error": error, "traceback": tb,
            "wall_s": wall_s, "skipped": False, "worker": {"pid": os.getpid(), "host": socket.gethostname()},
            "label": spec.label}


# ---- progress -------------------------------------------------------------------------------------
@dataclass
class Progress:
    """Whole-grid progress: done / running / failed / pending and a time-left estimate, printed a
    line per event and kept in ``OUT/progress.json``."""

    total: int
    out_dir: Path | None = None
    workers: int = 1
    stream: Any = None
    done: int = 0
    failed: int = 0
    skipped: int = 0
    running: int = 0
    t0: float = field(default_factory=time.perf_counter)
    run_times: list[float] = field(default_factory=list)

    def eta_s(self) -> float | None:
        """Seconds left: mean run time (a batched seed's share of its batch) x runs left / parallel
        workers (None before a run ends)."""
        if not self.run_times:
            return None
        left = self.total - self.done - self.failed
        return sum(self.run_times) / len(self.run_times) * left / max(1, self.workers)

    def line(self) -> str:
        el = time.perf_counter() - self.t0
        eta = self.eta_s()
        pending = self.total - self.done - self.failed - self.running
        return (f"[{self.done}/{self.total} done ({self.skipped} skipped), {self.running} running, "
                f"{self.failed} failed, {max(0, pending)} pending; {_hms(el)} elapsed, "
                f"{'?' if eta is None else _hms(eta)} left]")

    def update(self, result: Mapping[str, Any] | None = None, running: int | None = None) -> None:
        if running is not None:
            self.running = running
        msg = ""
        if result is not None:
            if result.get("status") == "ok":
                self.done += 1
                if result.get("skipped"):
                    self.skipped += 1
                    msg = f" {result['run_id']}: already done, skipped"
                else:
                    # a seed batch's runs share one wall time: each seed costs its share
                    share = len((result.get("seed_batch") or {}).get("runs") or [None])
                    self.run_times.append(float(result.get("wall_s", 0.0)) / share)
                    msg = f" {result['run_id']}: ok ({result.get('wall_s', 0.0):.1f} s)"
            else:
                self.failed += 1
                msg = f" {result['run_id']}: FAILED: {result.get('error')}"
        stream = self.stream if self.stream is not None else sys.stderr
        print(self.line() + msg, file=stream, flush=True)
        if self.out_dir is not None:
            write_json(self.out_dir / "progress.json",
                       {"total": self.total, "done": self.done, "skipped": self.skipped,
                        "running": self.running, "failed": self.failed,
                        "elapsed_s": time.perf_counter() - self.t0, "eta_s": self.eta_s()})


def _hms(s: float) -> str:
    s = round(s)
    return f"{s // 3600:d}:{s // 60 % 60:02d}:{s % 60:02d}"


# ---- backends ---------------------------------------------------------------------------------------
def default_workers() -> int:
    """Cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


@contextlib.contextmanager
def single_thread_env() -> Iterator[None]:
    """Set :data:`SINGLE_THREAD_ENV` for the processes started inside (restored after)."""
    old = {k: os.environ.get(k) for k in SINGLE_THREAD_ENV}
    os.environ.update(SINGLE_THREAD_ENV)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _init_worker() -> None:
    os.environ.update(SINGLE_THREAD_ENV)
    with contextlib.suppress(ImportError):
        import torch

        torch.set_num_threads(1)


Runner = Callable[[RunSpec, str], dict[str, Any]]


def _pool(workers: int) -> Any:
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    return ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"),
                               initializer=_init_worker)


@contextlib.contextmanager
def _stop_workers_on_exit(pools: list[Any]) -> Iterator[None]:
    """On Ctrl-C, SIGTERM or any error, end the pools' worker processes (their runs resume from
    their checkpoints next time) instead of waiting hours for them to finish."""
    import signal
    import threading

    def on_term(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt(f"signal {signum}")

    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGTERM, on_term) if main else None
    try:
        yield
    except BaseException:
        for pool in pools:
            for proc in list((getattr(pool, "_processes", None) or {}).values()):
                with contextlib.suppress(Exception):
                    proc.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
        raise
    finally:
        if main:
            signal.signal(signal.SIGTERM, old)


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


def run_local(specs: Sequence[RunSpec], out_dir: str | Path, workers: int | None = None,
              runner: Runner = run_safely, progress: Progress | None = None,
              retries: int = 1) -> list[dict[str, Any]]:
    """Run ``specs`` on a spawn process pool of ``workers`` (default: the cores), one thread each.

    Finished runs are skipped without starting a worker. A worker that dies (killed, out of
    memory) breaks the shared pool; its unfinished runs are then run again each in a process of
    its own (``workers`` at a time, each resuming from its checkpoint), so a run that keeps
    killing its worker is found, retried ``retries`` times and reported failed, and the others
    finish. Results come back in spec order."""
    from concurrent.futures import FIRST_COMPLETED, wait
    from concurrent.futures.process import BrokenProcessPool

    out = str(out_dir)
    Path(out).mkdir(parents=True, exist_ok=True)
    n = max(1, int(workers or default_workers()))
    prog = progress or Progress(len(specs), Path(out), n)
    results, todo = split_completed(specs, out, prog)

    def submit(pool: Any, unit: list[RunSpec]) -> Any:
        if len(unit) == 1:
            return pool.submit(runner, unit[0], out)
        return pool.submit(run_batch_safely, [s.to_dict() for s in unit], out)

    def finish(unit: list[RunSpec], fut: Any, pending: int) -> bool:
        """Record a finished future; False if its worker died."""
        try:
            res = fut.result()
        except BrokenProcessPool:
            return False
        except Exception as err:  # the runner itself raised (run_safely does not)
            res = [failed_result(spec, f"{type(err).__name__}: {err}") for spec in unit]
        for r in res if isinstance(res, list) else [res]:
            results[r["run_id"]] = r
            prog.update(r, running=min(n, pending))
        return True

    pools: list[Any] = []
    broken: list[list[RunSpec]] = []
    with single_thread_env(), _stop_workers_on_exit(pools):
        units = seed_batches(todo)
        if units:
            pool = _pool(min(n, len(units)))
            pools.append(pool)
            futures = {submit(pool, unit): unit for unit in units}
            pending = set(futures)
            prog.update(running=min(n, len(pending)))
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                broken += [futures[f] for f in finished if not finish(futures[f], f, len(pending))]
            pool.shutdown(wait=True)
        if broken:
            print(f"a worker process died; running {len(broken)} unfinished unit(s) again, each in "
                  "its own process, from their checkpoints", file=prog.stream or sys.stderr)
        deaths = {u[0].run_id: 0 for u in broken}
        queue = list(broken)
        active: dict[Any, tuple[list[RunSpec], Any]] = {}
        while queue or active:
            while queue and len(active) < n:
                unit = queue.pop(0)
                pool = _pool(1)
                pools.append(pool)
                active[submit(pool, unit)] = (unit, pool)
            finished, _ = wait(set(active), return_when=FIRST_COMPLETED)
            for fut in finished:
                unit, pool = active.pop(fut)
                pool.shutdown(wait=True)
                if finish(unit, fut, len(active) + len(queue)):
                    continue
                deaths[unit[0].run_id] += 1
                if deaths[unit[0].run_id] <= retries:
                    queue.append(unit)
                    continue
                for spec in unit:
                    res = failed_result(spec, "worker process died (killed or out of memory) each time; "
                                              f"gave up after {retries} retr{'y' if retries == 1 else 'ies'}")
                    results[spec.run_id] = res
                    prog.update(res, running=len(active))
    return [results[s.run_id] for s in specs]


def _ensure_ray(ray: Any, address: str | None, num_cpus: int | None) -> bool:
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


def run_ray(specs: Sequence[RunSpec], out_dir: str | Path, address: str | None = None,
            cpus_per_run: float = 1.0, max_retries: int = 3, num_cpus: int | None = None,
            progress: Progress | None = None, runner: Runner = run_safely,
            poll_s: float = 1.0) -> list[dict[str, Any]]:
    """Run ``specs`` as Ray tasks (``cpus_per_run`` CPUs each) on the cluster at ``address`` (None:
    start a local Ray with ``num_cpus``). ``out_dir`` must be a path every node can reach (a shared
    filesystem). A task whose worker dies is retried up to ``max_retries`` times by Ray and resumes
    from the checkpoint in ``out_dir``. Same results, in the same form, as :func:`run_local`."""
    try:
        import ray
    except ImportError:
        raise RuntimeError("the Ray backend needs Ray: pip install 'uuvrl[ray]'") from None
    out = str(Path(out_dir).resolve())
    started = _ensure_ray(ray, address, num_cpus)
    try:
        total_cpus = float(ray.cluster_resources().get("CPU", 1.0))
        slots = max(1, int(total_cpus // cpus_per_run))
        prog = progress or Progress(len(specs), Path(out), slots)
        prog.workers = slots
        task = ray.remote(num_cpus=cpus_per_run, max_retries=max_retries, retry_exceptions=False,
                          runtime_env={"env_vars": dict(SINGLE_THREAD_ENV)})(runner)
        results, todo = split_completed(specs, out, prog)
        refs: dict[Any, RunSpec] = {task.options(name=spec.run_id).remote(spec, out): spec
                                    for spec in todo}
        pending = list(refs)
        prog.update(running=min(len(pending), prog.workers))
        try:
            while pending:
                ready, pending = ray.wait(pending, num_returns=1, timeout=poll_s)
                for ref in ready:
                    spec = refs[ref]
                    try:
                        res = ray.get(ref)
                    except Exception as err:  # retries exhausted (worker died each time) or Ray error
                        res = failed_result(spec, f"{type(err).__name__}: {err}".splitlines()[0])
                    results[spec.run_id] = res
                    prog.update(res, running=min(len(pending), prog.workers))
        except BaseException:  # Ctrl-C: stop the cluster's runs too (they resume next time)
            for ref in pending:
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
            raise
        return [results[s.run_id] for s in specs]
    finally:
        if started:
            ray.shutdown()


# ---- the summary table -----------------------------------------------------------------------------
BASE_COLUMNS = ("run_id", "status", "kind", "label", "task", "seed", "scenario", "error")


def _flatten(prefix: str, data: Any, out: dict[str, Any]) -> None:
    if isinstance(data, Mapping):
        for k, v in data.items():
            _flatten(f"{prefix}.{k}" if prefix else str(k), v, out)
    elif isinstance(data, (list, tuple)):
        out[prefix] = json.dumps(list(data))
    else:
        out[prefix] = data


def result_rows(results: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per (run, scenario) (a failed run: one row with its error): the grid values, every
    config field (``algo.actor_lr`` ...), training summary (``trained.final_reward``,
    ``trained.episodes``, ...) and metrics (``return``, ``thruster_usage_n``, ``z.mae_window``,
    ``z.settling_time_s`` ...)."""
    rows = []
    for res in results:
        params = dict(res.get("params", {}))
        base: dict[str, Any] = {"run_id": res["run_id"], "status": res.get("status"),
                                "kind": res.get("kind"), "label": res.get("label", ""),
                                "task": res.get("task"), "seed": params.get("seed"),
                                "error": res.get("error") or ""}
        for k, v in params.items():
            base.setdefault(k, v)
        cfg: dict[str, Any] = {}
        if res.get("config"):
            _flatten("", res["config"], cfg)
        elif res.get("kind") == "train" and res.get("spec"):
            with contextlib.suppress(Exception):
                from uuvrl.learning.config import config_to_dict

                _flatten("", config_to_dict(RunSpec.from_dict(res["spec"]).config()), cfg)
        base.update(cfg)
        for k, v in (res.get("train") or {}).items():
            base[f"trained.{k}"] = v
        base["wall_s"] = res.get("wall_s")
        scen = res.get("scenarios") or {}
        if res.get("status") != "ok" or not scen:
            rows.append({**base, "scenario": ""})
            continue
        for name, m in scen.items():
            row = {**base, "scenario": name, "return": m.get("return"),
                   "thruster_usage_n": m.get("thruster_usage_n")}
            for ch, v in (m.get("channels") or {}).items():
                for k, x in v.items():
                    row[f"{ch}.{k}"] = x
            rows.append(row)
    return rows


def write_rows_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Rows with the union of their keys as columns (first the identifying ones), atomically."""
    cols: list[str] = [c for c in BASE_COLUMNS if any(c in r for r in rows)]
    for r in rows:
        cols.extend(k for k in r if k not in cols)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n", extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else (repr(v) if isinstance(v := r.get(k), float) else v))
                    for k in cols})
    atomic_write_text(path, buf.getvalue())


def read_rows_csv(path: str | Path) -> list[dict[str, Any]]:
    """``results.csv`` back as dicts, numbers parsed (empty cells None)."""
    with Path(path).open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    out = []
    for r in rows:
        d: dict[str, Any] = {}
        for k, v in r.items():
            d[k] = _parse_cell(v)
        out.append(d)
    return out


def _parse_cell(v: str | None) -> Any:
    if v is None or v == "":
        return None
    if v in ("True", "False"):
        return v == "True"
    try:
        return int(v)
    except ValueError:
        pass
    try:
        return float(v)
    except ValueError:
        return v


def machine_info() -> dict[str, Any]:
    """Host, platform, Python, CPU count and package versions, for reports."""
    from uuvrl import __version__

    info: dict[str, Any] = {"uuvrl": __version__, "host": socket.gethostname(),
                            "platform": platform.platform(), "python": platform.python_version(),
                            "processor": platform.processor() or platform.machine(),
                            "cpus": os.cpu_count()}
    for mod in ("torch", "numpy", "numba", "gymnasium", "ray"):
        try:
            info[mod] = __import__(mod).__version__
        except Exception:  # not installed or no version
            info[mod] = None
    return info


def write_summary(out_dir: str | Path, results: Sequence[Mapping[str, Any]],
                  meta: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """``results.csv`` + ``summary.json`` (counts, failures with errors, meta) in ``out_dir``; the
    same form for every backend. Returns the summary."""
    out = Path(out_dir)
    rows = result_rows(results)
    write_rows_csv(out / "results.csv", rows)
    failed = [{"run_id": r["run_id"], "error": r.get("error"), "traceback": r.get("traceback", "")}
              for r in results if r.get("status") != "ok"]
    summary = {"runs": len(results), "ok": sum(r.get("status") == "ok" for r in results),
               "failed": len(failed), "skipped": sum(bool(r.get("skipped")) for r in results),
               "failures": failed, "run_ids": [r["run_id"] for r in results], **dict(meta or {})}
    write_json(out / "summary.json", summary)
    return summary


def collect_results(out_dir: str | Path) -> list[dict[str, Any]]:
    """Every run's stored result (``result.json``, else ``error.json``) under ``OUT/runs``, in the
    order of ``OUT/specs.json`` where there is one."""
    root = Path(out_dir) / RUNS_DIR
    if not root.is_dir():
        raise FileNotFoundError(f"{out_dir} is not a sweep folder (no {RUNS_DIR}/ inside)")
    order: dict[str, int] = {}
    if (Path(out_dir) / "specs.json").exists():  # the sweep's own order, then any others by name
        order = {s["run_id"]: i for i, s in enumerate(read_json(Path(out_dir) / "specs.json"))}
    out = []
    for d in sorted((p for p in root.iterdir() if p.is_dir()),
                    key=lambda p: (order.get(p.name, len(order)), p.name)):
        for name in (RESULT_FILE, "error.json"):
            if (d / name).exists():
                out.append(read_json(d / name))
                break
    return out


def run_sweep(specs: Sequence[RunSpec], out_dir: str | Path, backend: str = "local",
              workers: int | None = None, address: str | None = None, cpus_per_run: float = 1.0,
              meta: Mapping[str, Any] | None = None, stream: Any = None,
              ) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Run ``specs`` on ``backend`` (``local`` or ``ray``) into ``out_dir``; writes the summary."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "specs.json", [s.to_dict() for s in specs])
    t0 = time.perf_counter()
    if backend == "local":
        n = max(1, int(workers or default_workers()))
        results = run_local(specs, out, n, progress=Progress(len(specs), out, n, stream))
    elif backend == "ray":
        prog = Progress(len(specs), out, int(workers or 1), stream)
        results = run_ray(specs, out, address=address, cpus_per_run=cpus_per_run,
                          num_cpus=workers, progress=prog)
    else:
        raise ValueError(f"--backend {backend!r} is not known; allowed: local, ray")
    info = {"backend": backend, "workers": workers, "wall_s": time.perf_counter() - t0,
            "machine": machine_info(), **dict(meta or {})}
    return results, write_summary(out, results, info)


# ---- search with Ray Tune ------------------------------------------------------------------------
def _tune_space(space: Mapping[str, Any]) -> dict[str, Any]:
    """Our ``search.space`` (validated by :func:`sample_search`) as Ray Tune distributions."""
    from ray import tune

    make = {"choice": lambda a: tune.choice(a), "uniform": lambda a: tune.uniform(*a),
            "loguniform": lambda a: tune.loguniform(*a), "randint": lambda a: tune.randint(a[0], a[1] + 1)}
    return {key: make[next(iter(dist))](next(iter(dist.values()))) for key, dist in space.items()}


def run_tune_search(grid: Mapping[str, Any], root: str | Path, out_dir: str | Path,
                    address: str | None = None, num_cpus: int | None = None,
                    cpus_per_run: float = 1.0, src: str = "grid") -> dict[str, Any]:
    """A grid's ``search`` with Ray Tune: each trial is one sampled point, trained over every seed
    (one after the other, each a :func:`run_one` into ``OUT/runs``), reporting the mean over seeds
    of ``search.metric``. Failed trials are retried (resuming their runs) twice. Writes
    ``results.csv``, ``summary.json`` and ``search.json`` as the other backends do; returns the
    search table."""
    import ray
    from ray import tune
    from ray.tune.search.basic_variant import BasicVariantGenerator

    search = dict(grid["search"])
    sample_search(search, src)  # validate the space and options
    metric, mode = str(search.get("metric", "trained.final_reward")), str(search.get("mode", "max"))
    out = Path(out_dir).resolve()
    out.mkdir(parents=True, exist_ok=True)
    base_grid = {k: v for k, v in grid.items() if k not in ("search", "baselines")}
    if base_grid.get("runs") is not None:
        raise GridError(f"{src}: a search with Ray Tune samples its points; drop 'runs'")
    root_s = str(Path(root).resolve())

    def trial(point: dict[str, Any]) -> None:
        specs = expand_grid({**base_grid, "runs": [dict(point)]}, root_s, src)
        results = [run_safely(s, str(out)) for s in specs]
        vals = [r[metric] for r in result_rows(results) if r.get("status") == "ok"
                and r.get(metric) is not None]
        failed = sum(r["status"] != "ok" for r in results)
        if failed or not vals:
            raise RuntimeError(f"{failed} of {len(results)} seeds failed or gave no {metric!r}")
        tune.report({"objective": float(sum(vals) / len(vals)), "n_seeds": len(results),
                     "run_ids": ",".join(s.run_id for s in specs)})

    started = _ensure_ray(ray, address, num_cpus)
    try:
        tuner = tune.Tuner(
            tune.with_resources(trial, {"cpu": cpus_per_run}),
            param_space=_tune_space(search["space"]),
            tune_config=tune.TuneConfig(
                num_samples=int(search.get("samples", 8)), metric="objective", mode=mode,
                search_alg=BasicVariantGenerator(random_state=int(search.get("seed", 0)))),
            run_config=tune.RunConfig(storage_path=str(out / "tune"), name=str(grid.get("name", "search")),
                                      failure_config=tune.FailureConfig(max_failures=2), verbose=0),
        )
        fitted = tuner.fit()
    finally:
        if started:
            ray.shutdown()
    table = []
    for i in range(len(fitted)):
        res: Any = fitted[i]
        m = res.metrics or {}
        table.append({"trial": i, "objective": m.get("objective", math.nan), "n_seeds": m.get("n_seeds", 0),
                      "error": None if res.error is None else str(res.error).splitlines()[0],
                      "run_ids": m.get("run_ids", ""), **(res.config or {})})
    table.sort(key=lambda d: (math.isnan(d["objective"]),
                              -d["objective"] if mode == "max" else d["objective"]))
    write_json(out / "search.json", {"metric": metric, "mode": mode, "engine": "ray-tune", "trials": table})
    results = collect_results(out)
    write_summary(out, results, {"backend": "ray-tune", "machine": machine_info(), "search": metric})
    return {"trials": table, "results": results}

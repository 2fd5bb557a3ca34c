"""Grid files: a grid mapping (or YAML file) expanded into validated :class:`RunSpec` s.

A grid names a base training config, fixed overrides (``set``), axes to vary (``grid``, a
cartesian product), and/or an explicit list of points (``runs``) or a random ``search``, the
seeds, the evaluation scenarios and baseline controllers (docs/experiments.md has the format).
Every run's config is resolved and validated here, so a typo fails before anything runs; the
errors (:class:`GridError`) name the entry and the key.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from uuvrl.experiments.scenarios import PAPER_SCENARIOS, load_scenario, safe_name
from uuvrl.experiments.sweep.search import sample_search
from uuvrl.experiments.sweep.spec import (
    SCENARIO_TASK,
    SWEEP_FIXED,
    GridError,
    RunSpec,
    baseline_spec,
    run_id_for,
    set_values,
)
from uuvrl.io import load_yaml
from uuvrl.learning.config import Config, config_from_dict, config_to_dict, load_config

GRID_KEYS = ("name", "base", "set", "grid", "runs", "seeds", "scenarios", "evaluation", "baselines",
             "search", "workers")
"""Top-level keys a grid file may hold."""
MAX_SEEDS = 1000
"""Most seeds a grid may give (``seeds: N`` or a list)."""
MAX_RUNS = 10_000
"""Most runs a grid may expand to (points x seeds, baselines included)."""


def _seeds(value: Any, src: str) -> list[int]:
    """The ``seeds`` key as a list: a count N -> 0..N-1, a list of distinct integers as given."""
    if value is None:
        return []
    if isinstance(value, bool):
        raise GridError(f"{src}: 'seeds' must be a count >= 1 or a list of integers, got {value!r}")
    if isinstance(value, int):
        if not 1 <= value <= MAX_SEEDS:
            raise GridError(f"{src}: 'seeds' must be a count in 1..{MAX_SEEDS} or a list of "
                            f"integers, got {value}")
        return list(range(value))
    if isinstance(value, list) and len(value) > MAX_SEEDS:
        raise GridError(f"{src}: 'seeds' lists {len(value)} seeds; at most {MAX_SEEDS}")
    if isinstance(value, list) and value and all(isinstance(s, int) and not isinstance(s, bool)
                                                 and 0 <= s < 2**32 for s in value):
        if len(set(value)) != len(value):
            raise GridError(f"{src}: 'seeds' has repeated values {value}")
        return list(value)
    raise GridError(f"{src}: 'seeds' must be a count >= 1 or a non-empty list of integers, got {value!r}")


def _resolve_path(value: Any, root: Path, src: str, key: str) -> str:
    """An existing config file's absolute path: relative to ``root`` where it exists there, else
    to the working directory."""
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
    size = math.prod(len(vals) for _, vals in axes) * len(listed)
    if size > MAX_RUNS:
        raise GridError(f"{src}: the grid has {size} points; at most {MAX_RUNS}")
    product = list(itertools.product(*[[(k, v) for v in vals] for k, vals in axes])) if axes else [()]
    return [list(point) + list(extra) for extra in listed for point in product]


def _seed_of(cfg_dict: Mapping[str, Any]) -> int:
    """``train.seed`` of a resolved config dict (the run's seed when the grid gives no ``seeds``)."""
    return int(cfg_dict.get("train", {}).get("seed", 0))


def expand_grid(grid: Mapping[str, Any], root: str | Path = ".", src: str = "grid") -> list[RunSpec]:
    """All runs of a grid mapping (see the module docstring), baselines last; ``root``: the folder
    relative paths are read from (the grid file's), ``src``: its name in error messages."""

    if not isinstance(grid, Mapping):
        raise GridError(f"{src}: a grid must be a mapping with keys from {list(GRID_KEYS)}")
    unknown = sorted(set(grid) - set(GRID_KEYS))
    if unknown:
        raise GridError(f"{src}: unknown key(s) {unknown}; allowed: {', '.join(GRID_KEYS)}")
    if grid.get("name") is not None:
        try:
            safe_name(grid["name"], "'name'")
        except ValueError as err:
            raise GridError(f"{src}: {err}") from None
    workers = grid.get("workers")
    if workers is not None and (not isinstance(workers, int) or isinstance(workers, bool)
                                or not 1 <= workers <= 1024):
        raise GridError(f"{src}: 'workers' must be an integer in 1..1024, got {workers!r}")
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
    if len(points) * max(len(seeds), 1) > MAX_RUNS:
        raise GridError(f"{src}: {len(points)} points x {max(len(seeds), 1)} seeds = "
                        f"{len(points) * max(len(seeds), 1)} runs; at most {MAX_RUNS}")
    ev = grid.get("evaluation") or {}
    if not isinstance(ev, Mapping) or set(ev) - {"episodes", "seed"}:
        raise GridError(f"{src}: 'evaluation' must be a mapping with keys episodes, seed; got {ev!r}")
    episodes, eval_seed = ev.get("episodes", 1), ev.get("seed", 0)
    if not isinstance(episodes, int) or isinstance(episodes, bool) or not 1 <= episodes <= 1000:
        raise GridError(f"{src}: evaluation.episodes must be an integer in 1..1000, got {episodes!r}")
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
        if not Path(ctrl).exists() and Path(ctrl).suffix != ".onnx":
            from uuvrl.controllers.registry import parse_spec

            try:
                parse_spec(ctrl)
            except ValueError as err:
                raise GridError(f"{src}: baselines: {err}") from None
        for task in sorted({s.task for s in specs}):
            mine = tuple(s for s in scen if scen_task[s] == SCENARIO_TASK[task])
            if mine:
                specs.append(baseline_spec(ctrl, task, mine, episodes, eval_seed))
    ids = [s.run_id for s in specs]
    dup = sorted({r for r in ids if ids.count(r) > 1})
    if dup:
        raise GridError(f"{src}: runs {dup} are the same point twice (repeated grid or runs entries)")
    return specs


def load_grid(path: str | Path) -> tuple[dict[str, Any], list[RunSpec]]:
    """Read and expand a grid file; returns (the mapping, its runs)."""
    p = Path(path)
    if not p.exists():
        raise GridError(f"grid file {p} does not exist")
    try:
        data = load_yaml(p, "grid file")
    except ValueError as err:
        raise GridError(str(err)) from None
    if not isinstance(data, dict):
        raise GridError(f"{p}: a grid file must be a mapping with keys from {list(GRID_KEYS)}")
    return data, expand_grid(data, p.parent, str(p))

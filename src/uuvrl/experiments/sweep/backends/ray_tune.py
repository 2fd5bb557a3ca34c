"""Ray Tune for a grid's ``search``: Tune samples the space, each trial trains its point over
every seed, and the objective is the mean over seeds of ``search.metric``.

Each seed of a trial is one :func:`~uuvrl.experiments.sweep.runner.run_safely` into ``OUT/runs``,
so a trial retried after a failure (up to twice) resumes its runs, and the run folders,
``results.csv`` and ``summary.json`` are those of any sweep. Tune's own records go to ``OUT/tune``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from uuvrl.experiments.sweep.backends.base import ensure_ray, import_ray
from uuvrl.experiments.sweep.grid import expand_grid
from uuvrl.experiments.sweep.results import collect_results, machine_info, result_rows, write_summary
from uuvrl.experiments.sweep.runner import run_safely
from uuvrl.experiments.sweep.search import sample_search
from uuvrl.experiments.sweep.spec import GridError
from uuvrl.io import write_json


def _tune_space(space: Mapping[str, Any]) -> dict[str, Any]:
    """Our ``search.space`` (validated by :func:`sample_search`) as Ray Tune distributions."""
    from ray import tune

    make = {"choice": lambda a: tune.choice(a), "uniform": lambda a: tune.uniform(*a),
            "loguniform": lambda a: tune.loguniform(*a), "randint": lambda a: tune.randint(a[0], a[1] + 1)}
    return {key: make[next(iter(dist))](next(iter(dist.values()))) for key, dist in space.items()}


def run_tune_search(grid: Mapping[str, Any], root: str | Path, out_dir: str | Path,
                    address: str | None = None, num_cpus: int | None = None,
                    cpus_per_run: float = 1.0, src: str = "grid") -> dict[str, Any]:
    """A grid's ``search`` with Ray Tune on the cluster at ``address`` (None: a local Ray of
    ``num_cpus``): each trial is one sampled point, trained over every seed (one after the other),
    reporting the mean over seeds of ``search.metric``; failed trials are retried twice. Writes
    ``results.csv``, ``summary.json`` and ``search.json``; returns ``{"trials": the table, best
    first, "results": every run's result}``."""
    ray = import_ray()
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

    started = ensure_ray(ray, address, num_cpus)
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

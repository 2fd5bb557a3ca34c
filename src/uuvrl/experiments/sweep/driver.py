"""A whole sweep: specs -> a backend from the registry -> ``OUT/specs.json``, the runs, the summary."""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from uuvrl.experiments.sweep.backends import BackendOptions, SweepBackend, get_backend, run_specs
from uuvrl.experiments.sweep.progress import Progress
from uuvrl.experiments.sweep.results import machine_info, write_summary
from uuvrl.experiments.sweep.spec import RunSpec
from uuvrl.io import write_json


def run_sweep(specs: Sequence[RunSpec], out_dir: str | Path, backend: str | SweepBackend = "local",
              workers: int | None = None, address: str | None = None, cpus_per_run: float = 1.0,
              meta: Mapping[str, Any] | None = None, stream: Any = None,
              ) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Run ``specs`` into ``out_dir`` on ``backend`` (a name in
    :data:`~uuvrl.experiments.sweep.backends.BACKENDS`, made with ``workers``, ``address`` and
    ``cpus_per_run``, or a backend itself); writes ``results.csv`` and ``summary.json`` (with
    ``meta``, the backend's name, ``workers`` and the machine). Returns (results, summary)."""
    if isinstance(backend, str):
        backend = get_backend(backend, BackendOptions(workers, address, cpus_per_run))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "specs.json", [s.to_dict() for s in specs])
    t0 = time.perf_counter()
    results = run_specs(backend, specs, out, Progress(len(specs), out, workers or 1, stream))
    info = {"backend": backend.name, "workers": workers, "wall_s": time.perf_counter() - t0,
            "machine": machine_info(), **dict(meta or {})}
    return results, write_summary(out, results, info)

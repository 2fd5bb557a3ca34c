"""The Ray backend: one Ray task per unit of work (one run or one seed batch) on a Ray cluster.

A task asks for ``cpus_per_run`` CPUs and runs single-threaded. A task whose worker dies is
retried by Ray up to ``max_retries`` times and resumes from the checkpoints in the output folder
(a seed batch from its own, as on the local backend). The output folder must be a path every
node can reach (a shared filesystem). A grid's ``search`` runs on Ray Tune (:mod:`.ray_tune`).
"""

from __future__ import annotations

import contextlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uuvrl.experiments.sweep.backends.base import (
    SINGLE_THREAD_ENV,
    BackendOptions,
    BatchRunner,
    Runner,
    as_results,
    ensure_ray,
    import_ray,
    run_specs,
    unit_call,
    unit_failed,
    unit_name,
)
from uuvrl.experiments.sweep.backends.ray_tune import run_tune_search
from uuvrl.experiments.sweep.progress import Progress
from uuvrl.experiments.sweep.runner import run_batch_safely, run_safely
from uuvrl.experiments.sweep.spec import RunSpec


@dataclass
class RayBackend:
    """Units as Ray tasks on the cluster at ``address`` (None: a local Ray of ``num_cpus`` CPUs,
    default the cores, started and shut down here)."""

    address: str | None = None
    num_cpus: int | None = None
    cpus_per_run: float = 1.0
    """CPUs each task (one unit) asks for."""
    max_retries: int = 3
    """Times Ray runs a task again after its worker died."""
    runner: Runner = run_safely
    batch_runner: BatchRunner = run_batch_safely
    poll_s: float = 1.0
    """Seconds between checks for finished tasks (and Ctrl-C)."""
    name = "ray"

    @classmethod
    def from_options(cls, options: BackendOptions) -> RayBackend:
        """The backend the command line asks for (``--address``, ``--workers``, ``--cpus-per-run``)."""
        return cls(address=options.address, num_cpus=options.workers, cpus_per_run=options.cpus_per_run)

    def run(self, units: Sequence[Sequence[RunSpec]], out_dir: Path,
            progress: Progress) -> list[dict[str, Any]]:
        """Submit one task per unit and collect their results; Ctrl-C cancels the tasks."""
        ray = import_ray()
        out = str(Path(out_dir).resolve())
        started = ensure_ray(ray, self.address, self.num_cpus)
        try:
            total_cpus = float(ray.cluster_resources().get("CPU", 1.0))
            slots = max(1, int(total_cpus // self.cpus_per_run))
            progress.workers = slots
            task_options = {"num_cpus": self.cpus_per_run, "max_retries": self.max_retries,
                            "retry_exceptions": False, "runtime_env": {"env_vars": dict(SINGLE_THREAD_ENV)}}
            tasks = {fn: ray.remote(**task_options)(fn) for fn in (self.runner, self.batch_runner)}
            refs: dict[Any, Sequence[RunSpec]] = {}
            for unit in units:
                fn, arg = unit_call(unit, self.runner, self.batch_runner)
                refs[tasks[fn].options(name=unit_name(unit)).remote(arg, out)] = unit
            pending = list(refs)
            results: list[dict[str, Any]] = []
            progress.update(running=min(len(pending), slots))
            try:
                while pending:
                    ready, pending = ray.wait(pending, num_returns=1, timeout=self.poll_s)
                    for ref in ready:
                        try:
                            res = as_results(ray.get(ref))
                        except Exception as err:  # retries exhausted (worker died each time) or Ray error
                            res = unit_failed(refs[ref], err)
                        for r in res:
                            results.append(r)
                            progress.update(r, running=min(len(pending), slots))
            except BaseException:  # Ctrl-C: stop the cluster's runs too (they resume next time)
                for ref in pending:
                    with contextlib.suppress(Exception):
                        ray.cancel(ref, force=True)
                raise
            return results
        finally:
            if started:
                ray.shutdown()

    def search(self, grid: Mapping[str, Any], root: Path, out_dir: Path, src: str) -> dict[str, Any]:
        """The grid's ``search`` with Ray Tune on this backend's cluster."""
        return run_tune_search(grid, root, out_dir, self.address, self.num_cpus, self.cpus_per_run, src)


def run_ray(specs: Sequence[RunSpec], out_dir: str | Path, address: str | None = None,
            cpus_per_run: float = 1.0, max_retries: int = 3, num_cpus: int | None = None,
            progress: Progress | None = None, runner: Runner = run_safely,
            poll_s: float = 1.0) -> list[dict[str, Any]]:
    """Run ``specs`` on a :class:`RayBackend` (see there); the same results, in the same form and
    spec order, as :func:`~uuvrl.experiments.sweep.backends.local.run_local`."""
    backend = RayBackend(address=address, num_cpus=num_cpus, cpus_per_run=cpus_per_run,
                         max_retries=max_retries, runner=runner, poll_s=poll_s)
    prog = progress or Progress(len(specs), Path(out_dir).resolve(), 1)
    return run_specs(backend, specs, out_dir, prog)

"""The local backend: units of work on a *spawn* process pool on this machine, one thread each.

A worker that dies (killed, out of memory) breaks the shared pool; its unfinished units are
then run again each in a process of its own (``workers`` at a time, each resuming from its
checkpoints), so a unit that keeps killing its worker is found, retried and reported failed
while the others finish. Ctrl-C or SIGTERM ends the workers at once (their runs resume next time).
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uuvrl.experiments.sweep.backends.base import (
    SINGLE_THREAD_ENV,
    BackendOptions,
    BatchRunner,
    Runner,
    as_results,
    default_workers,
    run_specs,
    unit_call,
    unit_failed,
)
from uuvrl.experiments.sweep.progress import Progress
from uuvrl.experiments.sweep.runner import failed_result, run_batch_safely, run_safely
from uuvrl.experiments.sweep.spec import RunSpec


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
    """Each worker process: one thread for OpenMP, MKL, Numba and torch."""
    os.environ.update(SINGLE_THREAD_ENV)
    with contextlib.suppress(ImportError):
        import torch

        torch.set_num_threads(1)


def _pool(workers: int) -> Any:
    """A spawn process pool of ``workers`` single-threaded processes."""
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


@dataclass
class LocalBackend:
    """Units on a spawn process pool of ``workers`` processes (default: the cores)."""

    workers: int | None = None
    runner: Runner = run_safely
    batch_runner: BatchRunner = run_batch_safely
    retries: int = 1
    """Fresh-process attempts of a unit whose worker died, before it is reported failed."""
    name = "local"

    @classmethod
    def from_options(cls, options: BackendOptions) -> LocalBackend:
        """The backend the command line asks for (``--workers``)."""
        return cls(workers=options.workers)

    def slots(self) -> int:
        """Worker processes."""
        return max(1, int(self.workers or default_workers()))

    def run(self, units: Sequence[Sequence[RunSpec]], out_dir: Path,
            progress: Progress) -> list[dict[str, Any]]:
        """Run ``units`` on the pool (see the module docstring); a result per spec."""
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        out = str(out_dir)
        n = self.slots()
        progress.workers = n
        results: list[dict[str, Any]] = []
        if not units:
            return results

        def submit(pool: Any, unit: Sequence[RunSpec]) -> Any:
            fn, arg = unit_call(unit, self.runner, self.batch_runner)
            return pool.submit(fn, arg, out)

        def finish(unit: Sequence[RunSpec], fut: Any, pending: int) -> bool:
            """Record a finished future; False if its worker died."""
            try:
                res = as_results(fut.result())
            except BrokenProcessPool:
                return False
            except Exception as err:  # the runner itself raised (run_safely does not)
                res = unit_failed(unit, err)
            for r in res:
                results.append(r)
                progress.update(r, running=min(n, pending))
            return True

        pools: list[Any] = []
        broken: list[Sequence[RunSpec]] = []
        with single_thread_env(), _stop_workers_on_exit(pools):
            pool = _pool(min(n, len(units)))
            pools.append(pool)
            futures = {submit(pool, unit): unit for unit in units}
            pending = set(futures)
            progress.update(running=min(n, len(pending)))
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                broken += [futures[f] for f in finished if not finish(futures[f], f, len(pending))]
            pool.shutdown(wait=True)
            if broken:
                print(f"a worker process died; running {len(broken)} unfinished unit(s) again, each "
                      "in its own process, from their checkpoints", file=progress.stream or sys.stderr)
            deaths = {u[0].run_id: 0 for u in broken}
            queue = list(broken)
            active: dict[Any, tuple[Sequence[RunSpec], Any]] = {}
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
                    if deaths[unit[0].run_id] <= self.retries:
                        queue.append(unit)
                        continue
                    tries = f"{self.retries} retr{'y' if self.retries == 1 else 'ies'}"
                    for spec in unit:
                        res = failed_result(spec, "worker process died (killed or out of memory) each "
                                                  f"time; gave up after {tries}")
                        results.append(res)
                        progress.update(res, running=len(active))
        return results


def run_local(specs: Sequence[RunSpec], out_dir: str | Path, workers: int | None = None,
              runner: Runner = run_safely, progress: Progress | None = None,
              retries: int = 1) -> list[dict[str, Any]]:
    """Run ``specs`` on a :class:`LocalBackend` of ``workers`` processes (default: the cores):
    finished runs skipped without starting a worker, seed batches together; results in spec order."""
    backend = LocalBackend(workers, runner=runner, retries=retries)
    prog = progress or Progress(len(specs), Path(out_dir), backend.slots())
    return run_specs(backend, specs, out_dir, prog)

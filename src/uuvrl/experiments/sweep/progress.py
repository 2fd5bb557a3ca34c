"""Whole-sweep progress: counts, a time-left estimate, a line per event, ``OUT/progress.json``."""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uuvrl.io import write_json


@dataclass
class Progress:
    """Whole-grid progress: done / running / failed / pending and a time-left estimate, printed a
    line per event and kept in ``OUT/progress.json``."""

    total: int
    """Runs in the sweep (skipped ones included)."""
    out_dir: Path | None = None
    """Where ``progress.json`` is kept (None: nowhere)."""
    workers: int = 1
    """Units running at once (a backend sets it when it knows): the divisor of the estimate."""
    stream: Any = None
    """Where the lines go (None: stderr)."""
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
        """The status line: counts, elapsed and estimated time left."""
        el = time.perf_counter() - self.t0
        eta = self.eta_s()
        pending = self.total - self.done - self.failed - self.running
        return (f"[{self.done}/{self.total} done ({self.skipped} skipped), {self.running} running, "
                f"{self.failed} failed, {max(0, pending)} pending; {_hms(el)} elapsed, "
                f"{'?' if eta is None else _hms(eta)} left]")

    def update(self, result: Mapping[str, Any] | None = None, running: int | None = None) -> None:
        """Count a finished run's ``result`` and/or set the ``running`` count; print and store."""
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
    """Seconds as ``H:MM:SS``."""
    s = round(s)
    return f"{s // 3600:d}:{s // 60 % 60:02d}:{s % 60:02d}"

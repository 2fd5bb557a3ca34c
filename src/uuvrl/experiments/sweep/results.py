"""Sweep results: the rows of ``results.csv`` (write and read), ``summary.json``, machine info.

The same files for every backend: ``results.csv`` has one row per (run, scenario) with the varied
values, every config field, the training summary and the metrics as columns; ``summary.json``
the counts and failures. :func:`collect_results` reads every run's stored result back.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import platform
import socket
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from uuvrl.experiments.sweep.runner import RESULT_FILE, RUNS_DIR, read_json
from uuvrl.experiments.sweep.spec import RunSpec
from uuvrl.io import atomic_write_text, write_json
from uuvrl.learning.config import config_to_dict

BASE_COLUMNS = ("run_id", "status", "kind", "label", "task", "seed", "scenario", "error")
"""The first columns of ``results.csv``, in this order; the others follow as the rows give them."""


def _flatten(prefix: str, data: Any, out: dict[str, Any]) -> None:
    """Nested mappings into ``out`` under dotted keys; lists become JSON text (one cell)."""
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
    """A CSV cell as None (empty), bool, int, float or the text itself."""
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


def keeps_earlier_results(out_dir: str | Path, results: Sequence[Mapping[str, Any]]) -> bool:
    """Whether a sweep's ``results`` leave the folder's tables and report as they were: not one
    of them is ok, and the folder holds the ``results.csv`` of an earlier sweep (a sweep whose
    every run fails replaces nothing; the failures are in each run's ``error.json``)."""
    return not any(r.get("status") == "ok" for r in results) and (Path(out_dir) / "results.csv").exists()


def write_summary(out_dir: str | Path, results: Sequence[Mapping[str, Any]],
                  meta: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """``results.csv`` + ``summary.json`` (counts, failures with errors, meta) in ``out_dir``; the
    same form for every backend. Returns the summary; where :func:`keeps_earlier_results`, the
    files are left as they were and the summary says ``kept_earlier_results: true``."""
    out = Path(out_dir)
    failed = [{"run_id": r["run_id"], "error": r.get("error"), "traceback": r.get("traceback", "")}
              for r in results if r.get("status") != "ok"]
    summary = {"runs": len(results), "ok": sum(r.get("status") == "ok" for r in results),
               "failed": len(failed), "skipped": sum(bool(r.get("skipped")) for r in results),
               "failures": failed, "run_ids": [r["run_id"] for r in results], **dict(meta or {})}
    if keeps_earlier_results(out, results):
        return {**summary, "kept_earlier_results": True}
    write_rows_csv(out / "results.csv", result_rows(results))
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

"""The runner: one run or one seed batch, trained and evaluated into ``OUT/runs/RUN_ID``.

:func:`run_one` is the only worker of a single run: train into the run folder (resuming from
``checkpoint.safetensors`` when there is one), evaluate on the run's scenarios, and write
``result.json`` last, atomically; a run whose ``result.json`` matches its spec's fingerprint is
skipped (:func:`completed_result`). :func:`seed_batches` groups specs into units of work and
:func:`run_seed_batch` trains a unit of several seeds in one process. The ``*_safely`` wrappers
turn an exception into a ``failed`` result, so one broken run never stops a sweep.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import shutil
import socket
import time
import traceback
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from uuvrl.experiments.evaluation import evaluate, load_controller
from uuvrl.experiments.scenarios import load_scenario
from uuvrl.experiments.sweep.spec import RunSpec, as_spec
from uuvrl.experiments.timeseries import FILE_NAME as TIMESERIES_FILE
from uuvrl.experiments.timeseries import write_timeseries
from uuvrl.io import FileFormatError, check_path_name, write_json
from uuvrl.io import read_json as io_read_json
from uuvrl.learning.config import Config, config_to_dict

RESULT_FILE = "result.json"
"""Written last by :func:`run_one`: its presence (status ok, same fingerprint) marks a run done."""
RUNS_DIR = "runs"
"""The folder of a sweep that holds one folder per run."""


def run_dir_of(spec: RunSpec, out_dir: str | Path) -> Path:
    """The run folder of ``spec`` in the sweep folder ``out_dir``."""
    return Path(out_dir) / RUNS_DIR / spec.run_id


def read_json(path: Path) -> Any:
    """A JSON file's data (:func:`uuvrl.io.read_json`: errors name the file)."""
    return io_read_json(path)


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
    """``result.json``'s ``train``: episodes, mean reward per step over the last 10 % of them
    (``final_reward``), the best episode's, and the training wall time."""
    r = np.asarray(progress["mean_step_reward"], dtype=float)
    tail = r[-max(1, len(r) // 10):]
    return {"episodes": len(r), "final_reward": float(np.mean(tail)),
            "best_reward": float(np.max(r)), "wall_s": float(progress["wall_s"][-1])}


def _set_aside(path: Path) -> None:
    """Move an earlier ``result.json`` (of another spec, or of an attempt being redone) to
    ``result.previous.json``, so a rerun that fails loses no measured result."""
    if path.exists():
        path.replace(path.with_name(f"{path.stem}.previous{path.suffix}"))


def _start_run(spec: RunSpec, out_dir: str | Path) -> tuple[Path, dict[str, Any]]:
    """Make the run folder fresh for ``spec`` (a stale result of another spec is set aside as
    ``result.previous.json``); returns it and the result skeleton."""
    run_dir = run_dir_of(spec, out_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    fp = spec.fingerprint()
    # a checkpoint left by another spec in this folder is refused by the Trainer, naming the keys
    write_json(run_dir / "spec.json", {"spec": spec.to_dict(), "fingerprint": fp})
    started = time.time()
    attempt = {"pid": os.getpid(), "host": socket.gethostname(), "started": started}
    write_json(run_dir / "worker.json", attempt)
    (run_dir / "error.json").unlink(missing_ok=True)
    _set_aside(run_dir / RESULT_FILE)
    return run_dir, {"run_id": spec.run_id, "kind": spec.kind, "task": spec.task,
                     "params": dict(spec.params), "spec": spec.to_dict(), "fingerprint": fp,
                     "started": started, "worker": attempt}


def _evaluate_run(spec: RunSpec, run_dir: Path, result: dict[str, Any], t0: float) -> dict[str, Any]:
    """Evaluate the run's controller on ``spec.scenarios``, write ``result.json`` and return it."""
    if spec.kind == "train":
        from uuvrl.experiments.plotting import read_progress  # with matplotlib: only when needed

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
        sdir = run_dir / "eval" / check_path_name(sc.name, f"scenario name (of {name!r})")
        write_json(sdir / "metrics.json", metrics)
        write_timeseries(sdir / TIMESERIES_FILE, records[0])
        evals[sc.name] = {**metrics["mean"], "terminated_episodes":
                          sum(bool(e["terminated"]) for e in metrics["episodes"])}
    result.update(status="ok", error=None, scenarios=evals, wall_s=time.perf_counter() - t0,
                  finished=time.time(), skipped=False)
    write_json(run_dir / RESULT_FILE, result)
    return result


def run_one(spec: RunSpec | Mapping[str, Any], out_dir: str | Path) -> dict[str, Any]:
    """Train (resuming a checkpoint) and evaluate one spec into ``OUT/runs/RUN_ID``; returns the
    result also written to ``result.json``. A finished run with the same fingerprint is skipped."""
    spec = as_spec(spec)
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
    :class:`~uuvrl.learning.trainer.Trainer` with ``train.n_seeds``), then file each seed's folder
    under its own run id and evaluate it there. The batch trains in ``OUT/batches/FIRST_RUN_ID``
    and checkpoints every ``train.checkpoint_every`` episodes of its slowest seed: interrupted, it
    resumes from there (a checkpoint of another config, a damaged one, or none starts the batch
    again). Its finished seeds are each a complete run that later sweeps skip."""
    from uuvrl.learning.trainer import CHECKPOINT_FILE, Trainer

    specs = [as_spec(s) for s in units]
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
    cfg = dataclasses.replace(first, train=dataclasses.replace(first.train, n_seeds=len(specs)))
    trainer = None
    if (batch_dir / CHECKPOINT_FILE).exists():
        try:
            trainer = Trainer(cfg, batch_dir, resume=True)
        except FileFormatError as err:  # a checkpoint of another config, or a damaged file
            print(f"seed batch {specs[0].batch!r}: starting again ({err})", flush=True)
    if trainer is None:
        if batch_dir.exists():  # the leftovers of a batch interrupted before its first checkpoint
            shutil.rmtree(batch_dir)
        trainer = Trainer(cfg, batch_dir)
    resumed_from = [lane.episodes for lane in trainer.lanes_state] if trainer.resume else None
    trainer.run()
    train_wall_s = trainer.wall_offset_s + time.perf_counter() - t0
    del trainer
    batch_info = {"runs": [s.run_id for s in specs], "train_wall_s": train_wall_s,
                  "resumed_from_episodes": resumed_from}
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
    specs = [as_spec(s) for s in units]
    t0 = time.perf_counter()
    try:
        return run_seed_batch(specs, out_dir)
    except Exception as err:  # runs of the batch filed before the error stay done
        wall = time.perf_counter() - t0
        return [completed_result(spec, out_dir) or record_failure(spec, out_dir, err, wall) for spec in specs]


def run_safely(spec: RunSpec | Mapping[str, Any], out_dir: str | Path) -> dict[str, Any]:
    """:func:`run_one`, with any exception turned into a ``failed`` result (and ``error.json``)."""
    spec = as_spec(spec)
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
    """The ``failed`` result of ``spec``: ``error`` (type and message) and its traceback ``tb``."""
    return {"run_id": spec.run_id, "kind": spec.kind, "task": spec.task, "params": dict(spec.params),
            "spec": spec.to_dict(), "status": "failed", "error": error, "traceback": tb,
            "wall_s": wall_s, "skipped": False, "worker": {"pid": os.getpid(), "host": socket.gethostname()},
            "label": spec.label}

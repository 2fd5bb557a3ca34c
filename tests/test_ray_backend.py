"""The Ray backend on a local Ray (2 CPUs, this machine only): a 2x2 grid with a worker killed
mid-run still gives all four results, resumed from the checkpoint, identical in form and (same
seeds) in numbers to the local backend's; a seed batch is one Ray task; Tune's search."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import os
import signal
import threading
import time
from pathlib import Path
from typing import Any

import pytest

ray = pytest.importorskip("ray")

from uuvrl.experiments.sweep import (  # noqa: E402
    Progress,
    RayBackend,
    expand_grid,
    run_local,
    run_ray,
    run_specs,
    write_summary,
)

ROOT = Path(__file__).resolve().parents[1]
GRID = {
    "base": str(ROOT / "configs/paper/task1-td3.yaml"),
    "set": {"env.max_steps": 50, "train.episodes": 16, "train.checkpoint_every": 1,
            "algo.actor_hidden": [16, 16], "algo.critic_hidden": [16, 16], "algo.batch_size": 16,
            "algo.buffer_size": 1000, "algo.m_min": 100, "algo.warmup_steps": 100, "algo.updates_per_step": 1,
            "train.tensorboard": False},
    "grid": {"algo.tau": [0.005, 0.01]},
    "seeds": 2,
    "scenarios": ["task1-normal"],
}
TIMING = ("wall_s", "trained.wall_s")
"""Columns that may differ between two runs of the same spec."""


@pytest.fixture(scope="module")
def local_ray() -> Any:
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def _kill_one_mid_run(out: Path, stop: threading.Event, killed: list[str]) -> None:
    """Wait until some run has a checkpoint but is not finished, then SIGKILL its worker."""
    deadline = time.monotonic() + 1800  # the runs end first (stop); a loaded machine is slow
    while not stop.is_set() and time.monotonic() < deadline:
        for run in sorted((out / "runs").glob("*")) if (out / "runs").exists() else []:
            if ((run / "checkpoint.safetensors").exists() and (run / "worker.json").exists()
                    and not (run / "result.json").exists()):
                with (run / "progress.csv").open() as fh:
                    rows = sum(1 for _ in fh) - 1
                if 1 <= rows < 16:
                    pid = json.loads((run / "worker.json").read_text())["pid"]
                    os.kill(pid, signal.SIGKILL)
                    killed.append(run.name)
                    return
        time.sleep(0.02)


def _rows(path: Path) -> dict[str, dict[str, str]]:
    with path.open(newline="") as fh:
        return {r["run_id"]: {k: v for k, v in r.items() if k not in TIMING} for r in csv.DictReader(fh)}


def test_ray_grid_survives_a_killed_worker_and_matches_the_local_backend(local_ray: Any,
                                                                          tmp_path: Path) -> None:
    specs = expand_grid(GRID)
    assert len(specs) == 4
    out_ray, out_local = tmp_path / "ray", tmp_path / "local"
    stop, killed = threading.Event(), []
    killer = threading.Thread(target=_kill_one_mid_run, args=(out_ray, stop, killed), daemon=True)
    killer.start()
    try:
        ray_results = run_ray(specs, out_ray, cpus_per_run=1, max_retries=3, poll_s=0.2)
    finally:
        stop.set()
        killer.join()
    assert killed, "no run was caught mid-run to kill"
    assert [r["status"] for r in ray_results] == ["ok"] * 4, [r.get("error") for r in ray_results]
    victim = next(r for r in ray_results if r["run_id"] == killed[0])
    assert victim["resumed_from_episode"] is not None and victim["resumed_from_episode"] >= 1
    assert victim["train"]["episodes"] == 16

    local_results = run_local(specs, out_local, workers=2)
    write_summary(out_ray, ray_results, {"backend": "ray"})
    write_summary(out_local, local_results, {"backend": "local"})
    a, b = _rows(out_ray / "results.csv"), _rows(out_local / "results.csv")
    assert a.keys() == b.keys() and len(a) == 4
    for run_id in a:
        assert a[run_id].keys() == b[run_id].keys()
        assert a[run_id] == b[run_id], run_id  # same seeds, same numbers (the killed one too)
    sa = json.loads((out_ray / "summary.json").read_text())
    sb = json.loads((out_local / "summary.json").read_text())
    assert sa.keys() == sb.keys() and (sa["ok"], sa["failed"]) == (sb["ok"], sb["failed"]) == (4, 0)
    # the retried run restarted from its checkpoint: progress.csv holds each episode once
    with (out_ray / "runs" / killed[0] / "progress.csv").open() as fh:
        assert [int(r["episode"]) for r in csv.DictReader(fh)] == list(range(1, 17))


def test_a_seed_batch_is_one_ray_task(local_ray: Any, tmp_path: Path) -> None:
    # fakes defined here, so that Ray ships them by value (a test module is not importable there)
    def one(spec: Any, out: str) -> dict[str, Any]:
        import os

        return {"run_id": spec.run_id, "status": "ok", "wall_s": 0.0, "worker": {"pid": os.getpid()}}

    def batch(units: list[dict[str, Any]], out: str) -> list[dict[str, Any]]:
        import json
        import os
        from pathlib import Path

        ids = [u["run_id"] for u in units]
        (Path(out) / f"batch-call-{ids[0]}.json").write_text(json.dumps(ids))
        return [{"run_id": i, "status": "ok", "wall_s": 0.0, "worker": {"pid": os.getpid()},
                 "seed_batch": {"runs": ids}} for i in ids]

    batched = [dataclasses.replace(s, batch="b") for s in expand_grid({**GRID, "grid": {"algo.tau": [0.01]}})]
    single = expand_grid({**GRID, "grid": {"algo.tau": [0.02]}, "seeds": [0]})
    specs = [*batched, *single]
    backend = RayBackend(runner=one, batch_runner=batch, poll_s=0.05)
    results = run_specs(backend, specs, tmp_path, Progress(3, None, 1, io.StringIO()))
    calls = [json.loads(p.read_text()) for p in tmp_path.glob("batch-call-*.json")]
    assert calls == [[s.run_id for s in batched]]  # both seeds in one call of the batch runner
    assert [r["run_id"] for r in results] == [s.run_id for s in specs]
    assert results[0]["worker"]["pid"] == results[1]["worker"]["pid"] != os.getpid()
    assert "seed_batch" not in results[2]


def test_tune_search_averages_the_objective_over_seeds(local_ray: Any, tmp_path: Path) -> None:
    pytest.importorskip("ray.tune")
    from uuvrl.experiments.sweep import run_tune_search

    grid = {**{k: v for k, v in GRID.items() if k != "grid"},
            "set": {**GRID["set"], "env.max_steps": 20, "train.episodes": 3},
            "search": {"space": {"algo.tau": {"uniform": [0.002, 0.02]}}, "samples": 2, "seed": 1,
                       "metric": "trained.final_reward", "mode": "max"}}
    found = run_tune_search(grid, ROOT, tmp_path)
    trials = found["trials"]
    assert len(trials) == 2 and all(t["error"] is None and t["n_seeds"] == 2 for t in trials)
    assert trials[0]["objective"] >= trials[1]["objective"]
    with (tmp_path / "results.csv").open(newline="") as fh:
        rows = {r["run_id"]: r for r in csv.DictReader(fh)}
    assert len(rows) == 4 and {r["status"] for r in rows.values()} == {"ok"}
    for t in trials:
        ids = t["run_ids"].split(",")
        vals = [float(rows[i]["trained.final_reward"]) for i in ids]
        assert t["objective"] == pytest.approx(sum(vals) / 2)
        assert {rows[i]["seed"] for i in ids} == {"0", "1"}
        assert all(float(rows[i]["algo.tau"]) == pytest.approx(t["algo.tau"]) for i in ids)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert (summary["ok"], summary["failed"]) == (4, 0)

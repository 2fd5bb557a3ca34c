"""Sweeps: grid expansion and its errors, the summary table, the local backend (N processes, a
failed or dying run does not stop the others), skip-completed and resume from a checkpoint."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import os
import time
from pathlib import Path
from typing import Any

import pytest
import yaml

from uuvrl.cli import main
from uuvrl.experiments.sweep import (
    GridError,
    Progress,
    RunSpec,
    completed_result,
    expand_grid,
    failed_result,
    load_grid,
    result_rows,
    run_batch_safely,
    run_local,
    run_one,
    run_safely,
    run_seed_batch,
    search_table,
    seed_batches,
    write_summary,
)

ROOT = Path(__file__).resolve().parents[1]
TD3 = str(ROOT / "configs/paper/task1-td3.yaml")
TINY = {"env.max_steps": 20, "algo.actor_hidden": [16, 16], "algo.critic_hidden": [16, 16],
        "algo.batch_size": 16, "algo.bc_batch_size": 16, "algo.buffer_size": 400, "algo.m_min": 40,
        "algo.warmup_steps": 40, "algo.updates_per_step": 1, "train.checkpoint_every": 2,
        "train.tensorboard": False}
"""A training run of a few seconds (20-step episodes, 16-unit networks)."""


# ---- grid expansion ---------------------------------------------------------------------------
def test_grid_expands_the_product_with_seeds_and_scenarios() -> None:
    grid = {"base": TD3, "set": {"train.episodes": 7},
            "grid": {"algo.actor_lr": [1e-3, 3e-4], "algo.batch_size": [64, 100]},
            "seeds": 2, "scenarios": ["task1-normal", "task1-current"], "baselines": ["pid"]}
    specs = expand_grid(grid)
    train = [s for s in specs if s.kind == "train"]
    assert len(train) == 8 and len({s.run_id for s in specs}) == len(specs)
    combos = {(s.config().algo.actor_lr, s.config().algo.batch_size, s.config().train.seed) for s in train}
    assert combos == {(lr, b, seed) for lr in (1e-3, 3e-4) for b in (64, 100) for seed in (0, 1)}
    cfg = train[0].config()
    assert cfg.train.episodes == 7 and cfg.algo.name == "td3" and cfg.train.progress_bar is False
    assert all(s.scenarios == ("task1-normal", "task1-current") for s in specs)
    assert dict(train[0].params) == {"algo.actor_lr": 1e-3, "algo.batch_size": 64, "seed": 0}
    assert train[0].run_id == "actor_lr-0.001_batch_size-64_seed-0"
    pid = [s for s in specs if s.kind == "evaluate"]
    assert [(s.controller, s.task) for s in pid] == [("pid", "task1")]


def test_runs_list_and_a_base_axis_route_scenarios_by_task() -> None:
    grid = {"grid": {"base": [TD3, str(ROOT / "configs/paper/task2-ddpg.yaml")]},
            "runs": [{"algo.tau": 0.01}, {"algo.tau": 0.02}],
            "scenarios": ["task1-normal", "task2-fault"]}
    specs = expand_grid(grid)
    assert len(specs) == 4
    by_task = {(s.task, s.config().algo.tau): s.scenarios for s in specs}
    assert by_task[("task1", 0.01)] == ("task1-normal",)
    assert by_task[("task2", 0.02)] == ("task2-fault",)
    assert {s.config().algo.name for s in specs} == {"td3", "ddpg"}
    assert specs[0].run_id.startswith("base-task1-td3_tau-0.01")


@pytest.mark.parametrize(("grid", "match"), [
    ({"base": TD3, "gird": {}}, r"unknown key\(s\) \['gird'\]; allowed: name, base"),
    ({"base": TD3, "grid": {"algo.tau": 0.01}}, r"grid field 'algo.tau' must be a non-empty list"),
    ({"base": TD3, "grid": {"algo.tau": []}}, r"grid field 'algo.tau' must be a non-empty list"),
    ({"base": TD3, "grid": {"algo.tau": [0.1, 0.1]}}, r"'algo.tau' has repeated values"),
    ({"base": TD3, "grid": {"algo.batchsize": [64]}},
     r"run 1 \(algo.batchsize=64\): unknown config key 'algo.batchsize'; valid keys in 'algo'"),
    ({"base": TD3, "grid": {"algo.batch_size": ["many"]}}, r"'algo.batch_size': expected an integer"),
    ({"base": TD3, "grid": {"batch_size": [64]}}, r"'batch_size' must be a dotted section.key"),
    ({"base": TD3, "seeds": 0}, r"'seeds' must be a count in 1..1000"),
    ({"base": TD3, "seeds": [1, 1]}, r"'seeds' has repeated values"),
    ({"base": TD3, "scenarios": ["task1-storm"]}, r"unknown scenario 'task1-storm'"),
    ({"base": TD3, "scenarios": ["task2-normal"]},
     r"none of the scenarios \['task2-normal'\] is for its task"),
    ({"base": "nowhere.yaml"}, r"config file nowhere.yaml does not exist"),
    ({"base": TD3, "runs": [{}]}, r"runs\[0\] must be a non-empty mapping"),
    ({"base": TD3, "runs": [{"algo.tau": 0.01}, {"algo.tau": 0.01}]}, r"the same point twice"),
    ({"base": TD3, "evaluation": {"episodes": 0}}, r"evaluation.episodes must be an integer in 1..1000"),
    ({"base": TD3, "grid": {"train.seed": [1, 2]}}, r"give seeds with the top-level 'seeds' key"),
    ({}, r"nothing to run"),
    ({"base": TD3, "search": {"space": {"algo.tau": {"normal": [0, 1]}}}}, r"search.space.algo.tau must be"),
    ({"base": TD3, "search": {"space": {"algo.tau": {"loguniform": [0, 1]}}}}, r"needs lo > 0"),
])
def test_invalid_grids_name_the_problem(grid: dict[str, Any], match: str) -> None:
    with pytest.raises(GridError, match=match):
        expand_grid(grid, ROOT)


def test_grid_file_paths_are_relative_to_the_file_and_cli_reports_errors(tmp_path: Path, capsys) -> None:
    (tmp_path / "g.yaml").write_text(yaml.safe_dump(
        {"base": str(Path(os.path.relpath(TD3, tmp_path))), "grid": {"algo.tau": [0.01, 0.02]}}))
    _, specs = load_grid(tmp_path / "g.yaml")
    assert [s.base for s in specs] == [TD3, TD3]
    (tmp_path / "bad.yaml").write_text("base: x.yaml\ngrid: {algo.tua: [1]}\n")
    assert main(["sweep", str(tmp_path / "bad.yaml"), "--dry-run"]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_search_samples_reproducible_points_and_ranks_the_seed_mean() -> None:
    grid = {"base": TD3, "search": {"space": {"algo.actor_lr": {"loguniform": [1e-4, 1e-2]},
                                              "algo.batch_size": {"choice": [32, 64]}},
                                    "samples": 3, "seed": 5}, "seeds": 2}
    a, b = expand_grid(grid), expand_grid(grid)
    assert [s.run_id for s in a] == [s.run_id for s in b] and len(a) == 6
    lrs = [s.config().algo.actor_lr for s in a]
    assert all(1e-4 <= lr <= 1e-2 for lr in lrs) and len(set(lrs)) == 3
    rows = [{"kind": "train", "status": "ok", "trial": t, "seed": s, "return": 10.0 * t + s,
             "algo.actor_lr": lrs[2 * t]} for t in range(3) for s in range(2)]
    table = search_table(rows, "return", "max")
    assert [r["trial"] for r in table] == [2, 1, 0]
    assert table[0]["objective"] == pytest.approx(20.5) and table[0]["n_seeds"] == 2
    with pytest.raises(KeyError, match="search metric 'nope'"):
        search_table(rows, "nope")


# ---- the summary table ---------------------------------------------------------------------------
def _fake_ok(spec: RunSpec, ret: float) -> dict[str, Any]:
    metrics = {"return": ret, "thruster_usage_n": 100.0,
               "channels": {"z": {"mae_window": 0.1, "settling_time_s": None, "overshoot": 0.0}}}
    return {"run_id": spec.run_id, "kind": spec.kind, "task": spec.task, "params": dict(spec.params),
            "spec": spec.to_dict(), "status": "ok", "label": "TD3", "wall_s": 1.0,
            "scenarios": {"task1-normal": metrics, "task1-current": metrics},
            "train": {"episodes": 3, "final_reward": -1.5}}


def test_summary_has_config_columns_and_reports_failures(tmp_path: Path) -> None:
    specs = expand_grid({"base": TD3, "grid": {"algo.tau": [0.01, 0.02]}, "seeds": 1,
                         "scenarios": ["task1-normal", "task1-current"]})
    results = [_fake_ok(specs[0], -3.0), failed_result(specs[1], "RuntimeError: boom")]
    summary = write_summary(tmp_path, results, {"backend": "local"})
    assert (summary["ok"], summary["failed"]) == (1, 1)
    assert summary["failures"][0]["run_id"] == specs[1].run_id
    assert "boom" in summary["failures"][0]["error"]
    with (tmp_path / "results.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 3  # two scenarios of the ok run + the failed run
    assert {"algo.tau", "algo.actor_lr", "env.task", "seed", "scenario", "z.mae_window",
            "trained.final_reward", "trained.episodes"} <= set(rows[0])
    assert [r["algo.tau"] for r in rows] == ["0.01", "0.01", "0.02"]  # failed rows keep their config
    assert rows[0]["train.episodes"] == "400" and rows[0]["trained.episodes"] == "3"  # config vs done
    assert rows[2]["status"] == "failed" and "boom" in rows[2]["error"]
    assert result_rows(results)[0]["return"] == -3.0


# ---- the local backend (fake runners: no simulator, so no Numba compile per worker) --------------
def sleepy_runner(spec: RunSpec, out: str) -> dict[str, Any]:
    """Holds a worker for 0.4 s, then reports its process."""
    time.sleep(0.4)
    if dict(spec.params).get("algo.tau") == 0.03:
        raise RuntimeError("this run crashes")
    res = _fake_ok(spec, -1.0)
    res["worker"] = {"pid": os.getpid()}
    return res


def dying_runner(spec: RunSpec, out: str) -> dict[str, Any]:
    """Kills its own worker process: run tau=0.01 the first time only (like an OOM kill), run
    tau=0.09 every time."""
    mark = Path(out) / f"{spec.run_id}.attempt"
    tau = dict(spec.params).get("algo.tau")
    if tau == 0.09 or (tau == 0.01 and not mark.exists()):
        mark.write_text("1")
        os._exit(9)
    time.sleep(0.1)
    return _fake_ok(spec, -1.0)


def _specs(taus: list[float]) -> list[RunSpec]:
    return expand_grid({"base": TD3, "grid": {"algo.tau": taus}})


def test_local_backend_uses_n_processes_and_a_failed_run_does_not_stop_the_others(
        tmp_path: Path) -> None:
    import io

    specs = _specs([0.01, 0.02, 0.03, 0.04, 0.05, 0.06])
    stream = io.StringIO()
    results = run_local(specs, tmp_path, workers=2, runner=sleepy_runner,
                        progress=Progress(len(specs), tmp_path, 2, stream))
    assert [r["run_id"] for r in results] == [s.run_id for s in specs]
    status = {dict(s.params)["algo.tau"]: r["status"] for s, r in zip(specs, results)}
    assert status == {0.01: "ok", 0.02: "ok", 0.03: "failed", 0.04: "ok", 0.05: "ok", 0.06: "ok"}
    assert "this run crashes" in results[2]["error"]
    pids = {r["worker"]["pid"] for r in results if r["status"] == "ok"}
    assert len(pids) == 2 and os.getpid() not in pids
    log = stream.getvalue()
    assert "FAILED: RuntimeError: this run crashes" in log and "[6/6" not in log and "1 failed" in log
    assert "left]" in log


@pytest.mark.slow  # five worker processes start (~3 s each here)
def test_a_dead_worker_is_retried_in_a_fresh_pool(tmp_path: Path) -> None:
    import io

    specs = _specs([0.01, 0.02, 0.09])
    stream = io.StringIO()
    results = run_local(specs, tmp_path, workers=2, runner=dying_runner,
                        progress=Progress(3, tmp_path, 2, stream), retries=1)
    assert [r["status"] for r in results] == ["ok", "ok", "failed"]
    assert "worker process died" in results[2]["error"] and "after 1 retry" in results[2]["error"]
    assert "running 3 unfinished unit(s) again, each in its own process" in stream.getvalue()


# ---- the real runner: skip completed, resume from the checkpoint -------------------------------
def test_run_one_skips_completed_runs_and_resumes_from_the_checkpoint(tmp_path: Path) -> None:
    grid = {"base": TD3, "set": {**TINY, "train.episodes": 2}, "scenarios": ["task1-normal"]}
    (spec,) = expand_grid(grid)
    first = run_one(spec, tmp_path)
    run = tmp_path / "runs" / spec.run_id
    assert first["status"] == "ok" and first["skipped"] is False and first["train"]["episodes"] == 2
    assert (run / "eval/task1-normal/timeseries.csv").exists() and (run / "result.json").exists()
    mtime = (run / "progress.csv").stat().st_mtime_ns
    again = run_one(spec, tmp_path)
    assert again["skipped"] is True and (run / "progress.csv").stat().st_mtime_ns == mtime
    assert again["scenarios"] == first["scenarios"]
    # a config key added to uuvrl since the run (absent from its record) at its default: still done
    stored = json.loads((run / "result.json").read_text())
    stored["fingerprint"]["config"]["algo"].pop("tau")
    (run / "result.json").write_text(json.dumps(stored))
    assert run_one(spec, tmp_path)["skipped"] is True
    stored["fingerprint"]["config"]["algo"]["tau"] = 0.5  # a different value: not the same run
    (run / "result.json").write_text(json.dumps(stored))
    assert completed_result(spec, tmp_path) is None
    (run / "result.json").write_text(json.dumps({**stored, "fingerprint": spec.fingerprint()}))
    # the same run asked to go on to 4 episodes resumes at episode 2 (train.episodes may change)
    (longer,) = expand_grid({**grid, "set": {**TINY, "train.episodes": 4}})
    assert longer.run_id == spec.run_id
    before = (run / "result.json").read_bytes()
    res = run_one(longer, tmp_path)
    assert res["resumed_from_episode"] == 2 and res["train"]["episodes"] == 4
    assert (run / "result.previous.json").read_bytes() == before  # the earlier result set aside
    with (run / "progress.csv").open() as fh:
        assert [int(r["episode"]) for r in csv.DictReader(fh)] == [1, 2, 3, 4]
    # another config in the same folder is refused, naming the key, and reported as failed
    (other,) = expand_grid({**grid, "set": {**TINY, "train.episodes": 4, "algo.tau": 0.5}})
    bad = run_safely(RunSpec(**{**other.__dict__, "run_id": spec.run_id}), tmp_path)
    assert bad["status"] == "failed" and "algo.tau" in bad["error"]
    assert (run / "error.json").exists()


@pytest.mark.slow  # real training in a spawned worker (its own Numba compile)
def test_sweep_command_end_to_end_reports_a_failed_run(tmp_path: Path, capsys) -> None:
    grid = {"name": "tiny", "base": TD3, "set": {**TINY, "train.episodes": 2},
            "runs": [{"algo.tau": 0.01}, {"algo.tau": 0.02, "env.current": "no-such-current"}],
            "scenarios": ["task1-normal"], "baselines": ["pid"]}
    (tmp_path / "g.yaml").write_text(yaml.safe_dump(grid))
    out = tmp_path / "out"
    assert main(["sweep", str(tmp_path / "g.yaml"), "--workers", "1", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "FAILED tau-0.02" in err and "no-such-current" in err
    with (out / "results.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["run_id"], r["status"]) for r in rows] == [
        ("tau-0.01_seed-0", "ok"), ("tau-0.02_current-no-such-current_seed-0", "failed"),
        ("task1_pid", "ok")]
    report = (out / "REPORT.md").read_text()
    assert "## Failed runs" in report and "no-such-current" in report and "task1-normal" in report
    # a second call reruns only the failed run (it fails again) and skips the others
    assert main(["sweep", str(tmp_path / "g.yaml"), "--workers", "1", "--out", str(out)]) == 1
    assert "(2 skipped as done)" in capsys.readouterr().out


def long_runner(spec: RunSpec, out: str) -> dict[str, Any]:
    """Notes its worker's pid, then takes a minute."""
    (Path(out) / f"{spec.run_id}.pid").write_text(str(os.getpid()))
    time.sleep(60)
    return _fake_ok(spec, -1.0)


@pytest.mark.slow  # a Python process with two spawned workers
def test_sigterm_ends_the_workers_instead_of_waiting_for_their_runs(tmp_path: Path) -> None:
    import signal
    import subprocess
    import sys

    code = (f"import io, sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); import test_sweep as t; "
            "from uuvrl.experiments.sweep import Progress, run_local; "
            f"run_local(t._specs([0.01, 0.02, 0.03]), {str(tmp_path)!r}, 2, runner=t.long_runner, "
            "progress=Progress(3, None, 2, io.StringIO()))")
    proc = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while len(list(tmp_path.glob("*.pid"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.1)
    pids = [int(p.read_text()) for p in tmp_path.glob("*.pid")]
    assert len(pids) == 2, "workers did not start"
    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=30) != 0 and time.monotonic() - t0 < 30

    def alive(pid: int) -> bool:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        return True

    while any(alive(p) for p in pids) and time.monotonic() - t0 < 10:
        time.sleep(0.1)
    assert not any(alive(p) for p in pids)
    assert len(list(tmp_path.glob("*.pid"))) == 2  # the third run never started


# ---- seed batches ------------------------------------------------------------------------------
def _batched(specs: list[RunSpec], key: str = "b") -> list[RunSpec]:
    return [dataclasses.replace(s, batch=key) for s in specs]


def test_seed_batches_group_consecutive_seeds_of_one_key() -> None:
    grid = {"base": TD3, "set": {**TINY, "train.episodes": 2}, "seeds": [0, 1, 3, 4]}
    specs = _batched(expand_grid(grid))
    pid = RunSpec(run_id="pid", kind="evaluate", controller="pid", batch="b")
    units = seed_batches([*specs, pid, *expand_grid({**grid, "seeds": [2]})])
    seeds = [[u.config().train.seed if u.kind == "train" else u.run_id for u in unit] for unit in units]
    assert seeds == [[0, 1], [3, 4], ["pid"], [2]]  # a gap splits; unbatched and evaluate runs alone


def test_a_seed_batch_equals_its_single_runs_and_is_skipped_when_done(tmp_path: Path) -> None:
    grid = {"base": TD3, "set": {**TINY, "train.episodes": 4}, "seeds": [0, 1], "scenarios": ["task1-normal"]}
    specs = expand_grid(grid)
    batched = run_seed_batch(_batched(specs), tmp_path / "batch")
    singles = [run_one(s, tmp_path / "single") for s in specs]
    assert not (tmp_path / "batch" / "batches").exists()
    for b, s in zip(batched, singles):
        assert b["status"] == "ok" and b["seed_batch"]["runs"] == [sp.run_id for sp in specs]
        run = tmp_path / "batch" / "runs" / b["run_id"]
        for name in ("progress.csv", "actor.onnx", "config.yaml", "eval/task1-normal/metrics.json"):
            assert (run / name).exists(), name
        # the same learner: equal up to the rounding of batched matrix products
        assert b["scenarios"]["task1-normal"]["return"] == pytest.approx(
            s["scenarios"]["task1-normal"]["return"], rel=1e-6)
        assert b["train"]["final_reward"] == pytest.approx(s["train"]["final_reward"], rel=1e-6)
    # finished seeds are complete runs: a sweep skips them, and reruns only a removed one
    (tmp_path / "batch" / "runs" / specs[1].run_id / "result.json").unlink()
    again = run_local(_batched(specs), tmp_path / "batch", workers=1)
    assert [r["skipped"] for r in again] == [True, False]
    assert again[1]["scenarios"]["task1-normal"]["return"] == pytest.approx(
        batched[1]["scenarios"]["task1-normal"]["return"], rel=1e-6)


def test_an_interrupted_seed_batch_resumes_from_its_checkpoint(tmp_path: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    """Killed after episode 3 (checkpoint at 2), the batch's next run goes on from episode 2 and
    files the same runs as a batch never interrupted."""
    from uuvrl.learning.trainer import Trainer

    task2 = str(ROOT / "configs/paper/task2-td3.yaml")
    grid = {"base": task2, "set": {**TINY, "train.episodes": 4}, "seeds": [0, 1],
            "scenarios": ["task2-normal"]}
    specs = _batched(expand_grid(grid))
    straight = run_seed_batch(specs, tmp_path / "straight")
    record = Trainer._record

    def killed(self, end, bar):  # type: ignore[no-untyped-def]
        row = record(self, end, bar)
        if row is not None and end.lane == 0 and row.episode == 3:
            raise KeyboardInterrupt
        return row

    monkeypatch.setattr(Trainer, "_record", killed)
    for name in ("broken", "damaged"):
        with pytest.raises(KeyboardInterrupt):
            run_seed_batch(specs, tmp_path / name)
    monkeypatch.setattr(Trainer, "_record", record)
    assert not (tmp_path / "broken" / "runs").exists()
    ckpt = tmp_path / "damaged" / "batches" / specs[0].run_id / "checkpoint.safetensors"
    ckpt.write_bytes(ckpt.read_bytes()[:-100])  # a damaged checkpoint: the batch starts again
    resumed, again = run_seed_batch(specs, tmp_path / "broken"), run_seed_batch(specs, tmp_path / "damaged")
    assert straight[0]["seed_batch"]["resumed_from_episodes"] is None
    for a, b, c in zip(straight, resumed, again):
        assert b["status"] == "ok" and b["seed_batch"]["resumed_from_episodes"] == [2, 2]
        assert c["status"] == "ok" and c["seed_batch"]["resumed_from_episodes"] is None
        for r in (b, c):
            assert r["train"]["final_reward"] == a["train"]["final_reward"]
            assert r["scenarios"]["task2-normal"]["return"] == a["scenarios"]["task2-normal"]["return"]


def test_a_seed_batch_of_different_configs_names_the_run(tmp_path: Path) -> None:
    a = expand_grid({"base": TD3, "set": {**TINY, "train.episodes": 2}, "seeds": [0]})[0]
    b = expand_grid({"base": TD3, "set": {**TINY, "train.episodes": 2, "algo.tau": 0.5}, "seeds": [1]})[0]
    b = dataclasses.replace(b, run_id="other")
    with pytest.raises(ValueError, match="run other must equal"):
        run_seed_batch(_batched([a, b]), tmp_path)


def test_progress_counts_a_batched_seed_as_its_share_of_the_batch() -> None:
    prog = Progress(8, None, 2, io.StringIO())
    batch = {"runs": ["a", "b", "c", "d"]}
    for rid in "abcd":
        prog.update({"status": "ok", "run_id": rid, "wall_s": 400.0, "seed_batch": batch})
    prog.update({"status": "ok", "run_id": "pid", "wall_s": 100.0})
    # per-run times 100 (a quarter of the batch each) and 100: 3 runs left on 2 workers
    assert prog.eta_s() == pytest.approx(100.0 * 3 / 2)


def test_a_failing_seed_batch_reports_each_run_failed_with_its_error(tmp_path: Path) -> None:
    grid = {"base": TD3, "set": {**TINY, "train.episodes": 2}, "seeds": [0, 1]}
    # a scenario that vanished after the grid was checked: the batch trains, then evaluation fails
    specs = [dataclasses.replace(s, scenarios=("no-such-scenario",)) for s in expand_grid(grid)]
    res = run_batch_safely(_batched(specs), tmp_path)
    assert [r["status"] for r in res] == ["failed", "failed"]
    assert all("no-such-scenario" in r["error"] for r in res)
    assert all((tmp_path / "runs" / r["run_id"] / "error.json").exists() for r in res)

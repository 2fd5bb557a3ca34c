"""The backend registry and protocol: names are looked up in BACKENDS only, the driver skips
completed runs and hands the rest over as units (seed batches together), and a backend added to
the registry is used by run_sweep and ``uuvrl sweep`` like the built-in ones."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pytest
import yaml

from uuvrl.cli import main
from uuvrl.experiments.sweep import (
    BACKENDS,
    BackendOptions,
    LocalBackend,
    Progress,
    RayBackend,
    RunSpec,
    SearchBackend,
    SweepBackend,
    expand_grid,
    get_backend,
    run_dir_of,
    run_specs,
    run_sweep,
)
from uuvrl.io import write_json

ROOT = Path(__file__).resolve().parents[1]
TD3 = str(ROOT / "configs/paper/task1-td3.yaml")


def _fake_ok(spec: RunSpec, unit: Sequence[RunSpec]) -> dict[str, Any]:
    """A finished run's result without training: one scenario, a training summary, the unit."""
    metrics = {"return": -2.0, "thruster_usage_n": 3.0, "channels": {"z": {"mae_window": 0.1}}}
    res = {"run_id": spec.run_id, "kind": spec.kind, "task": spec.task, "params": dict(spec.params),
           "spec": spec.to_dict(), "status": "ok", "error": None, "wall_s": 1.0, "skipped": False,
           "label": "TD3", "scenarios": {"task1-normal": metrics},
           "train": {"episodes": 2, "final_reward": -1.5}, "worker": {"pid": os.getpid()}}
    if len(unit) > 1:
        res["seed_batch"] = {"runs": [s.run_id for s in unit]}
    return res


@dataclasses.dataclass
class RecordingBackend:
    """Trains nothing: notes the units it is given and files a fake result per spec."""

    units: list[list[str]] = dataclasses.field(default_factory=list)
    name = "recording"

    def run(self, units: Sequence[Sequence[RunSpec]], out_dir: Path,
            progress: Progress) -> list[dict[str, Any]]:
        progress.workers = 1
        results = []
        for unit in units:
            self.units.append([s.run_id for s in unit])
            for spec in unit:
                results.append(_fake_ok(spec, unit))
                write_json(run_dir_of(spec, out_dir) / "result.json", results[-1])
                progress.update(results[-1], running=0)
        return results


def _batched_specs() -> list[RunSpec]:
    """Three seeds of one batch key and one unbatched run."""
    grid = {"base": TD3, "grid": {"algo.tau": [0.01]}, "seeds": 3, "scenarios": ["task1-normal"]}
    batched = [dataclasses.replace(s, batch="b") for s in expand_grid(grid)]
    return [*batched, *expand_grid({**grid, "grid": {"algo.tau": [0.02]}, "seeds": [0]})]


def test_get_backend_knows_the_registered_names_and_lists_them_for_an_unknown_one() -> None:
    assert list(BACKENDS)[:2] == ["local", "ray"]
    local = get_backend("local", BackendOptions(workers=3))
    assert isinstance(local, LocalBackend) and local.name == "local" and local.slots() == 3
    ray = get_backend("ray", BackendOptions(workers=2, address="auto", cpus_per_run=0.5))
    assert isinstance(ray, RayBackend)
    assert (ray.name, ray.address, ray.num_cpus, ray.cpus_per_run) == ("ray", "auto", 2, 0.5)
    with pytest.raises(ValueError, match=r"--backend 'slurm' is not known; allowed: local, ray"):
        get_backend("slurm")
    # only Ray brings its own search engine (Ray Tune); the local one runs sampled points
    assert isinstance(ray, SearchBackend) and not isinstance(local, SearchBackend)


def test_the_driver_skips_completed_runs_and_hands_over_seed_batches_as_units(tmp_path: Path) -> None:
    specs = _batched_specs()
    done = specs[0]  # seed 0 of the batch finished earlier: the batch goes on with seeds 1 and 2
    write_json(run_dir_of(done, tmp_path) / "result.json",
               {**_fake_ok(done, [done]), "fingerprint": done.fingerprint()})
    backend = RecordingBackend()
    results = run_specs(backend, specs, tmp_path, Progress(len(specs), None, 1, io.StringIO()))
    assert backend.units == [[specs[1].run_id, specs[2].run_id], [specs[3].run_id]]
    assert [r["run_id"] for r in results] == [s.run_id for s in specs]
    assert [r["skipped"] for r in results] == [True, False, False, False]


def test_a_result_the_backend_lost_is_reported_as_a_failed_run(tmp_path: Path) -> None:
    class Forgetful(RecordingBackend):
        def run(self, units, out_dir, progress):
            return super().run(units, out_dir, progress)[1:]

    specs = _batched_specs()[3:] + _batched_specs()[:1]
    results = run_specs(Forgetful(), specs, tmp_path, Progress(2, None, 1, io.StringIO()))
    assert [r["status"] for r in results] == ["failed", "ok"]
    assert "the recording backend returned no result" in results[0]["error"]


def test_a_registered_backend_runs_a_sweep_and_the_cli_offers_it(tmp_path: Path, monkeypatch,
                                                                 capsys) -> None:
    made: list[tuple[BackendOptions, RecordingBackend]] = []

    def factory(options: BackendOptions) -> SweepBackend:
        made.append((options, RecordingBackend()))
        return made[-1][1]

    monkeypatch.setitem(BACKENDS, "recording", factory)
    specs = _batched_specs()
    results, summary = run_sweep(specs, tmp_path / "api", "recording", workers=2)
    assert made[0][0] == BackendOptions(workers=2) and len(made[0][1].units) == 2
    assert summary["backend"] == "recording" and (summary["ok"], summary["failed"]) == (4, 0)
    assert len(results) == 4 and (tmp_path / "api" / "specs.json").exists()

    grid = {"name": "g", "base": TD3, "grid": {"algo.tau": [0.01, 0.02]}, "scenarios": ["task1-normal"]}
    (tmp_path / "g.yaml").write_text(yaml.safe_dump(grid))
    out = tmp_path / "cli"
    assert main(["sweep", str(tmp_path / "g.yaml"), "--backend", "recording", "--workers", "3",
                 "--out", str(out)]) == 0
    assert made[1][0] == BackendOptions(workers=3) and made[1][1].units == [["tau-0.01_seed-0"],
                                                                           ["tau-0.02_seed-0"]]
    assert "on the recording backend" in capsys.readouterr().err
    assert json.loads((out / "summary.json").read_text())["backend"] == "recording"
    with (out / "results.csv").open(newline="") as fh:
        assert [r["run_id"] for r in csv.DictReader(fh)] == ["tau-0.01_seed-0", "tau-0.02_seed-0"]
    with pytest.raises(SystemExit):  # argparse: not a registered name
        main(["sweep", str(tmp_path / "g.yaml"), "--backend", "slurm"])
    assert "invalid choice: 'slurm'" in capsys.readouterr().err


# ---- the local backend runs a seed batch as one unit, in one worker ---------------------------
def one_runner(spec: RunSpec, out: str) -> dict[str, Any]:
    """A single run's fake result."""
    return _fake_ok(spec, [spec])


def batch_runner(units: list[dict[str, Any]], out: str) -> list[dict[str, Any]]:
    """A seed batch's fake results, noting the call (one file per call)."""
    specs = [RunSpec.from_dict(u) for u in units]
    (Path(out) / f"batch-call-{specs[0].run_id}.json").write_text(json.dumps([s.run_id for s in specs]))
    return [_fake_ok(s, specs) for s in specs]


def test_the_local_backend_runs_a_seed_batch_in_one_worker_call(tmp_path: Path) -> None:
    specs = _batched_specs()
    backend = LocalBackend(workers=1, runner=one_runner, batch_runner=batch_runner)
    results = run_specs(backend, specs, tmp_path, Progress(4, None, 1, io.StringIO()))
    calls = [json.loads(p.read_text()) for p in tmp_path.glob("batch-call-*.json")]
    assert calls == [[s.run_id for s in specs[:3]]]
    assert [r["run_id"] for r in results] == [s.run_id for s in specs]
    assert len({r["worker"]["pid"] for r in results}) == 1 and results[0]["worker"]["pid"] != os.getpid()
    assert "seed_batch" not in results[3]

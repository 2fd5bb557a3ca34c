"""Damaged or failing inputs cost no data: checksummed checkpoints and actors, resumes that write
nothing before they go on, sweeps whose every run fails, and names that cannot leave ``--out``."""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import torch

from test_train import SMALL, small_config
from uuvrl.cli import main
from uuvrl.controllers.policy import OnnxPolicy
from uuvrl.experiments.evaluation import load_controller
from uuvrl.experiments.report import render_sweep_report
from uuvrl.experiments.sweep import (
    GridError,
    RunSpec,
    expand_grid,
    failed_result,
    record_failure,
    run_dir_of,
    run_sweep,
    write_json,
)
from uuvrl.io import FileFormatError, check_path_name
from uuvrl.learning.checkpoint import CheckpointError
from uuvrl.learning.config import load_config
from uuvrl.learning.export import export_onnx, load_actor, onnx_checksums, save_actor, write_policy_json
from uuvrl.learning.networks import Actor
from uuvrl.learning.trainer import Trainer
from uuvrl.policy_file import read_policy_file

ROOT = Path(__file__).resolve().parents[1]
small = small_config  # the default test run's small IL-TD3 run (tests/test_train.py)


def files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


def flip_tensor_bytes(raw: bytes, n: int = 64) -> bytes:
    """``raw`` (a safetensors file) with ``n`` bytes in the middle of its tensor data inverted."""
    out = bytearray(raw)
    start = 8 + int.from_bytes(raw[:8], "little")
    mid = start + (len(raw) - start) // 2
    assert mid + n <= len(raw)
    for i in range(mid, mid + n):
        out[i] ^= 0xFF
    return bytes(out)


def flip_header_digit(raw: bytes) -> bytes:
    """``raw`` with the first offset in its JSON header changed (the header still parses)."""
    n = int.from_bytes(raw[:8], "little")
    header = raw[8:8 + n].decode()
    m = re.search(r'"data_offsets":\[(\d+),(\d+)\]', header)
    assert m is not None
    end = int(m.group(2))
    changed = header[:m.start(2)] + str(end - 4).rjust(len(m.group(2))) + header[m.end(2):]
    return raw[:8] + changed.encode() + raw[8 + n:]


DAMAGE: dict[str, Callable[[bytes], bytes]] = {
    "flipped tensor bytes": flip_tensor_bytes,
    "header": flip_header_digit,
    "truncated": lambda raw: raw[: len(raw) * 2 // 3],
}


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A two-episode run folder (checkpoint at episode 2), copied by each test that damages it."""
    run = tmp_path_factory.mktemp("trained") / "run"
    Trainer(small("train.episodes=2"), run).run()
    return run


def copy_run(src: Path, dest: Path) -> Path:
    dest.mkdir()
    for name, data in files(src).items():
        (dest / name).write_bytes(data)
    return dest


# ---- checkpoints -------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", list(DAMAGE))
def test_a_damaged_checkpoint_is_refused_naming_it_and_the_run_folder_stays(
        trained: Path, tmp_path: Path, kind: str, capsys: pytest.CaptureFixture[str]) -> None:
    run = copy_run(trained, tmp_path / "run")
    ckpt = run / "checkpoint.safetensors"
    ckpt.write_bytes(DAMAGE[kind](ckpt.read_bytes()))
    before = files(run)
    with pytest.raises(CheckpointError, match=re.escape(str(ckpt))):
        Trainer(small("train.episodes=4"), run, resume=True)
    assert main(["train", "--resume", "--out", str(run), "--episodes", "4"]) == 2
    err = capsys.readouterr().err
    assert str(ckpt) in err and "Traceback" not in err
    assert files(run) == before


def test_checkpoint_checksum_covers_tensor_data(trained: Path) -> None:
    # flipped tensor bytes leave a file that safetensors reads without complaint: only the
    # checksum tells (this is what resumed with exit 0 and other numbers before)
    from safetensors import safe_open

    from uuvrl.learning.checkpoint import load

    raw = (trained / "checkpoint.safetensors").read_bytes()
    damaged = trained.parent / "damaged.safetensors"
    damaged.write_bytes(flip_tensor_bytes(raw))
    with safe_open(str(damaged), framework="pt") as fh:
        assert len(list(fh.keys())) > 10
    with pytest.raises(CheckpointError, match=r"damaged\.safetensors: damaged"):
        load(damaged)
    tensors, meta = load(trained / "checkpoint.safetensors")
    assert meta["episode"] == 2 and tensors


# ---- resumes that fail write nothing -------------------------------------------------------------
def test_a_resume_that_fails_in_its_first_episode_leaves_config_and_progress(
        trained: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    run = copy_run(trained, tmp_path / "run")
    before = files(run)
    # every check passes; TensorBoard on (a resumable key), so the resume has events to write
    trainer = Trainer(small("train.episodes=4", "train.tensorboard=true"), run, resume=True)

    def failing(self: Trainer) -> None:
        raise RuntimeError("the physics went non-finite")

    monkeypatch.setattr(Trainer, "run_episode", failing)
    with pytest.raises(RuntimeError, match="non-finite"):
        trainer.run()
    assert files(run) == before  # config.yaml still says 2 episodes, progress.csv holds both rows
    assert not (run / "tb").exists()
    monkeypatch.undo()
    Trainer(small("train.episodes=3", "train.tensorboard=true"), run, resume=True).run()
    assert load_config(run / "config.yaml").train.episodes == 3  # the run still goes on
    assert list((run / "tb").iterdir())
    assert len((run / "progress.csv").read_text().splitlines()) == 4


@pytest.mark.parametrize(("content", "match"), [
    (b"", r"empty \(no header"),
    (b"episode,env_steps\r\n", r"line 1: header"),
    ("episode,env_steps,phase,mean_step_reward,episode_return,bc_loss,critic_loss,actor_loss,"
     "mean_q,wall_s\r\n1,20,imitation,-1.0,-20.0,0.1,nan,nan,nan,0.5\r\n", r"holds 1 episodes but the "
     r"checkpoint is at episode 2"),
    (b"\xff\xfe\x00garbage", r"not a UTF-8 text file"),
])
def test_an_empty_or_damaged_progress_file_refuses_the_resume(
        trained: Path, tmp_path: Path, content: str | bytes, match: str,
        capsys: pytest.CaptureFixture[str]) -> None:
    run = copy_run(trained, tmp_path / "run")
    progress = run / "progress.csv"
    progress.write_bytes(content if isinstance(content, bytes) else content.encode())
    before = files(run)
    with pytest.raises(FileFormatError, match=re.escape(str(progress)) + ".*" + match):
        Trainer(small("train.episodes=4"), run, resume=True)
    assert main(["train", "--resume", "--out", str(run), "--episodes", "4"]) == 2
    err = capsys.readouterr().err
    assert "progress.csv" in err and "Traceback" not in err and "IndexError" not in err
    assert files(run) == before


def test_rows_past_the_checkpoint_are_dropped_even_half_written(trained: Path, tmp_path: Path) -> None:
    # a kill -9 while a row was being appended leaves a partial line after the checkpoint's rows
    run = copy_run(trained, tmp_path / "run")
    with (run / "progress.csv").open("a") as fh:
        fh.write("3,60,rl,-0.")
    Trainer(small("train.episodes=3"), run, resume=True).run()
    rows = (run / "progress.csv").read_text().splitlines()
    assert [r.split(",")[0] for r in rows[1:]] == ["1", "2", "3"]
    assert len(rows[3].split(",")) == 10


# ---- exported actors ----------------------------------------------------------------------------
def policy_folder(folder: Path, with_checksum: bool = True) -> Path:
    """A folder with a small actor's actor.safetensors, actor.onnx and policy.json."""
    folder.mkdir()
    torch.manual_seed(0)
    actor = Actor(6, 4, (16, 16))
    save_actor(actor, folder / "actor.safetensors")
    sha = export_onnx(actor, [60.0] * 4, folder / "actor.onnx")
    meta = json.loads((ROOT / "results/preset-task1-il-td3/policy.json").read_text())
    if with_checksum:
        meta.update(onnx_checksums("actor.onnx", sha))
    write_policy_json(meta, folder / "policy.json")
    return folder


def test_actor_files_carry_checksums_and_load(tmp_path: Path) -> None:
    run = policy_folder(tmp_path / "p")
    assert read_policy_file(run).extra["sha256"]["actor.onnx"] == \
        __import__("hashlib").sha256((run / "actor.onnx").read_bytes()).hexdigest()
    assert load_controller(run).controller is not None
    assert load_controller(run, backend="onnx").controller is not None
    assert load_actor(run / "actor.safetensors").obs_dim == 6


@pytest.mark.parametrize("name", ["actor.safetensors", "actor.onnx"])
def test_an_actor_with_flipped_bytes_is_refused_naming_the_file(
        tmp_path: Path, name: str, capsys: pytest.CaptureFixture[str]) -> None:
    run = policy_folder(tmp_path / "p")
    path = run / name
    raw = bytearray(path.read_bytes())
    if name == "actor.safetensors":
        raw = bytearray(flip_tensor_bytes(bytes(raw)))
    else:  # inside a weight matrix's bytes: the model still parses and runs
        import onnx

        weights = next(t for t in onnx.load(str(path)).graph.initializer if t.name == "W1").raw_data
        at = bytes(raw).find(weights)
        assert at > 0
        for i in range(at + 8, at + 72):
            raw[i] ^= 0x01
    path.write_bytes(bytes(raw))
    backend = "onnx" if name == "actor.onnx" else "auto"
    with pytest.raises(FileFormatError, match=re.escape(str(path)) + ": damaged"):
        load_controller(run, backend=backend)
    scenario = "task1-normal"
    assert main(["evaluate", "--controller", str(run if name != "actor.onnx" else path),
                 "--scenario", scenario, "--out", str(tmp_path / "eval")]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "Traceback" not in err


@pytest.mark.parametrize("name", ["actor.safetensors", "actor.onnx"])
def test_an_unreadable_actor_is_a_file_format_error_not_a_library_one(tmp_path: Path, name: str) -> None:
    run = policy_folder(tmp_path / "p", with_checksum=False)  # an older folder: no checksums
    path = run / name
    path.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])
    loader = (lambda: load_actor(path)) if name == "actor.safetensors" else (
        lambda: OnnxPolicy(path, read_policy_file(run)))
    with pytest.raises(FileFormatError, match=re.escape(str(path)) + ": not a readable"):
        loader()


def test_committed_actors_without_checksums_still_load() -> None:
    torch_files = sorted((ROOT / "results").rglob("actor.safetensors"))
    onnx_files = sorted((ROOT / "results").rglob("actor.onnx"))
    assert torch_files and onnx_files
    for path in torch_files:
        load_actor(path)
    without = 0
    for path in onnx_files:  # older ones carry no checksum, newer ones do (and it is checked)
        policy = read_policy_file(path.parent)
        without += "sha256" not in policy.extra
        OnnxPolicy(path, policy)
    assert without > 0  # the files written before checksums are among them


# ---- sweeps ----------------------------------------------------------------------------------
class FakeBackend:
    """Runs nothing: each run's result is ``ok`` (written to its result.json) or ``failed``."""

    name = "fake"

    def __init__(self, ok: bool) -> None:
        self.ok = ok

    def run(self, units: Any, out_dir: Path, progress: Any) -> list[dict[str, Any]]:
        results = []
        for spec in (s for unit in units for s in unit):
            run = run_dir_of(spec, out_dir)
            run.mkdir(parents=True, exist_ok=True)
            (run / "result.json").unlink(missing_ok=True)
            if self.ok:
                res = {**failed_result(spec, ""), "status": "ok", "error": None, "label": "TD3",
                       "fingerprint": spec.fingerprint(), "scenarios": {}}
                write_json(run / "result.json", res)
            else:
                try:
                    raise RuntimeError("boom")
                except RuntimeError as err:
                    res = record_failure(spec, out_dir, err, 0.1)
            results.append(res)
        return results


def test_a_sweep_whose_runs_all_fail_keeps_the_earlier_results(tmp_path: Path) -> None:
    td3 = str(ROOT / "configs/paper/task1-td3.yaml")
    first = expand_grid({"base": td3, "grid": {"algo.tau": [0.01, 0.02]}})
    _, summary = run_sweep(first, tmp_path, FakeBackend(ok=True))
    render_sweep_report(tmp_path)
    assert summary["ok"] == 2
    before = {n: (tmp_path / n).read_bytes() for n in ("results.csv", "REPORT.md", "summary.json")}
    # the same runs with another config: each fails
    again = expand_grid({"base": td3, "grid": {"algo.tau": [0.01, 0.02]}, "set": {"algo.gamma": 0.9}})
    _, summary = run_sweep(again, tmp_path, FakeBackend(ok=False))
    render_sweep_report(tmp_path)
    assert summary["failed"] == 2 and summary["kept_earlier_results"] is True
    assert {n: (tmp_path / n).read_bytes() for n in before} == before
    # one run that succeeds makes the sweep's table and report new again
    _, summary = run_sweep(again[:1], tmp_path, FakeBackend(ok=True))
    render_sweep_report(tmp_path)
    assert "kept_earlier_results" not in summary
    assert (tmp_path / "results.csv").read_bytes() != before["results.csv"]
    assert "1 ok, 1 failed" in (tmp_path / "REPORT.md").read_text()


# ---- names that become folders -------------------------------------------------------------------
@pytest.mark.parametrize("name", ["../escaped", "a/b", "..", ".", "", "a\\b", "x\0y"])
def test_run_ids_and_names_that_could_leave_the_output_folder_are_refused(name: str) -> None:
    with pytest.raises(GridError, match="run id"):
        RunSpec(run_id=name)
    with pytest.raises(GridError, match="run id"):
        RunSpec.from_dict({"run_id": name, "kind": "evaluate", "controller": "pid"})
    with pytest.raises(ValueError, match="scenario name"):
        check_path_name(name, "scenario name")
    assert check_path_name("task1-normal..v2", "scenario name") == "task1-normal..v2"


# ---- kill -9, then --resume: the numbers of a straight run ---------------------------------------
KILLER = """
import os, signal, sys
from pathlib import Path
from uuvrl.learning import run_folder, trainer
from uuvrl.learning.config import apply_overrides, load_config

how, out, root = sys.argv[1], sys.argv[2], sys.argv[3]
cfg = apply_overrides(load_config(Path(root) / "configs/paper/task1-il-td3.yaml"), sys.argv[4:])
append, save = trainer.append_progress, trainer.Trainer.save_checkpoint

def die():
    os.kill(os.getpid(), signal.SIGKILL)

def half_row(path, row):  # the 5th row cut off mid-line (checkpoint at 4)
    if row.episode == 5:
        with path.open("a") as fh:
            fh.write("5,100,rl,-0.")
            fh.flush()
        die()
    append(path, row)

def checkpoint_then_die(self, wall_s):  # dies while writing the checkpoint of episode 4
    if self.episode == 4:
        (self.run_dir / ".checkpoint.safetensors.1.x.tmp").write_bytes(b"partial")
        die()
    save(self, wall_s)

t = trainer.Trainer(cfg, out)
if how == "mid-row":
    trainer.append_progress = half_row
elif how == "mid-checkpoint":
    trainer.Trainer.save_checkpoint = checkpoint_then_die
else:  # between episodes: at the start of the 4th (checkpoint at 2, rows 1..3 written)
    real, n = t.run_episode, [0]
    def dying():
        n[0] += 1
        if n[0] == 4:
            die()
        return real()
    t.run_episode = dying
t.run()
"""


@pytest.fixture(scope="module")
def straight(tmp_path_factory: pytest.TempPathFactory) -> Path:
    run = tmp_path_factory.mktemp("straight") / "run"
    Trainer(small("train.episodes=5"), run).run()
    return run


@pytest.mark.slow  # one python process per case (torch import, Numba cache)
@pytest.mark.parametrize("how", ["between-episodes", "mid-row", "mid-checkpoint"])
def test_kill_9_then_resume_equals_a_straight_run(straight: Path, tmp_path: Path, how: str) -> None:
    import os
    import signal
    import subprocess
    import sys

    run = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    proc = subprocess.run([sys.executable, "-c", KILLER, how, str(run), str(ROOT), *SMALL,
                           "train.episodes=5"], env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    assert not (run / "actor.onnx").exists()
    Trainer(small("train.episodes=5"), run, resume=True).run()

    def numbers(folder: Path) -> list[list[str]]:
        rows = [r.split(",") for r in (folder / "progress.csv").read_text().splitlines()]
        return [r[:-1] for r in rows]  # all but wall_s

    assert numbers(run) == numbers(straight) and len(numbers(run)) == 6
    assert (run / "actor.onnx").read_bytes() == (straight / "actor.onnx").read_bytes()
    a, b = load_actor(run / "actor.safetensors"), load_actor(straight / "actor.safetensors")
    assert all(torch.equal(x, y) for x, y in zip(a.parameters(), b.parameters()))

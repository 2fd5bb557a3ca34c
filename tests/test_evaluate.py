"""`uuvrl evaluate` and `uuvrl demo`: files, metrics, and errors that say what is wrong."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from uuvrl.cli import main
from uuvrl.experiments.evaluation import evaluate, load_controller
from uuvrl.experiments.scenarios import load_scenario

TINY = ["--set", "env.max_steps=50", "--set", "train.progress_bar=false", "--set", "train.tensorboard=false"]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("runs") / "tiny"
    assert main(["train", "configs/paper/task1-il-td3.yaml", "--episodes", "3", "--out", str(out),
                 "--set", "algo.m_min=100", *TINY]) == 0
    return out


def test_evaluate_pid_writes_metrics_series_and_plot(tmp_path: Path) -> None:
    args = ["evaluate", "--controller", "pid", "--scenario", "task1-current", "--out", str(tmp_path)]
    assert main(args) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["label"] == "PID" and m["window_s"] == [10.0, 60.0]
    z = m["mean"]["channels"]["z"]
    assert 0 < z["mae_window"] < 0.5  # the PID holds depth under the paper's current
    assert set(m["mean"]["channels"]) == {"z", "phi", "theta"}
    header = (tmp_path / "timeseries.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "t_s" and "z" in header
    assert (tmp_path / "response.png").stat().st_size > 10_000


def test_evaluate_run_folder_and_onnx_agree(tiny_run: Path, tmp_path: Path) -> None:
    sc = load_scenario("task1-normal")
    _, from_run = evaluate(load_controller(tiny_run), sc)
    _, from_onnx = evaluate(load_controller(tiny_run / "actor.onnx"), sc)
    a = from_run["mean"]["channels"]["z"]["mae_window"]
    b = from_onnx["mean"]["channels"]["z"]["mae_window"]
    assert a == pytest.approx(b, rel=1e-3)  # torch and ONNX Runtime fly the same actor
    assert main(["evaluate", "--controller", str(tiny_run), "--scenario", "task1-normal",
                 "--compare", "pid", "--out", str(tmp_path)]) == 0
    both = json.loads((tmp_path / "metrics.json").read_text())
    assert set(both) == {"IL-TD3", "PID"}
    assert (tmp_path / "timeseries_pid.csv").exists()


def test_evaluate_several_episodes_with_sensor_noise(tiny_run: Path, tmp_path: Path) -> None:
    f = tmp_path / "noisy.yaml"
    f.write_text("task: depth-attitude\nobs_noise_std: 0.05\nduration_s: 20\n")
    # the policy sees the noisy observation (the PID reads the true state from info)
    _, m = evaluate(load_controller(tiny_run), load_scenario(f), episodes=3)
    maes = [e["channels"]["z"]["mae"]["scenario"] for e in m["episodes"]]
    assert len(set(maes)) == 3  # each episode draws its own noise
    assert m["mean"]["channels"]["z"]["mae_window"] == pytest.approx(np.mean(maes))


def test_evaluate_errors(tiny_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["evaluate", "--controller", str(tiny_run), "--scenario", "task2-normal",
                 "--out", str(tmp_path)]) == 2
    assert "trained for task 'depth-attitude'" in capsys.readouterr().err
    assert main(["evaluate", "--controller", "nothing-here", "--scenario", "task1-normal"]) == 2
    err = capsys.readouterr().err
    assert "unknown controller 'nothing-here'" in err and "'pid', 'pid-tuned', 'lqr', 'mpc'" in err
    assert main(["evaluate", "--controller", "pid", "--scenario", "task9"]) == 2
    assert "unknown scenario 'task9'" in capsys.readouterr().err


@pytest.mark.parametrize("learner", ["residual-td3", "il-td3"])
def test_demo_small(tmp_path: Path, learner: str) -> None:
    assert main(["demo", "--learner", learner, "--episodes", "3", "--imitation-episodes", "2",
                 "--out", str(tmp_path), *TINY]) == 0
    summary = json.loads((tmp_path / "demo.json").read_text())
    assert summary["learner"] == learner and summary["episodes"] == 3
    label = "Residual TD3" if learner == "residual-td3" else "IL-TD3"
    assert set(summary["results"]) == {"task1-normal", "task1-current"}
    assert all(set(by_label) == {label, "PID"} for by_label in summary["results"].values())
    for name in ("training.png", "task1-normal.png", "task1-current.png", "comparison.md"):
        assert (tmp_path / name).exists(), name


def test_demo_refuses_bad_episode_counts(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["demo", "--episodes", "0", "--out", str(tmp_path)]) == 2
    assert "--episodes must be at least 1, got 0" in capsys.readouterr().err
    assert main(["demo", "--learner", "il-td3", "--episodes", "5", "--imitation-episodes", "5",
                 "--out", str(tmp_path)]) == 2
    assert "--imitation-episodes must be smaller than --episodes" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()  # refused before anything was trained or written

"""Named and file scenarios: validation errors name the field; env options follow the paper."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import uuvrl  # noqa: F401
from uuvrl.experiments.scenarios import PAPER_SCENARIOS, ScenarioError, load_scenario


def test_the_six_paper_scenarios() -> None:
    assert sorted(PAPER_SCENARIOS) == [
        "task1-current", "task1-fault", "task1-normal", "task2-current", "task2-fault", "task2-normal"]
    s = load_scenario("task1-fault")
    assert s.env_id == "uuvrl/DepthAttitude-v0"
    assert s.window == (10.0, 60.0)
    env = gym.make(s.env_id, **s.env_kwargs())
    _, info = env.reset(seed=0)
    np.testing.assert_allclose(info["state"], [0.2, 1.0, -1.0, 0, 0, 0])
    np.testing.assert_allclose(info["reference"], [5.0, 0.0, 0.0])
    _, _, _, _, info = env.step(np.ones(4, dtype=np.float32))
    np.testing.assert_allclose(info["thrust_applied_n"], [60, 60, 60, 30])
    t2 = load_scenario("task2-current")
    assert t2.control_period_s == 0.5 and t2.window == (0.0, 300.0)


def test_scenario_file_round_trip(tmp_path: Path) -> None:
    f = tmp_path / "mine.yaml"
    f.write_text(
        "task: depth-attitude\ninitial_state: [1.0, 0.1, 0.0, 0, 0, 0]\ntarget: [3.0, 0.0, 0.1]\n"
        "current: paper-task1\ncurrent_params: {omega: 0.1}\n"
        "faults: ['4:0.5@10', {thruster: 2, kind: dead, onset_s: 5}]\n"
        "duration_s: 20\nobs_noise_std: 0.01\nwindow_s: [5, 20]\n"
    )
    s = load_scenario(f)
    assert s.name == "mine" and s.n_steps == 200 and s.faults == ("4:0.5@10", "2:dead@5")
    env = gym.make(s.env_id, **s.env_kwargs())
    _, info = env.reset(seed=0)
    np.testing.assert_allclose(info["reference"], [3.0, 0.0, 0.1])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("tsk: depth-attitude\n", r"unknown field\(s\) \['tsk'\]"),
        ("task: swim\n", "task 'swim' with vehicle 'odin' is not available"),
        ("target: [1, 2]\n", "'target' must have 3 numbers"),
        ("current: gulf\n", "field 'current' is 'gulf'"),
        ("faults: ['9:x']\n", "field 'faults'"),
        ("duration_s: -1\n", "'duration_s' must be a number in \\[0.0001, 100000\\]"),
        ("window_s: [5, 1]\n", "'window_s' must be"),
        ("task: depth-tracking\ntarget: [1, 0, 0]\n", "'target' is for task depth-attitude"),
        ("[1, 2]\n", "must be a mapping"),
    ],
)
def test_bad_scenario_files(tmp_path: Path, text: str, message: str) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    with pytest.raises(ScenarioError, match=message):
        load_scenario(f)


def test_unknown_name_lists_the_named_ones() -> None:
    with pytest.raises(ScenarioError, match="task1-normal"):
        load_scenario("task3-normal")

"""`uuvrl evaluate` and `uuvrl deploy` read one policy.json the same way (one loader).

The observation set may be recorded as ``observation_set`` (today's trainer) or only as
``env_options.observation``; both paths must build the same observation from either.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from uuvrl.cli import main
from uuvrl.experiments.evaluation import _env_for, load_controller
from uuvrl.experiments.scenarios import Scenario
from uuvrl.hardware.deploy import deploy_controller
from uuvrl.hardware.telemetry import ObservationBuilder
from uuvrl.policy_file import PolicyFile, PolicyFileError
from uuvrl.tasks import get_task
from uuvrl.vehicles import get_vehicle

VEH = get_vehicle("bluerov2-heavy")
OBS_SET = "errors+target"  # not the task's default: a loader that ignored the file would differ
NAMES = get_task("depth-attitude").check_observation(OBS_SET)
LIMITS = [float(v) for v in VEH.thrust_limit_n[4:8]]


def policy_run(folder: Path, **fields: Any) -> Path:
    """A run folder with a random actor (ONNX) reading the 9-entry ``errors+target`` set."""
    torch = pytest.importorskip("torch")
    from uuvrl.learning.export import export_onnx
    from uuvrl.learning.networks import Actor

    folder.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(0)
    export_onnx(Actor(len(NAMES), 4, (16, 16)), LIMITS, folder / "actor.onnx")
    kw: dict[str, Any] = {
        "observation_names": NAMES, "thruster_names": ("F5", "F6", "F7", "F8"), "thrust_limit_n": LIMITS,
        "dt_s": 0.1, "task": "depth-attitude", "env_id": "uuvrl/BlueROV2DepthAttitude-v0",
        "env_options": {}, "algorithm": "bc", "vehicle": VEH.name, "actuated_thrusters": (5, 6, 7, 8),
        **fields,
    }
    PolicyFile(**kw).write(folder)
    return folder


@pytest.mark.parametrize("where", ["observation_set", "env_options"])
def test_evaluate_and_deploy_build_the_same_observation(tmp_path: Path, where: str) -> None:
    fields = ({"observation_set": OBS_SET} if where == "observation_set"
              else {"env_options": {"observation": OBS_SET}})
    run = policy_run(tmp_path / "run", **fields)
    raw = json.loads((run / "policy.json").read_text())
    assert ("observation_set" in raw) == (where == "observation_set")

    loaded = load_controller(run)
    assert loaded.observation == OBS_SET and loaded.task == "depth-attitude"
    env = _env_for(loaded, Scenario("bluerov2", vehicle="bluerov2-heavy"))
    assert env.observation_space.shape == (len(NAMES),)
    assert tuple(env.unwrapped.engine.observation_names) == NAMES
    env.close()

    adapter = deploy_controller(str(run), VEH, "depth-attitude", 0.1)
    assert adapter.observation == OBS_SET and adapter.thrusters.tolist() == [4, 5, 6, 7]
    builder = ObservationBuilder(VEH, "depth-attitude", adapter.observation)
    assert tuple(builder.names) == NAMES
    obs, info = builder.build(np.zeros(VEH.n_state), np.array([1.0, 0.0, 0.0]), 0.0)
    thrust = adapter.thrust_n(obs, info)
    assert thrust.shape == (VEH.n_thrusters,) and np.all(np.isfinite(thrust))
    assert np.all(thrust[:4] == 0)  # the horizontal thrusters are not the policy's

    # the .onnx path reads the same file the same way
    assert load_controller(run / "actor.onnx").env_options == loaded.env_options
    assert deploy_controller(str(run / "actor.onnx"), VEH, "depth-attitude", 0.1).observation == OBS_SET


def test_cli_evaluate_runs_the_policy_in_its_layout(tmp_path: Path) -> None:
    run = policy_run(tmp_path / "run", observation_set=OBS_SET)
    sc = tmp_path / "sc.yaml"
    sc.write_text("task: depth-attitude\nvehicle: bluerov2-heavy\nduration_s: 12\n")
    assert main(["evaluate", "--controller", str(run), "--scenario", str(sc), "--out",
                 str(tmp_path / "ev")]) == 0
    m = json.loads((tmp_path / "ev" / "metrics.json").read_text())
    assert m["label"] == "BC" and m["episodes"][0]["n_steps"] == 120


def test_both_paths_refuse_a_layout_that_does_not_fit(tmp_path: Path) -> None:
    # names of the 9-entry set, but the file says the 6-entry default set
    run = policy_run(tmp_path / "run", observation_set="errors")
    with pytest.raises(ValueError, match="observation set 'errors' of task 'depth-attitude'"):
        load_controller(run)
    with pytest.raises(ValueError, match="observation set 'errors' of task 'depth-attitude'"):
        deploy_controller(str(run), VEH, "depth-attitude", 0.1)
    data = json.loads((run / "policy.json").read_text())
    data["observation_set"], data["env_options"] = OBS_SET, {"observation": "paper"}
    (run / "policy.json").write_text(json.dumps(data))
    with pytest.raises(PolicyFileError, match=r"env_options\.observation is 'paper'"):
        load_controller(run)
    with pytest.raises(PolicyFileError, match=r"env_options\.observation is 'paper'"):
        deploy_controller(str(run), VEH, "depth-attitude", 0.1)


def test_deploy_refuses_another_task_and_bad_specs(tmp_path: Path) -> None:
    run = policy_run(tmp_path / "run", observation_set=OBS_SET)
    with pytest.raises(ValueError, match="trained for task 'depth-attitude', not 'depth-tracking'"):
        deploy_controller(str(run), VEH, "depth-tracking", 0.1)
    with pytest.raises(ValueError, match=r"no such run folder; give one of \['pid', 'pid-tuned', 'lqr', "):
        deploy_controller(str(tmp_path / "nothing"), VEH, "depth-attitude", 0.1)
    with pytest.raises(FileNotFoundError, match="no such file"):
        deploy_controller(str(tmp_path / "missing.onnx"), VEH, "depth-attitude", 0.1)
    assert deploy_controller("pid", VEH, "depth-attitude", 0.1).name == "pid"

"""policy.json: one reader that validates, one writer, and every committed file still loads."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from uuvrl.policy_file import (
    POLICY_FORMAT,
    PolicyFile,
    PolicyFileError,
    read_policy_file,
    write_policy_file,
)

ROOT = Path(__file__).resolve().parents[1]


def valid() -> dict[str, Any]:
    """A policy.json as today's trainer writes it (learning.export.policy_metadata)."""
    return {
        "format": POLICY_FORMAT, "algorithm": "il-td3", "task": "depth-attitude",
        "env_id": "uuvrl/DepthAttitude-v0", "env_options": {"scenario": "random", "max_steps": 600},
        "dt_s": 0.1,
        "observation": {"names": ["z_err", "phi_err", "theta_err", "w", "p", "q"], "shape": [6],
                        "dtype": "float32"},
        "action": {"names": ["F1", "F2", "F3", "F4"], "range": [-1.0, 1.0],
                   "thrust_limit_n": [60.0, 60.0, 60.0, 60.0],
                   "mapping": "thrust_n = action * thrust_limit_n"},
        "onnx": {"file": "actor.onnx", "input": "obs", "output": "thrust_n"},
        "observation_set": "errors", "vehicle": "odin", "actuated_thrusters": [1, 2, 3, 4],
        "episodes": 400, "env_steps": 235760, "seed": 0,
    }


def write(tmp_path: Path, data: Any) -> Path:
    path = tmp_path / "policy.json"
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


def test_round_trip_keeps_the_file_byte_for_byte(tmp_path: Path) -> None:
    path = write(tmp_path, valid())
    pf = read_policy_file(tmp_path)  # a folder means the file inside it
    assert pf.observation_names[0] == "z_err" and pf.thrust_limit_n == (60.0,) * 4
    assert pf.observation_set == "errors" and pf.actuated_thrusters == (1, 2, 3, 4)
    assert pf.obs_dim == 6 and pf.act_dim == 4 and pf.dt_s == 0.1
    assert pf.to_dict() == valid()
    out = write_policy_file(pf, tmp_path / "copy.json")
    assert json.loads(out.read_text()) == json.loads(path.read_text())
    assert PolicyFile.read(out) == pf
    assert not list(tmp_path.glob(".*tmp"))  # atomic write leaves no temporary file


def test_trainer_entry_points_write_the_same_file(tmp_path: Path) -> None:
    pytest.importorskip("torch")
    from uuvrl.learning.export import policy_metadata, write_policy_json

    v = valid()
    meta = policy_metadata(
        observation_names=v["observation"]["names"], thruster_names=v["action"]["names"],
        thrust_limit_n=v["action"]["thrust_limit_n"], dt=0.1, task="depth-attitude",
        env_id=v["env_id"], env_options=v["env_options"], algorithm="il-td3",
        extra={k: v[k] for k in ("observation_set", "vehicle", "actuated_thrusters", "episodes",
                                 "env_steps", "seed")})
    assert meta == v
    write_policy_json(meta, tmp_path / "policy.json")
    assert json.loads((tmp_path / "policy.json").read_text()) == v
    with pytest.raises(PolicyFileError, match="thrust_limit_n"):
        write_policy_json({**meta, "action": {**meta["action"], "thrust_limit_n": [60.0]}},
                          tmp_path / "bad.json")
    assert not (tmp_path / "bad.json").exists()


def test_optional_fields_and_extra_keys(tmp_path: Path) -> None:
    data = valid()
    for key in ("observation_set", "vehicle", "actuated_thrusters", "episodes", "env_steps", "seed",
                "onnx"):
        del data[key]
    data["note"] = {"by": "hand"}
    pf = read_policy_file(write(tmp_path, data))
    assert pf.observation_set is None and pf.actuated_thrusters is None
    assert pf.extra == {"note": {"by": "hand"}} and pf.onnx_file == "actor.onnx"
    assert pf.resolved_observation_set("errors") == "errors"
    # the observation set recorded in the env options counts as the file's
    data["env_options"] = {"observation": "paper"}
    assert read_policy_file(write(tmp_path, data)).observation_set == "paper"


def _set(data: dict[str, Any], dotted: str, value: Any) -> None:
    *path, last = dotted.split(".")
    for key in path:
        data = data[key]
    if value is KeyError:
        del data[last]
    else:
        data[last] = value


@pytest.mark.parametrize(("dotted", "value", "field", "why"), [
    ("dt_s", KeyError, "dt_s", "is missing"),
    ("format", KeyError, "format", "is missing"),
    ("algorithm", KeyError, "algorithm", "is missing"),
    ("env_options", KeyError, "env_options", "is missing"),
    ("observation", KeyError, "observation", "is missing"),
    ("observation.names", KeyError, "observation.names", "is missing"),
    ("action.thrust_limit_n", KeyError, "action.thrust_limit_n", "is missing"),
    ("format", "uuvrl-policy-9", "format", "this reader knows"),
    ("dt_s", "0.1", "dt_s", "finite number > 0"),
    ("dt_s", 0.0, "dt_s", "finite number > 0"),
    ("dt_s", True, "dt_s", "finite number > 0"),
    ("task", 3, "task", "non-empty string"),
    ("env_options", [1], "env_options", "must be an object"),
    ("observation", ["z"], "observation", "must be an object"),
    ("observation.names", "z_err", "observation.names", "non-empty list of strings"),
    ("observation.names", [], "observation.names", "non-empty list of strings"),
    ("observation.names", ["z", 1], "observation.names", "non-empty strings"),
    ("observation.names", ["z", "z"], "observation.names", "repeated"),
    ("observation.shape", [5], "observation.shape", "for 6 observation names"),
    ("action.names", ["F1", "F1", "F3", "F4"], "action.names", "repeated"),
    ("action.thrust_limit_n", [60.0, 60.0, math.nan, 60.0], "action.thrust_limit_n", "finite and > 0"),
    ("action.thrust_limit_n", [60.0, 60.0, math.inf, 60.0], "action.thrust_limit_n", "finite and > 0"),
    ("action.thrust_limit_n", [60.0, 0.0, 60.0, 60.0], "action.thrust_limit_n", "finite and > 0"),
    ("action.thrust_limit_n", [60.0, -60.0, 60.0, 60.0], "action.thrust_limit_n", "finite and > 0"),
    ("action.thrust_limit_n", [60.0, "60", 60.0, 60.0], "action.thrust_limit_n", "list of numbers"),
    ("action.thrust_limit_n", 60.0, "action.thrust_limit_n", "list of numbers"),
    ("action.thrust_limit_n", [60.0, 60.0, 60.0], "action.thrust_limit_n", "3 entries for 4 thrusters"),
    ("actuated_thrusters", [1, 2, 3], "actuated_thrusters", "each of the 4 thrusters"),
    ("actuated_thrusters", [0, 1, 2, 3], "actuated_thrusters", "1-based"),
    ("episodes", -1, "episodes", "integer >= 0"),
    ("seed", 1.5, "seed", "integer >= 0"),
    ("observation_set", "", "observation_set", "non-empty string"),
    ("env_options", {"observation": "paper"}, "observation_set", "env_options.observation is 'paper'"),
    ("onnx", "actor.onnx", "onnx", "must be an object"),
])
def test_reader_names_the_file_and_the_field(tmp_path: Path, dotted: str, value: Any, field: str,
                                             why: str) -> None:
    data = valid()
    _set(data, dotted, value)
    path = write(tmp_path, data)
    with pytest.raises(PolicyFileError) as err:
        read_policy_file(path)
    msg = str(err.value)
    assert str(path) in msg and f"field {field!r}" in msg and why in msg, msg


def test_malformed_json_and_missing_file(tmp_path: Path) -> None:
    path = write(tmp_path, '{"format": "uuvrl-policy-1",\n  "dt_s": }')
    with pytest.raises(PolicyFileError, match=r"policy\.json: not valid JSON .* line 2"):
        read_policy_file(path)
    with pytest.raises(PolicyFileError, match="expected a JSON object, got list"):
        read_policy_file(write(tmp_path, "[1, 2]"))
    with pytest.raises(FileNotFoundError, match=r"no policy\.json at"):
        read_policy_file(tmp_path / "elsewhere")
    assert isinstance(PolicyFileError("x"), ValueError)  # the CLI reports it as a user error


def test_constructor_validates_too() -> None:
    kw: dict[str, Any] = {"observation_names": ("z_err", "w"), "thruster_names": ["F1", "F2"],
                          "thrust_limit_n": [60, 60], "dt_s": 0.5, "task": "depth-tracking",
                          "env_id": "uuvrl/DepthTracking-v0", "env_options": {}, "algorithm": "td3"}
    pf = PolicyFile(**kw)
    assert pf.thruster_names == ("F1", "F2") and pf.thrust_limit_n == (60.0, 60.0)
    with pytest.raises(PolicyFileError, match=r"PolicyFile: field 'action.thrust_limit_n'"):
        PolicyFile(**{**kw, "thrust_limit_n": (60.0,)})
    with pytest.raises(PolicyFileError, match="is a field of its own"):
        PolicyFile(**{**kw, "extra": {"seed": 1}})


def test_thruster_indices() -> None:
    pf = PolicyFile.from_dict({**valid(), "action": {**valid()["action"], "names": ["F5", "F6", "F7", "F8"]},
                               "actuated_thrusters": [5, 6, 7, 8]})
    names = [f"F{i}" for i in range(1, 9)]
    assert pf.thruster_indices(names) == [4, 5, 6, 7]
    by_name = PolicyFile.from_dict({**valid(), "actuated_thrusters": None})
    assert by_name.thruster_indices(names) == [0, 1, 2, 3]
    with pytest.raises(ValueError, match="not thrusters of the vehicle"):
        by_name.thruster_indices(["F5", "F6"])
    with pytest.raises(ValueError, match="exceed the vehicle's 4 thrusters"):
        pf.thruster_indices(names[:4])
    with pytest.raises(ValueError, match="but its action names are"):
        PolicyFile.from_dict(valid()).thruster_indices(["A", "B", "C", "D"])


def test_every_committed_policy_json_loads() -> None:
    files = sorted((ROOT / "results").rglob("policy.json"))
    assert files, "the repository's results/ hold trained policies"
    for path in files:
        pf = read_policy_file(path)
        assert pf.to_dict() == json.loads(path.read_text()), path
        assert pf.observation_set in ("errors", "tracking"), path

"""Demonstration recording and files; the episode runner on the real envs (single and vector)."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import uuvrl  # noqa: F401  (registers the env ids)
from uuvrl.controllers import PIDController
from uuvrl.demonstrations import (
    FIELDS,
    DemonstrationError,
    Demonstrations,
    load_demonstrations,
    record_demonstrations,
)
from uuvrl.envs import UUVVectorEnv
from uuvrl.rollout import run_episode, run_episodes


def short_env(**kw):
    return gym.make("uuvrl/DepthAttitude-v0", scenario="paper", max_steps=40, **kw)


@pytest.fixture(scope="module")
def demos():
    env = short_env(faults=["4:0.5"])
    return record_demonstrations(PIDController.for_env(env), env, n_episodes=2, seed=3)


def test_recorded_fields_are_consistent(demos):
    assert demos.n_transitions == 80 and demos.n_episodes == 2
    np.testing.assert_array_equal(demos.episode_ids, np.repeat([0, 1], 40))
    assert demos.truncated.sum() == 2 and demos.truncated[39] and demos.truncated[79]
    assert not demos.terminated.any()
    ep0 = demos.episode(0)
    np.testing.assert_allclose(ep0["next_states"][:-1], ep0["states"][1:])
    np.testing.assert_allclose(ep0["next_observations"][:-1], ep0["observations"][1:])
    np.testing.assert_allclose(ep0["t"], np.arange(40) * 0.1, atol=1e-12)
    # thrust in N = action x 60 N; the fault 4:0.5 halves thruster 4's applied thrust
    np.testing.assert_allclose(demos.thrust_command_n, demos.actions * 60.0)
    np.testing.assert_allclose(demos.thrust_applied_n[:, 3], 0.5 * demos.thrust_command_n[:, 3])
    np.testing.assert_allclose(demos.references, np.tile([5.0, 0.0, 0.0], (80, 1)))
    assert demos.meta["env_id"] == "uuvrl/DepthAttitude-v0"
    assert demos.meta["controller"]["config"]["reading"] == "normalized"
    assert demos.meta["state_names"] == ["z", "phi", "theta", "w", "p", "q"]


@pytest.mark.parametrize("suffix", [".npz", ".h5"])
def test_round_trip(demos, tmp_path, suffix):
    path = demos.save(tmp_path / f"demos{suffix}")
    back = load_demonstrations(path)
    for name in FIELDS:
        a, b = getattr(demos, name), getattr(back, name)
        assert a.dtype == b.dtype, name
        np.testing.assert_array_equal(a, b, err_msg=name)
    assert back.meta == demos.meta


def test_npz_loads_without_uuvrl_and_without_pickle(demos, tmp_path):
    path = demos.save(tmp_path / "demos.npz")
    code = (
        "import sys, json; sys.modules['uuvrl'] = None\n"
        "import numpy as np\n"
        f"d = np.load({str(path)!r}, allow_pickle=False)\n"
        "meta = json.loads(str(d['meta_json']))\n"
        "print(d['actions'].shape, d['episode_ids'].max(), meta['action_names'])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "(80, 4) 1 ['F1', 'F2', 'F3', 'F4']"


def test_validation_names_the_field(demos):
    good = demos.arrays()
    bad = dict(good, actions=good["actions"] * 2.0)
    with pytest.raises(DemonstrationError, match="actions outside"):
        Demonstrations(**bad, meta=demos.meta)
    cut = {k: v[:30] for k, v in good.items()}  # an episode without its end
    with pytest.raises(DemonstrationError, match="without terminated or truncated"):
        Demonstrations(**cut, meta=demos.meta)
    with pytest.raises(DemonstrationError, match="next_states"):
        Demonstrations(**dict(good, next_states=good["next_states"][:, :3]), meta=demos.meta)
    assert demos.actions.flags.writeable is False


def test_loader_rejects_foreign_files(tmp_path):
    path = tmp_path / "other.npz"
    np.savez(path, actions=np.zeros((2, 4)))
    with pytest.raises(DemonstrationError, match="meta_json"):
        load_demonstrations(path)
    csv = tmp_path / "x.csv"
    csv.write_text("a,b\n")
    with pytest.raises(DemonstrationError, match="suffix"):
        load_demonstrations(csv)
    with pytest.raises(FileNotFoundError):
        load_demonstrations(tmp_path / "missing.npz")


def test_vector_env_recording_and_runner_match_the_single_env():
    single = short_env()
    rec = run_episode(PIDController.for_env(single), single, seed=0, label="PID")
    venv = UUVVectorEnv(3, task="depth-attitude", scenario="paper", max_steps=40)
    recs = run_episodes(PIDController.for_env(venv), venv, seed=0)
    assert len(recs) == 3
    for r in recs:
        np.testing.assert_allclose(r.states, rec.states, atol=1e-12)
        np.testing.assert_allclose(r.actions, rec.actions, atol=1e-12)
        np.testing.assert_allclose(r.rewards, rec.rewards, atol=1e-12)
    assert rec.t.shape == (41,) and rec.truncated and rec.label == "PID"
    np.testing.assert_allclose(sum(rec.reward_terms.values()), rec.rewards, atol=1e-9)
    assert set(rec.controller_terms) >= {"p", "i", "d", "u"}
    demos = record_demonstrations(PIDController.for_env(venv), venv, n_episodes=4, seed=0)
    assert demos.n_episodes == 4 and demos.n_transitions == 160


def test_runner_refuses_a_controller_with_another_dt():
    env = short_env()
    pid = PIDController.paper("depth-attitude", env.unwrapped.vehicle, 0.5)
    with pytest.raises(ValueError, match="dt"):
        run_episode(pid, env)

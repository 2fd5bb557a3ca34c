"""uuvrl benchmark: the suite's files, what controllers measure, the aggregates, the runner."""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import uuvrl  # noqa: F401  (registers the env ids)
from uuvrl.controllers.pid import PIDController, PIDLoop
from uuvrl.experiments import stats
from uuvrl.experiments.benchmark import scores as sc
from uuvrl.experiments.benchmark.run import run_benchmark
from uuvrl.experiments.benchmark.suite import load_suite
from uuvrl.experiments.scenarios import ScenarioError, scenario_from_dict
from uuvrl.rollout import run_episodes

rliable_metrics = pytest.importorskip("rliable.metrics")


# -- the suite and its fields ---------------------------------------------------------------------
def test_shipped_suite_covers_tasks_vehicles_and_groups():
    entries = load_suite("robustness")
    assert len(entries) >= 40
    assert {e.scenario.group for e in entries} == {"nominal", "currents", "faults", "mismatch", "sensing"}
    combos = {(e.scenario.task, e.scenario.vehicle) for e in entries}
    assert combos == {("depth-attitude", "odin"), ("depth-tracking", "odin"),
                      ("depth-attitude", "bluerov2-heavy")}
    assert all(e.about for e in entries)
    odin_buoyancy = [e.scenario.model_scale["buoyancy"] for e in entries
                     if e.scenario.vehicle == "odin" and "buoyancy" in e.scenario.model_scale]
    assert odin_buoyancy and all(abs(b - 1) <= 0.05 for b in odin_buoyancy)
    faults = load_suite("robustness", groups=["faults"])
    assert {e.scenario.group for e in faults} == {"faults"}


@pytest.mark.parametrize(("field", "value", "says"), [
    ("group", "Faults!", "field 'group'"),
    ("model_scale", {"mass": 1.1, "inertia": 1.0}, "unknown key(s) ['inertia']"),
    ("model_scale", {"damping": -0.5}, "model_scale.damping"),
    ("model_scale", [1.0], "field 'model_scale' must be a mapping"),
    ("sensor_bias", [0.1, 0.0], "field 'sensor_bias' must have 6 numbers"),
    ("thruster_lag_s", -1, "field 'thruster_lag_s'"),
    ("control_delay_steps", 1.5, "field 'control_delay_steps'"),
])
def test_scenario_fields_are_validated_with_the_field_named(field, value, says):
    with pytest.raises(ScenarioError, match=r"bad\.yaml") as err:
        scenario_from_dict({"name": "x", field: value}, "bad.yaml")
    assert says in str(err.value)


def test_scenario_fields_reach_the_env_options():
    s = scenario_from_dict({"name": "x", "group": "mismatch", "model_scale": {"mass": 1.2},
                            "sensor_bias": 0.1, "thruster_lag_s": 0.3, "control_delay_steps": 2})
    kw = s.env_kwargs()
    assert kw["model_scale"] == {"mass": 1.2} and kw["sensor_bias"] == 0.1
    assert kw["thruster_lag_s"] == 0.3 and kw["control_delay_steps"] == 2
    assert "model_scale" not in scenario_from_dict({"name": "y"}).env_kwargs()


def test_a_duplicate_scenario_name_in_a_suite_is_refused(tmp_path):
    for stem in ("a", "b"):
        (tmp_path / f"{stem}.yaml").write_text("name: same\n")
    with pytest.raises(ScenarioError, match=r"\['same'\]"):
        load_suite(tmp_path)


# -- what the controllers see ----------------------------------------------------------------------
class Spy:
    """Wraps a controller and keeps every info it was given."""

    def __init__(self, inner):
        self.inner, self.dt, self.infos = inner, inner.dt, []

    def reset(self, n):
        self.inner.reset(n)

    def act(self, obs, info):
        self.infos.append({k: np.array(v) for k, v in info.items()})
        return self.inner.act(obs, info)


def test_the_pid_under_sensor_noise_receives_the_noisy_measurement():
    std = [0.05, 0.02, 0.02, 0.05, 0.02, 0.02]
    env = gym.make_vec("uuvrl/DepthAttitude-v0", num_envs=3, vectorization_mode="vector_entry_point",
                       scenario="paper", max_steps=50, obs_noise_std=std)
    spy = Spy(PIDController.for_env(env))
    run_episodes(spy, env, seed=0)
    diffs = np.concatenate([i["measured_state"] - i["state"] for i in spy.infos])
    assert np.std(diffs[:, 0]) == pytest.approx(0.05, rel=0.25)  # depth noise reaches the PID
    # the measurement is the observation's: z_err = measured z - target
    obs, info = env.reset(seed=4)
    np.testing.assert_allclose(obs[:, 0], info["measured_state"][:, 0] - info["reference"][:, 0], atol=1e-5)
    # and the PID acts on it, not on the true state
    pid_a, pid_b = PIDController.for_env(env), PIDController.for_env(env)
    pid_a.reset(3)
    pid_b.reset(3)
    act_measured = pid_a.act(obs, info)
    act_as_truth = pid_b.act(obs, {**{k: v for k, v in info.items() if k != "measured_state"},
                                   "state": info["measured_state"]})
    np.testing.assert_array_equal(act_measured, act_as_truth)
    assert not np.allclose(info["measured_state"], info["state"])


def test_sensor_bias_and_control_delay():
    env = gym.make("uuvrl/DepthAttitude-v0", scenario="paper", sensor_bias=[0.3, 0, 0, 0, 0, 0],
                   control_delay_steps=2)
    obs, info = env.reset(seed=0)
    assert info["measured_state"][0] - info["state"][0] == pytest.approx(0.3)
    assert obs[0] == pytest.approx(info["state"][0] + 0.3 - info["reference"][0], abs=1e-5)
    applied = []
    for k in range(4):
        _, _, _, _, info = env.step(np.full(4, 0.5 if k == 0 else -0.5, dtype=np.float32))
        applied.append(info["thrust_command_n"].copy())
    np.testing.assert_array_equal(applied[0], 0.0)
    np.testing.assert_array_equal(applied[1], 0.0)
    np.testing.assert_allclose(applied[2], 30.0)  # the first action, two periods late
    np.testing.assert_allclose(applied[3], -30.0)


def test_the_pid_derivative_acts_on_a_filtered_measurement():
    rng = np.random.default_rng(0)
    kw = {"kp": np.zeros(1), "ki": np.zeros(1), "kd": np.ones(1), "dt": 0.1, "output_limit": np.array([1e9])}
    raw, filt = PIDLoop(**kw), PIDLoop(**kw, derivative_filter_s=0.5)
    d_raw, d_filt = [], []
    for loop, out in ((raw, d_raw), (filt, d_filt)):
        loop.reset(1)
        for k in range(400):  # a ramp of 0.3 m/s under 2 cm of noise
            y = 0.3 * k * 0.1 + 0.02 * rng.standard_normal()
            loop.step(np.zeros((1, 1)), np.array([[y]]))
            out.append(loop.d_term[0, 0])
    assert np.mean(d_filt[100:]) == pytest.approx(-0.3, abs=0.03)  # the slope survives
    assert np.std(d_filt[100:]) < 0.3 * np.std(d_raw[100:])  # the noise does not


# -- the aggregates --------------------------------------------------------------------------------
X = np.array([[1.0, 5.0], [2.0, 6.0], [3.0, 7.0], [4.0, 8.0]])  # (runs, scenarios)
Y = np.array([[2.5, 4.0], [2.5, 9.0]])


def test_iqm_is_rliable_and_the_hand_value():
    # 8 values 1..8: drop the lowest and highest 2, mean of 3, 4, 5, 6 = 4.5
    assert stats.iqm(X) == pytest.approx(4.5)
    assert stats.iqm(X) == pytest.approx(float(rliable_metrics.aggregate_iqm(X)))
    m, lo, hi = stats.iqm_interval(X, reps=500)
    assert m == pytest.approx(4.5) and lo <= m <= hi
    assert stats.iqm_interval(X, reps=500) == (m, lo, hi)  # seeded


def test_improvement_probability_is_rliables_on_errors():
    # scenario 1: X in {1,2,3,4} vs Y {2.5, 2.5}: X lower in 2 of 4 for each -> 0.5
    # scenario 2: X {5,6,7,8} vs Y {4, 9}: lower than 9 always, than 4 never -> 0.5
    assert sc.improvement_probability(X, Y) == pytest.approx(0.5)
    assert sc.improvement_probability(X, Y) == pytest.approx(
        float(rliable_metrics.probability_of_improvement(-X, -Y)))
    z = X + 10
    assert sc.improvement_probability(z, Y) == pytest.approx(
        float(rliable_metrics.probability_of_improvement(-z, -Y)))
    # the bootstrap's vectorised statistic is the same number on the unresampled data
    assert sc._pairwise_lower(z[None], Y[None])[0] == pytest.approx(sc.improvement_probability(z, Y))
    p, lo, hi = sc.improvement_interval(X, Y, reps=300)
    assert lo <= p <= hi


def test_normalisation_success_and_profile():
    e = sc.normalise([0.5, 2.0, np.nan, 1e9], pid_error=0.5)
    np.testing.assert_allclose(e, [1.0, 4.0, sc.FAIL_SCORE, sc.FAIL_SCORE])
    x = np.array([[0.5, 2.0], [1.5, 0.8], [0.9, 0.7], [1.1, 3.0]])  # 2 members x 2 seeds
    pid = np.array([[1.0, 1.0], [1.0, 0.5]])  # per seed
    # scenario 1: 0.5<1, 1.5>1, 0.9<1, 1.1>1 -> 1/2; scenario 2: 2>1, 0.8>0.5, 0.7<1, 3>0.5 -> 1/4
    assert sc.success_rate(x, pid) == pytest.approx(0.375)
    np.testing.assert_allclose(sc.performance_profile(x, [0.75, 1.0, 5.0]), [2 / 8, 4 / 8, 1.0])
    assert sc.episode_error({"z": 0.1, "phi": 0.02, "theta": 0.0}, False) == pytest.approx(0.25)
    assert np.isnan(sc.episode_error({"z": None}, False))


# -- the runner --------------------------------------------------------------------------------------
def small_suite(folder):
    folder.mkdir()
    for name, extra in (("a-nominal", {}), ("b-noise", {"group": "sensing", "obs_noise_std": 0.02})):
        body = {"name": name, "task": "depth-attitude", "duration_s": 12.0, "window_s": [2, 12], **extra}
        (folder / f"{name}.yaml").write_text(f"# {name}\n" + yaml.safe_dump(body))
    return folder


def test_two_controllers_write_the_leaderboard_and_resume_skips_done_work(tmp_path):
    suite, out = small_suite(tmp_path / "suite"), tmp_path / "out"
    first = run_benchmark(["pid", "pid-tuned"], out, suite, seeds=2, jobs=1, reps=100)
    assert (first.ran, first.skipped) == (4, 0)
    md = (out / "leaderboard.md").read_text()
    assert "| PID | all | 2 | 2 |" in md and "PID (tuned)" in md
    rows = (out / "metrics.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 * 2 * 2  # header + controllers x scenarios x seeds
    assert {p.name for p in out.glob("*.png")} >= {"iqm_by_group.png", "profile.png",
                                                    "group-sensing.png", "group-nominal.png"}
    board = {(r["controller"], r["group"]): r for r in first.board}
    assert board[("PID", "all")]["iqm"] == pytest.approx(1.0)
    again = run_benchmark(["pid", "pid-tuned"], out, suite, seeds=2, jobs=1, reps=100)
    assert (again.ran, again.skipped) == (0, 4)
    assert again.board == first.board
    (suite / "b-noise.yaml").write_text("# changed\n" + yaml.safe_dump(
        {"name": "b-noise", "group": "sensing", "obs_noise_std": 0.05, "duration_s": 12.0}))
    changed = run_benchmark(["pid"], out, suite, seeds=2, jobs=1, reps=100)
    assert (changed.ran, changed.skipped) == (1, 1)  # only the edited scenario runs again


def test_cli_lists_the_suite_and_needs_rliable(monkeypatch, capsys, tmp_path):
    from uuvrl.cli import main

    assert main(["benchmark", "--list", "--group", "faults"]) == 0
    assert "scenarios (faults" in capsys.readouterr().out
    monkeypatch.setitem(sys.modules, "rliable", None)
    assert main(["benchmark", "--out", str(tmp_path)]) == 2
    assert "pip install 'uuvrl[stats]'" in capsys.readouterr().err


def test_named_controllers_are_built_for_the_nominal_vehicle(tmp_path, monkeypatch):
    import dataclasses

    from uuvrl.experiments.benchmark import runner
    from uuvrl.experiments.evaluation import load_controller
    from uuvrl.vehicles import get_vehicle

    path = tmp_path / "heavy.yaml"
    path.write_text(yaml.safe_dump({"name": "heavy", "model_scale": {"mass": 1.5}, "duration_s": 11.0}))
    real = load_controller("pid")
    seen = []

    def build(env, task):
        seen.append(np.array(env.unwrapped.vehicle.params))
        return real.for_env(env, task)

    monkeypatch.setattr(runner, "_loaded", lambda spec: dataclasses.replace(real, build=build))
    result = runner.run_unit("pid", str(path), 1)
    assert len(seen) == 1
    np.testing.assert_array_equal(seen[0], get_vehicle("odin").params)
    assert result["scenario"]["model_scale"] == {"mass": 1.5}


@pytest.mark.slow
def test_a_torch_run_folder_benchmarks_in_worker_processes(tmp_path):
    """A run folder with actor.safetensors loads as a torch policy in each worker; the workers
    are spawned (a forked child running torch after its parent did could hang for ever)."""
    from uuvrl.learning.config import apply_overrides, load_config
    from uuvrl.learning.trainer import Trainer

    root = Path(__file__).resolve().parents[1]
    cfg = apply_overrides(load_config(root / "configs/paper/task1-td3.yaml"), [
        "env.max_steps=20", "algo.actor_hidden=[8]", "algo.critic_hidden=[8]", "algo.batch_size=8",
        "algo.warmup_steps=10", "train.episodes=1", "train.progress_bar=false", "train.tensorboard=false"])
    Trainer(cfg, tmp_path / "run").run()
    suite, out = small_suite(tmp_path / "suite"), tmp_path / "out"
    res = run_benchmark([str(tmp_path / "run")], out, suite, seeds=2, jobs=2, reps=50)
    assert res.ran == 4  # the PID and the run, on both scenarios

"""Residual TD3 (uuvrl.learning.residual): untrained it is the PID exactly, its correction stays
within +/- scale, and a trained run evaluates as PID + scale * actor through load_controller."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from uuvrl.cli import main
from uuvrl.controllers.base import batch_info
from uuvrl.controllers.pid import PIDController
from uuvrl.controllers.residual import ResidualController, residual_action
from uuvrl.experiments.evaluation import evaluate, load_controller
from uuvrl.experiments.scenarios import load_scenario
from uuvrl.learning import registry
from uuvrl.learning.config import Config, apply_overrides, config_from_dict
from uuvrl.learning.export import load_actor
from uuvrl.learning.networks import Actor
from uuvrl.learning.policy import TorchPolicy
from uuvrl.learning.residual import ResidualPIDEnv, ResidualSeedBatch, ResidualTD3
from uuvrl.learning.trainer import make_env, make_learner_env
from uuvrl.policy_file import PolicyFile, PolicyFileError, read_policy_file

ROOT = Path(__file__).resolve().parents[1]


def _cfg(task: str = "task1", **algo: Any) -> Config:
    return config_from_dict({
        "env": {"task": task, "max_steps": 40},
        "algo": {"name": "residual-td3", "actor_hidden": [16], "critic_hidden": [16],
                 "batch_size": 16, "buffer_size": 2000, "warmup_steps": 0, **algo},
        "speed": {"compile": False},
    })


@pytest.mark.parametrize("task", ["task1", "task2"])
def test_untrained_residual_learner_acts_exactly_as_the_pid(task: str) -> None:
    cfg = _cfg(task)
    env = make_learner_env(cfg)
    assert isinstance(env, ResidualPIDEnv) and env.scale == 0.3
    learner = registry.get("residual-td3").make(6, 4, cfg, 0)
    assert isinstance(learner, ResidualTD3)
    plain = make_env(cfg)
    pid = PIDController.for_env(plain)
    obs, info = env.reset(seed=5)
    p_obs, p_info = plain.reset(seed=5)
    pid.reset(1)
    for _ in range(25):
        u = learner.td3.act(torch.from_numpy(np.asarray(obs, np.float32))[None], explore=False)
        assert torch.equal(u, torch.zeros_like(u))  # the zero output layer
        obs, r, term, trunc, info = env.step(u[0].numpy())
        a = pid.act(p_obs[None], batch_info(p_info))[0]
        p_obs, p_r, p_term, p_trunc, p_info = plain.step(a)
        assert np.array_equal(env.last_action, a) and np.array_equal(env.last_base, a)
        assert np.array_equal(obs, p_obs) and r == p_r and (term, trunc) == (p_term, p_trunc)
        assert np.array_equal(info["thrust_command_n"], p_info["thrust_command_n"])


def test_the_correction_stays_within_scale() -> None:
    cfg = _cfg(residual_scale=0.25)
    env = make_learner_env(cfg)
    torch.manual_seed(1)
    actor = Actor(6, 4, (16,))  # untrained, not zeroed: corrections of every size
    with torch.no_grad():
        for p in actor.parameters():
            p.mul_(20.0)  # push tanh into saturation too
    obs, _ = env.reset(seed=2)
    diffs = []
    for _ in range(40):
        with torch.no_grad():
            u = actor(torch.from_numpy(np.asarray(obs, np.float32))[None])[0].numpy()
        obs, *_ = env.step(u)
        assert env.last_action is not None and env.last_base is not None
        d = env.last_action - env.last_base
        assert np.all(np.abs(d) <= 0.25 + 1e-12) and np.all(np.abs(env.last_action) <= 1.0)
        diffs.append(np.abs(d).max())
    assert max(diffs) > 0.2  # it does correct
    assert np.array_equal(residual_action([0.9, -0.9], [1.0, -1.0], 0.3), [1.0, -1.0])


def test_seed_batch_starts_as_the_pid_and_matches_a_single_learner() -> None:
    cfg = _cfg()
    batch = ResidualSeedBatch(6, 4, cfg.algo, [0, 1], speed=cfg.resolved_speed())
    single = ResidualTD3(6, 4, cfg.algo, 1, cfg.resolved_speed())
    x = torch.randn(3, 6)
    for s in (0, 1):
        assert torch.equal(batch.actor_of(s)(x), torch.zeros(3, 4))
    a, b = batch.actor_of(1), single.actor
    for pa, pb in zip(a.parameters(), b.parameters()):
        assert torch.equal(pa, pb)


def test_residual_scale_is_checked() -> None:
    with pytest.raises(ValueError, match=r"algo\.residual_scale"):
        _cfg(residual_scale=0.0)
    assert config_from_dict({"algo": {"name": "td3"}}).algo.residual_scale == 0.3  # shared key


def _train(tmp_path: Path, name: str, *sets: str) -> Path:
    run = tmp_path / name
    base = ["env.max_steps=40", "algo.actor_hidden=[16]", "algo.critic_hidden=[16]",
            "algo.batch_size=16", "algo.warmup_steps=40", "train.episodes=3",
            "train.tensorboard=false", "train.progress_bar=false", "train.checkpoint_every=0",
            "speed.compile=false"]
    args = ["train", str(ROOT / "configs/residual/task1-residual-td3.yaml"), "--out", str(run)]
    for s in (*base, *sets):
        args += ["--set", s]
    assert main(args) == 0
    return run


def test_a_trained_run_evaluates_as_pid_plus_scaled_actor(tmp_path: Path) -> None:
    run = _train(tmp_path, "run")
    with (run / "progress.csv").open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["phase"] for r in rows] == ["warmup", "rl", "rl"]
    policy = read_policy_file(run)
    assert policy.algorithm == "residual-td3" and policy.residual_scale == 0.3
    assert policy.residual is not None and policy.residual["base"] == "pid"
    assert policy.residual["pid_reading"] == "normalized"
    actor = load_actor(run / "actor.safetensors")
    assert any(p.abs().sum() > 0 for p in list(actor.parameters())[-2:])  # it has learned

    loaded = load_controller(run)
    assert isinstance(loaded.controller, ResidualController)
    scenario = load_scenario("task1-current")
    records, _ = evaluate(loaded, scenario)
    rec = records[0]
    # replay the episode by hand: the paper's PID plus 0.3 * the actor, clipped
    pid = PIDController.for_env(make_env(Config()))
    pid.reset(1)
    for k in range(50):
        info = {"state": rec.states[k][None], "reference": rec.references[k][None],
                "t": np.array([rec.t[k]])}
        with torch.no_grad():
            u = actor(torch.from_numpy(rec.observations[k].astype(np.float32))[None])[0].numpy()
        expect = np.clip(pid.act(rec.observations[k][None], info)[0] + 0.3 * u.astype(np.float64), -1, 1)
        np.testing.assert_allclose(rec.actions[k], expect, rtol=0, atol=1e-12)
    # the ONNX backend (deployment) runs the same controller
    onnx = load_controller(run, backend="onnx")
    assert isinstance(onnx.controller, ResidualController)
    onnx.controller.reset(1)
    pid.reset(1)
    info = {"state": rec.states[:1], "reference": rec.references[:1], "t": rec.t[:1]}
    np.testing.assert_allclose(onnx.controller.act(rec.observations[:1], info), rec.actions[:1], atol=1e-5)

    out = tmp_path / "eval"
    assert main(["evaluate", "--controller", str(run), "--scenario", "task1-normal", "--compare", "pid",
                 "--out", str(out)]) == 0
    both = json.loads((out / "metrics.json").read_text())
    assert set(both) == {"Residual TD3", "PID"}


def test_an_untrained_run_evaluates_exactly_as_the_pid(tmp_path: Path) -> None:
    run = _train(tmp_path, "untrained", "train.episodes=1", "algo.warmup_steps=1000")  # no update
    scenario = load_scenario("task1-fault")
    rec = evaluate(load_controller(run), scenario)[0][0]
    pid = evaluate(load_controller("pid"), scenario)[0][0]
    assert np.array_equal(rec.actions, pid.actions) and np.array_equal(rec.states, pid.states)


def test_resume_writes_the_numbers_of_a_straight_run(tmp_path: Path) -> None:
    straight = _train(tmp_path, "straight", "train.episodes=4")
    part = _train(tmp_path, "part", "train.episodes=2", "train.checkpoint_every=2")
    assert main(["train", "--resume", "--out", str(part), "--episodes", "4"]) == 0

    def losses(run: Path) -> list[str]:
        with (run / "progress.csv").open(newline="") as fh:
            return [r["critic_loss"] for r in csv.DictReader(fh)]
    assert losses(part) == losses(straight)


def _residual_policy(residual: dict[str, Any]) -> dict[str, Any]:
    """A residual policy.json of two observation entries and one thruster."""
    return {
        "format": "uuvrl-policy-1", "algorithm": "residual-td3", "task": "depth-attitude",
        "env_id": "uuvrl/DepthAttitude-v0", "env_options": {}, "dt_s": 0.1,
        "observation": {"names": ["a", "b"], "shape": [2], "dtype": "float32"},
        "action": {"names": ["F1"], "range": [-1.0, 1.0], "thrust_limit_n": [60.0],
                   "mapping": "thrust_n = action * thrust_limit_n"},
        "onnx": {"file": "actor.onnx", "input": "obs", "output": "thrust_n"},
        "vehicle": "odin", "residual": residual,
    }


def test_policy_file_residual_entry_round_trips_and_is_checked() -> None:
    base = _residual_policy({"base": "pid", "scale": 0.3, "pid_reading": "normalized"})
    pf = PolicyFile.from_dict(base)
    assert pf.residual_scale == 0.3 and pf.to_dict() == base
    for bad, field in (({"base": "lqg", "scale": 0.3}, "residual.base"),
                       ({"base": "pid", "scale": -1}, "residual.scale"),
                       ({"base": "pid", "scale": 0.3, "pid_reading": 3}, "residual.pid_reading"),
                       ("pid", "residual")):
        with pytest.raises(PolicyFileError, match=field.replace(".", r"\.")):
            PolicyFile.from_dict({**base, "residual": bad})
    with pytest.raises(PolicyFileError, match="vehicle"):
        PolicyFile.from_dict({k: v for k, v in base.items() if k != "vehicle"})
    plain = {k: v for k, v in base.items() if k != "residual"}
    assert PolicyFile.from_dict(plain).residual is None


def test_residual_controller_checks_its_parts() -> None:
    cfg = apply_overrides(Config(), ["algo.name=residual-td3"])
    pid = PIDController.for_env(make_env(cfg))
    policy = TorchPolicy(Actor(6, 4, (4,)), {
        "format": "uuvrl-policy-1", "algorithm": "x", "task": "depth-attitude", "env_id": "e",
        "env_options": {}, "dt_s": 0.5, "observation": {"names": list("abcdef")},
        "action": {"names": ["F1", "F2", "F3", "F4"], "thrust_limit_n": [60.0] * 4}})
    with pytest.raises(ValueError, match="dt"):
        ResidualController(pid, policy, 0.3)
    with pytest.raises(ValueError, match="scale"):
        ResidualController(pid, pid, 0.0)


@pytest.mark.parametrize("n_seeds", [1, 2])
def test_actor_burn_in_trains_the_critics_only_then_the_actor(n_seeds: int) -> None:
    """``algo.actor_burn_in_steps``: after the warm-up, updates train the critics (and move
    their targets) while the actor stays the PID; after it, the actor learns."""
    from uuvrl.learning.trainer import make_lanes

    cfg = _cfg(actor_burn_in_steps=30, updates_per_step=1, policy_delay=1)
    cfg = apply_overrides(cfg, [f"train.n_seeds={n_seeds}"])
    lanes = make_lanes(6, 4, cfg, list(range(n_seeds)))
    rng = np.random.default_rng(0)
    for s in range(n_seeds):
        rb = lanes.replay(s)
        rb.add(rng.normal(size=(10, 6)), rng.uniform(-1, 1, (10, 4)), rng.normal(size=10),
               rng.normal(size=(10, 6)), np.zeros(10))
        lanes.begin_episode(s)
    actor0 = [p.detach().clone() for p in lanes.actor_of(0).parameters()]

    def step(k: int) -> None:
        for _ in range(k):
            for s in range(n_seeds):
                rb = lanes.replay(s)
                rb.add(rng.normal(size=(1, 6)), rng.uniform(-1, 1, (1, 4)), rng.normal(size=1),
                       rng.normal(size=(1, 6)), np.zeros(1))
            lanes.acting_phases()  # the loop asks for the phases before each step
            lanes.learn_step(list(range(n_seeds)), [None] * n_seeds)

    step(15)  # buffer 25 <= warm-up 0 + burn-in 30: critics only
    assert all(torch.equal(a, b) for a, b in zip(actor0, lanes.actor_of(0).parameters()))
    assert not math.isnan(lanes.end_episode(0)["critic_loss"])  # the critics did learn
    step(20)  # past the burn-in: the actor moves
    assert not all(torch.equal(a, b) for a, b in zip(actor0, lanes.actor_of(0).parameters()))


@pytest.mark.parametrize("base", ["lqr", "pid-tuned"])
def test_residual_on_another_base_starts_as_that_controller_and_evaluates_as_it(
        tmp_path: Path, base: str) -> None:
    """``algo.residual_base``: the untrained run acts exactly as the named controller in training
    and evaluates (from policy.json alone) exactly as it; policy.json names the base."""
    from uuvrl.controllers.registry import controller_for_env

    cfg = _cfg(residual_base=base)
    env = make_learner_env(cfg)
    plain = make_env(cfg)
    ref = controller_for_env(base, plain)
    obs, _ = env.reset(seed=3)
    p_obs, p_info = plain.reset(seed=3)
    ref.reset(1)
    for _ in range(20):
        obs, *_ = env.step(np.zeros(4))
        a = ref.act(p_obs[None], batch_info(p_info))[0]
        p_obs, *_, p_info = plain.step(a)
        assert np.array_equal(env.last_action, a) and np.array_equal(obs, p_obs)

    run = _train(tmp_path, "untrained", "train.episodes=1", "algo.warmup_steps=1000",
                 f"algo.residual_base={base}")
    policy = read_policy_file(run)
    assert policy.residual is not None and policy.residual["base"] == base
    assert "pid_reading" not in policy.residual
    scenario = load_scenario("task1-current")
    rec = evaluate(load_controller(run), scenario)[0][0]
    own = evaluate(load_controller(base), scenario)[0][0]
    assert np.array_equal(rec.actions, own.actions) and np.array_equal(rec.states, own.states)


def test_residual_base_is_checked() -> None:
    with pytest.raises(ValueError, match=r"algo\.residual_base.*unknown controller 'lqg'.*'lqr'"):
        _cfg(residual_base="lqg")
    with pytest.raises(ValueError, match=r"algo\.residual_base.*fault_aware"):
        _cfg(residual_base="lqr:fault_aware=true")
    with pytest.raises(ValueError, match=r"algo\.residual_base.*no option 'gain'"):
        _cfg(residual_base="lqr:gain=3")


def test_learners_paper_pid_takes_the_reading_that_settles_on_the_vehicle() -> None:
    """ODIN keeps task 1's default (normalized) reading; on the BlueROV2 Heavy, where it
    limit-cycles, the expert, the residual's pid base and policy.json use the newton reading."""
    from uuvrl.learning.episodes import make_expert
    from uuvrl.learning.residual import policy_fields

    odin = make_env(Config())
    assert make_expert(odin, "paper").config.reading == "normalized"  # type: ignore[attr-defined]
    rov_cfg = apply_overrides(Config(), ["env.id=uuvrl/BlueROV2DepthAttitude-v0", "algo.name=residual-td3"])
    rov = make_env(rov_cfg)
    assert make_expert(rov, "paper").config.reading == "newton"  # type: ignore[attr-defined]
    assert policy_fields(rov, rov_cfg)["residual"]["pid_reading"] == "newton"
    task2 = make_env(apply_overrides(Config(), ["env.task=task2"]))
    assert make_expert(task2, "paper").config.reading == "newton"  # task 2's own default


def test_gate_fades_the_correction_out_at_the_set_point() -> None:
    from uuvrl.controllers.residual import residual_gate

    gate = np.array([0.1, 0.05, 0.05, 0.0, 0.2, 0.2])  # w does not count
    obs = np.array([[0.0, 0.0, 0.0, 5.0, 0.0, 0.0],     # only w away from 0: g = 0
                    [0.05, 0.0, 0.0, 0.0, 0.0, 0.0],    # half the depth scale: 0.5
                    [0.03, 0.02, 0.0, 0.0, 0.0, 0.0],   # hypot(0.3, 0.4) = 0.5
                    [0.0, 0.0, 0.0, 0.0, 0.0, 0.3]])    # beyond q's scale: capped at 1
    assert np.allclose(residual_gate(obs, gate), [0.0, 0.5, 0.5, 1.0])
    base = np.array([[0.2, -0.2], [0.2, -0.2], [0.2, -0.2], [0.9, -0.2]])
    got = residual_action(base, np.ones((4, 2)), 0.3, residual_gate(obs, gate))
    assert np.allclose(got, [[0.2, -0.2], [0.35, -0.05], [0.35, -0.05], [1.0, 0.1]])


def test_gated_env_sends_the_base_at_the_set_point_and_the_run_records_the_gate(tmp_path: Path) -> None:
    gate = [0.1, 0.05, 0.05, 0.2, 0.2, 0.2]
    cfg = _cfg(residual_gate=gate)
    env = make_learner_env(cfg)
    assert isinstance(env, ResidualPIDEnv)
    # at rest on the target the errors and rates are 0: any correction is gated to 0
    obs, _ = env.reset(seed=0, options={"initial_state": [2.0, 0, 0, 0, 0, 0], "target": [2.0, 0, 0]})
    assert np.allclose(obs, 0.0)
    env.step(np.ones(4))
    assert env.last_action is not None and np.array_equal(env.last_action, env.last_base)
    # far from it the gate is 1: base + scale * u
    obs, _ = env.reset(seed=0, options={"initial_state": [0.5, 0.3, 0, 0, 0, 0], "target": [2.0, 0, 0]})
    env.step(-np.ones(4))
    assert env.last_base is not None
    assert np.allclose(env.last_action, np.clip(env.last_base - 0.3, -1, 1))

    run = _train(tmp_path, "gated", "algo.residual_gate=[0.1,0.05,0.05,0.2,0.2,0.2]")
    policy = read_policy_file(run)
    assert policy.residual is not None and policy.residual["gate"] == gate
    loaded = load_controller(run)
    assert isinstance(loaded.controller, ResidualController)
    assert np.array_equal(loaded.controller.gate, gate)
    # the loaded controller sends what the training env sends, for the same observation and info
    env = make_learner_env(apply_overrides(cfg, ["env.max_steps=40"]))
    actor = load_actor(run / "actor.safetensors")
    loaded.controller.reset(1)
    obs, info = env.reset(seed=3)
    for _ in range(20):
        sent = loaded.controller.act(np.asarray(obs)[None], batch_info(info))[0]
        with torch.no_grad():
            u = actor(torch.from_numpy(np.asarray(obs, np.float32))[None])[0].numpy()
        obs, _, _, _, info = env.step(u)
        assert np.allclose(sent, env.last_action, atol=1e-5)


@pytest.mark.parametrize("gate, match", [
    ([0.1, 0.05], r"algo\.residual_gate has 2 entries; the observation has 6"),
    ([0.0] * 6, r"algo\.residual_gate must be a list of finite numbers >= 0 with at least one > 0"),
])
def test_bad_gate_is_refused_naming_the_key(gate: list[float], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        make_learner_env(_cfg(residual_gate=gate))


def test_policy_file_gate_is_checked() -> None:
    base = _residual_policy({"base": "pid", "scale": 0.3, "gate": [0.1, 0.0]})
    assert PolicyFile.from_dict(base).to_dict() == base
    for gate, match in (([0.1], "has 1 entries; the observation has 2"),
                        ([-0.1, 0.1], "finite numbers >= 0"), ([0.0, 0.0], "at least one"),
                        ("0.1", "must be a list")):
        with pytest.raises(PolicyFileError, match=r"residual\.gate.*" + match):
            PolicyFile.from_dict(_residual_policy({**base["residual"], "gate": gate}))


def test_observing_the_base_appends_its_action_and_sends_the_same_actions() -> None:
    """``algo.residual_observe_base``: the learner's observation is the env's followed by the
    base's action for it, and for the same corrections the env sends exactly what the plain
    residual env sends (the base is asked once per observation, only earlier)."""
    seen_env = make_learner_env(_cfg(residual_observe_base=True))
    plain_env = make_learner_env(_cfg())
    assert isinstance(seen_env, ResidualPIDEnv) and seen_env.observation_space.shape == (10,)
    assert seen_env.actor_observation_names[6:] == [f"base_action:F{i}" for i in range(1, 5)]
    obs, info = seen_env.reset(seed=4)
    p_obs, _ = plain_env.reset(seed=4)
    pid = PIDController.for_env(make_env(_cfg()))
    pid.reset(1)
    rng = np.random.default_rng(0)
    for _ in range(30):
        assert np.array_equal(obs[:6], p_obs)
        expect = pid.act(np.asarray(p_obs)[None], batch_info(info))[0]
        assert np.array_equal(obs[6:], expect.astype(np.float32))
        u = rng.uniform(-1, 1, 4)
        obs, r, _, _, info = seen_env.step(u)
        p_obs, p_r, *_ = plain_env.step(u)
        assert np.array_equal(seen_env.last_action, plain_env.last_action) and r == p_r


def test_a_run_that_observes_its_base_evaluates_as_it_trained(tmp_path: Path) -> None:
    run = _train(tmp_path, "seen", "algo.residual_observe_base=true")
    policy = read_policy_file(run)
    assert policy.observes_base and policy.obs_dim == 10
    assert policy.env_observation_names == ("z_err", "phi_err", "theta_err", "w", "p", "q")
    actor = load_actor(run / "actor.safetensors")
    assert actor.obs_dim == 10
    env = make_learner_env(_cfg(residual_observe_base=True))
    for backend in ("auto", "onnx"):
        loaded = load_controller(run, backend=backend)
        assert isinstance(loaded.controller, ResidualController) and loaded.controller.observe_base
        loaded.controller.reset(1)
        obs, info = env.reset(seed=3)
        for _ in range(20):  # the controller sends what the training env sends for the actor's u
            sent = loaded.controller.act(np.asarray(obs[:6])[None], batch_info(info))[0]
            with torch.no_grad():
                u = actor(torch.from_numpy(np.asarray(obs, np.float32))[None])[0].numpy()
            obs, _, _, _, info = env.step(u)
            assert np.allclose(sent, env.last_action, atol=1e-5)
    records, _ = evaluate(load_controller(run), load_scenario("task1-current"))
    assert records[0].observations.shape[1] == 6  # the scenario's own observation


def test_policy_file_observe_base_is_checked() -> None:
    base = _residual_policy({"base": "pid", "scale": 0.3, "observe_base": True})
    base["observation"] = {"names": ["a", "b", "base_action:F1"], "shape": [3], "dtype": "float32"}
    pf = PolicyFile.from_dict(base)
    assert pf.observes_base and pf.env_observation_names == ("a", "b") and pf.to_dict() == base
    with pytest.raises(PolicyFileError, match=r"residual\.observe_base.*end with \['base_action:F1'\]"):
        PolicyFile.from_dict({**base, "observation": {"names": ["a", "b", "c"]}})
    with pytest.raises(PolicyFileError, match=r"residual\.observe_base.*true or false"):
        PolicyFile.from_dict({**base, "residual": {**base["residual"], "observe_base": "yes"}})
    with pytest.raises(PolicyFileError, match=r"'residual\.gate' has 3 entries; the observation has 2"):
        PolicyFile.from_dict({**base, "residual": {**base["residual"], "gate": [0.1, 0.1, 0.1]}})
    assert not PolicyFile.from_dict(_residual_policy({"base": "pid", "scale": 0.3})).observes_base

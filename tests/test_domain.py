"""Model mismatch, per-episode domain randomisation and runaway truncation of the envs."""

from __future__ import annotations

import numpy as np
import pytest

from uuvrl.domain import DomainRandomisation
from uuvrl.envs import UUVEnv
from uuvrl.learning.config import Config, apply_overrides
from uuvrl.vehicles.odin import OdinParams
from uuvrl.vehicles.perturb import ModelScale, scaled_vehicle

RICH = {"current_probability": 1.0, "fault_probability": 1.0,
        "model_spread": {"mass": 0.2, "added_mass": 0.2, "damping": 0.2, "buoyancy": 0.01}}


def test_scaled_odin_parameters_by_hand() -> None:
    p = OdinParams()
    v = scaled_vehicle("odin", {"mass": 1.2, "added_mass": 0.5, "damping": 2.0, "buoyancy": 1.01})
    assert v.params[0] == pytest.approx(1.2 * p.m + 0.5 * p.Z_wdot)
    assert v.params[1] == pytest.approx(1.2 * p.Ixx)
    assert v.params[3] == pytest.approx(1.01 * p.B - p.W)  # weight kept, buoyancy scaled
    damping = (p.Z_w, p.Z_ww, p.K_p, p.K_pp, p.M_q, p.M_qq)
    assert v.params[4:].tolist() == pytest.approx([2 * d for d in damping])


def test_buoyancy_mismatch_makes_odin_rise_at_the_rate_newton_gives() -> None:
    """Zero thrust, level, at rest: M w' = -(B' - W) - Z_w w (NED, w > 0 is down; the quadratic
    term is of order w^2, negligible here), so w(t) = a tau (1 - exp(-t / tau)), tau = M / Z_w."""
    p = OdinParams()
    env = UUVEnv(model_scale={"buoyancy": 1.02}, dt=0.01, initial_state=[2, 0, 0, 0, 0, 0], target=[2, 0, 0])
    env.reset(seed=0)
    env.step(np.zeros(4))
    w = env.unwrapped.engine.x[0, 3]
    mass = p.m + p.Z_wdot
    a, tau = -(1.02 * p.B - p.W) / mass, mass / p.Z_w
    assert w == pytest.approx(a * tau * (1 - np.exp(-0.01 / tau)), rel=1e-5)
    assert w < 0


def test_model_scale_errors_name_the_key() -> None:
    with pytest.raises(ValueError, match=r"model_scale\.mass must be in"):
        ModelScale.from_mapping({"mass": 9.0})
    with pytest.raises(ValueError, match=r"unknown model_scale key\(s\) \['weight'\]"):
        UUVEnv(model_scale={"weight": 1.1})


def _episode(env: UUVEnv, seed: int, steps: int = 300) -> tuple[np.ndarray, dict]:
    env.reset(seed=seed)
    world = env.unwrapped.engine.world
    xs = []
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(np.full(4, -0.2))
        xs.append(env.unwrapped.engine.x[0].copy())
        if term or trunc:
            break
    return np.array(xs), ({} if world is None else world.describe())


def test_domain_draws_are_seeded_and_change_per_episode() -> None:
    a, b = UUVEnv(domain=RICH), UUVEnv(domain=RICH)
    xa, wa = _episode(a, 3)
    xb, wb = _episode(b, 3)
    assert wa == wb and np.array_equal(xa, xb)
    worlds = [_episode(a, s, 1)[1] for s in range(12)]
    assert len({str(w) for w in worlds}) == 12
    kinds = {w["current"]["name"] for w in worlds}
    assert len(kinds) >= 3  # paper-random, sine-random, constant-force, gauss-markov
    assert {w["fault"]["thruster"] for w in worlds} <= {1, 2, 3, 4}
    for w in worlds:
        assert all(0.79 <= w["model"][k] <= 1.21 for k in ("mass", "added_mass", "damping"))
        assert 0.99 <= w["model"]["buoyancy"] <= 1.01


def test_drawn_world_reaches_the_simulator() -> None:
    env = UUVEnv(domain={"fault_probability": 1.0, "fault_onset_s": [0, 0], "fault_efficiency": [0.5, 0.5],
                         "model_spread": {"damping": 0.3}})
    env.reset(seed=1)
    world = env.unwrapped.engine.world
    sim = env.unwrapped.simulator
    assert sim.params.tolist() == pytest.approx(scaled_vehicle("odin", world.model).params.tolist())
    _, _, _, _, info = env.step(np.full(4, 0.5))
    applied = info["thrust_applied_n"]
    k = world.fault.thruster - 1
    assert applied[k] == pytest.approx(0.5 * 30.0)  # 0.5 x 60 N at efficiency 0.5
    assert np.delete(applied, k) == pytest.approx(np.full(3, 30.0))


def test_domain_that_draws_nothing_leaves_the_episode_as_without() -> None:
    x0, _ = _episode(UUVEnv(), 5)
    x1, _ = _episode(UUVEnv(domain={}), 5)
    assert np.array_equal(x0, x1)


def test_domain_needs_one_vehicle_per_env_and_known_keys() -> None:
    from uuvrl.envs import UUVVectorEnv

    with pytest.raises(ValueError, match="one vehicle per env"):
        UUVVectorEnv(2, domain=RICH)
    with pytest.raises(ValueError, match=r"unknown domain key\(s\) \['currents'\]"):
        DomainRandomisation.from_mapping({"currents": 1.0})
    with pytest.raises(ValueError, match="fault_probability must be a probability"):
        DomainRandomisation.from_mapping({"fault_probability": 1.5})


def test_runaway_truncates_without_terminating() -> None:
    env = UUVEnv(runaway=[1.0, 1.4], early_termination=False, initial_state=[0, 0, 0, 0, 0, 0],
                 target=[3, 0, 0])
    env.reset(seed=0)
    _, _, term, trunc, _ = env.step(np.zeros(4))
    assert trunc and not term and env.unwrapped.engine.runaway_rows[0]
    env = UUVEnv(runaway=[5.0, 1.4], initial_state=[3, 0, 0, 0, 0, 0], target=[3, 0, 0])
    env.reset(seed=0)
    assert not env.step(np.zeros(4))[3]


def test_training_config_reaches_domain_and_runaway() -> None:
    cfg = apply_overrides(Config(), ["env.domain.current_probability=0.5", "env.runaway=[8, 1.4]",
                                             "env.model_scale.damping=1.1"])
    kw = cfg.env.make_kwargs()
    assert kw["domain"] == {"current_probability": 0.5} and kw["runaway"] == [8.0, 1.4]
    assert kw["model_scale"] == {"damping": 1.1}
    with pytest.raises(ValueError, match=r"env\.domain: domain\.current_probability"):
        apply_overrides(Config(), ["env.domain.current_probability=2"])
    with pytest.raises(ValueError, match=r"env\.runaway"):
        apply_overrides(Config(), ["env.runaway=[1]"])


def test_far_starts_put_episodes_in_the_papers_test_region() -> None:
    """``far_start_probability``: that share of random episodes starts 4 m or more from its
    target with roll and pitch of 0.5 rad or more (where the paper's test starts); 0 keeps the
    uniform draws exactly."""
    from uuvrl.tasks import get_task

    task = get_task("depth-attitude", {"far_start_probability": 0.4})
    ep = task.sample_episode(np.random.default_rng(0), 4000, "random")
    gap = np.abs(ep.task_state[:, 0] - ep.goal[:, 0])
    angles = np.abs(ep.task_state[:, 1:3]).min(axis=1)
    far = (gap >= 4.0 - 1e-9) & (angles >= 0.5)
    assert 0.37 < far.mean() < 0.43  # uniform draws alone land there in about 1 %
    uniform = get_task("depth-attitude", {}).sample_episode(np.random.default_rng(0), 4000, "random")
    u_gap = np.abs(uniform.task_state[:, 0] - uniform.goal[:, 0])
    u_far = (u_gap >= 4.0) & (np.abs(uniform.task_state[:, 1:3]).min(axis=1) >= 0.5)
    assert u_far.mean() < 0.02
    off = get_task("depth-attitude", {"far_start_probability": 0.0})
    again = off.sample_episode(np.random.default_rng(0), 4000, "random")
    assert np.array_equal(again.task_state, uniform.task_state)
    with pytest.raises(ValueError, match="far_start_probability"):
        get_task("depth-attitude", {"far_start_probability": 1.5})

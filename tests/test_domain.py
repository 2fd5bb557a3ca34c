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


# -- sim-to-real draws: thruster lag, battery voltage, control delay, sensor bias --------------------
HOLD = {"initial_state": [2.0, 0.1, -0.1, 0.0, 0.0, 0.0], "target": [3.0, 0.0, 0.0]}
"""A fixed start and target, so that two envs differ only by their options."""


@pytest.mark.parametrize("volts", [13.5, 16.8])
def test_battery_voltage_saturates_at_the_t200_limit_never_above_nominal(volts: float) -> None:
    from uuvrl.vehicles.bluerov2 import bluerov2_heavy, bluerov2_thrust_limit_n

    env = UUVEnv(vehicle="bluerov2-heavy", domain={"battery_volts": [volts, volts]}, **HOLD)
    env.reset(seed=0)
    nominal = env.unwrapped.vehicle.thrust_limit_n[4]
    expected = min(bluerov2_thrust_limit_n(volts), nominal)
    assert env.unwrapped.engine.world.battery_volts == volts
    _, _, _, _, info = env.step(np.ones(4))
    assert info["thrust_applied_n"][4:] == pytest.approx(np.full(4, expected), rel=1e-12)
    assert info["thrust_applied_n"][:4].tolist() == [0.0] * 4  # horizontal thrusters held
    if volts == 13.5:  # below the 16 V curve's 39.9 N: the same motion as a 13.5 V vehicle
        assert expected == pytest.approx(33.0, abs=0.1) and expected < nominal - 5
        same = UUVEnv(vehicle=bluerov2_heavy(volts), **HOLD)
        same.reset(seed=0)
        assert np.array_equal(same.step(np.ones(4))[4]["state"], info["state"])
    else:  # the curve gives more at 16.8 V, the vehicle's nominal limit holds
        assert bluerov2_thrust_limit_n(volts) > nominal + 1 and expected == nominal
    _, _, _, _, info = env.step(-np.ones(4))
    assert info["thrust_applied_n"][4:] == pytest.approx(np.full(4, -expected), rel=1e-12)
    sim = env.unwrapped.simulator  # every thruster saturates there, even on a command above nominal
    res = sim.step(np.zeros((1, sim.vehicle.n_state)), np.full((1, 8), 100.0))
    assert res.thrust_command_n[0] == pytest.approx(np.full(8, expected), rel=1e-12)


def test_drawn_thruster_lag_reaches_the_simulator() -> None:
    env = UUVEnv(domain={"thruster_lag_s": [0.02, 0.06]}, **HOLD)
    lags = []
    for seed in range(3):
        env.reset(seed=seed)
        lag = env.unwrapped.simulator.thruster_lag_s
        assert 0.02 <= lag <= 0.06 and lag == env.unwrapped.engine.world.thruster_lag_s
        lags.append(lag)
    assert len(set(lags)) == 3  # a new lag every episode
    _, _, _, _, info = env.step(np.ones(4))  # from zero produced thrust, the full 60 N commanded
    produced = env.unwrapped.engine.thrust_state_n[0]
    # f = F (1 - exp(-dt / lag)); RK4 over 12 sub-steps is within 1e-5 of it
    assert produced == pytest.approx(np.full(4, 60.0 * (1.0 - np.exp(-0.1 / lag))), rel=1e-5)
    fixed = UUVEnv(thruster_lag_s=lag, **HOLD)
    fixed.reset(seed=2)
    _, _, _, _, ref = fixed.step(np.ones(4))
    assert np.array_equal(ref["state"], info["state"])
    assert np.array_equal(fixed.unwrapped.engine.thrust_state_n[0], produced)


def test_drawn_control_delay_replaces_the_fixed_one() -> None:
    env = UUVEnv(control_delay_steps=2, domain={"control_delay_steps": [1, 1]}, **HOLD)
    env.reset(seed=0)
    assert env.unwrapped.engine.world.control_delay_steps == 1
    applied = [env.step(np.full(4, a))[4]["thrust_applied_n"] for a in (0.5, -0.3, 0.1)]
    assert applied[0].tolist() == [0.0] * 4
    assert applied[1] == pytest.approx(np.full(4, 0.5 * 60.0))
    assert applied[2] == pytest.approx(np.full(4, -0.3 * 60.0))
    drawn = set()
    for seed in range(12):
        env = UUVEnv(domain={"control_delay_steps": [0, 2]}, **HOLD)
        env.reset(seed=seed)
        d = env.unwrapped.engine.world.control_delay_steps
        zeros = 0
        while not env.step(np.full(4, 0.5))[4]["thrust_applied_n"].any():
            zeros += 1
        assert zeros == d
        drawn.add(d)
    assert drawn == {0, 1, 2}  # both ends of the inclusive range


def test_drawn_sensor_bias_offsets_observation_and_measured_state() -> None:
    widths = [0.5, 0.1, 0.2, 0.3, 0.05, 0.02]
    fixed = np.array([0.1, 0.0, 0.0, 0.0, 0.0, -0.01])
    env = UUVEnv(domain={"sensor_bias": widths}, sensor_bias=fixed.tolist(), **HOLD)
    plain = UUVEnv(**HOLD)
    obs, info = env.reset(seed=4)
    obs0, _ = plain.reset(seed=4)
    drawn = np.array(env.unwrapped.engine.world.sensor_bias)
    assert np.all(np.abs(drawn) <= widths) and np.all(drawn != 0)
    assert len(set(np.round(drawn / widths, 9))) == 6  # one draw per entry
    # ODIN's observation is [z_err, phi_err, theta_err, w, p, q], its state [z, phi, theta, w, p, q]
    assert obs[0] == pytest.approx(info["state"][0] - HOLD["target"][0] + fixed[0] + drawn[0], abs=1e-6)
    for _ in range(2):
        assert obs - obs0 == pytest.approx(fixed + drawn, abs=1e-6)
        assert info["measured_state"] - info["state"] == pytest.approx(fixed + drawn, abs=1e-12)
        obs, _, _, _, info = env.step(np.full(4, 0.3))
        obs0, _, _, _, _ = plain.step(np.full(4, 0.3))
    env.reset(seed=5)
    assert not np.allclose(env.unwrapped.engine.world.sensor_bias, drawn)  # a new draw per episode


BASE = {"current_probability": 0.5, "fault_probability": 0.5}
PINNED_CURRENT = ("paper-random", 33.05597181341465, 0.7142223654075871)
"""Seed 3 under ``BASE``, as drawn before the sim-to-real block: current kind, Z amplitude (N), phase."""
PINNED_FAULT = (3, 0.4306280204141778, 17.60395714314422)
"""The same episode's fault: thruster, efficiency, onset (s)."""
PINNED_STATE = [0.42957388407839575, -0.5239935431200897, 0.6057050903160441, 0.036970318454447634,
                0.04470557249371052, 0.04470557249371052]
"""Its state after one step of action -0.2 (ODIN, [z, phi, theta, w, p, q])."""
PINNED_NEXT = [("constant-force", None), ("constant-force", 1), ("sine-random", None)]
"""The next three episodes without a seed (the stream goes on): current kind, faulty thruster."""
PINNED_NEXT_OMEGA = 0.04931810640453788
"""The third one's sine frequency, rad/s."""


def test_configs_without_sim_to_real_keys_draw_as_before() -> None:
    """The sim-to-real block is drawn last and only when one of its keys is set: the worlds and
    states of older configs are those they were before it existed."""
    unset = {**BASE, "thruster_lag_s": None, "battery_volts": None, "control_delay_steps": None,
             "sensor_bias": None}
    for seed in (3, 8):
        xa, wa = _episode(UUVEnv(domain=BASE), seed, 40)
        xb, wb = _episode(UUVEnv(domain=unset), seed, 40)
        assert wa == wb and np.array_equal(xa, xb)
    # seed 3's world under BASE as the draws gave it before the block was added
    x, w = _episode(UUVEnv(domain=BASE), 3, 1)
    assert x[0].tolist() == pytest.approx(PINNED_STATE, rel=1e-9)
    assert w["current"]["name"] == PINNED_CURRENT[0]
    assert w["current"]["amplitude"][0] == pytest.approx(PINNED_CURRENT[1], rel=1e-12)
    assert w["current"]["phase"] == pytest.approx(PINNED_CURRENT[2], rel=1e-12)
    assert (w["fault"]["thruster"], w["fault"]["efficiency"], w["fault"]["onset_s"]) == \
        pytest.approx(PINNED_FAULT, rel=1e-12)
    assert w["thruster_lag_s"] is w["battery_volts"] is w["control_delay_steps"] is w["sensor_bias"] is None
    env = UUVEnv(domain=BASE)
    env.reset(seed=3)
    nxt = []
    for _ in PINNED_NEXT:
        env.reset()
        w = env.unwrapped.engine.world.describe()
        nxt.append((None if w["current"] is None else w["current"]["name"],
                    None if w["fault"] is None else w["fault"]["thruster"]))
    assert nxt == PINNED_NEXT and w["current"]["omega"] == pytest.approx(PINNED_NEXT_OMEGA, rel=1e-12)
    spread = {**BASE, "model_spread": {"mass": 0.2, "damping": 0.2}}
    for seed in range(6):
        xa, wa = _episode(UUVEnv(domain=spread), seed, 40)
        xb, wb = _episode(UUVEnv(domain={**spread, "sensor_bias": [0.1] * 6}), seed, 40)
        drawn = ("current", "fault", "model")
        assert [wb[k] for k in drawn] == [wa[k] for k in drawn]
        assert wb["sensor_bias"] is not None
        assert np.array_equal(xa, xb)  # an offset changes what is measured, not the motion


def test_bad_sim_to_real_values_are_refused_naming_the_key() -> None:
    bad = [({"control_delay_steps": [0, 1.5]}, r"domain\.control_delay_steps must be whole numbers"),
           ({"control_delay_steps": [2, 1]}, r"domain\.control_delay_steps must satisfy"),
           ({"sensor_bias": [0.1] * 5}, r"domain\.sensor_bias must be 6 half-widths >= 0"),
           ({"sensor_bias": [0.1, 0.1, -0.1, 0.1, 0.1, 0.1]}, r"domain\.sensor_bias must be 6 half-widths"),
           ({"thruster_lag_s": [0.05, 0.01]}, r"domain\.thruster_lag_s must satisfy 0\.0 <= low <= high"),
           ({"battery_volts": [16]}, r"domain\.battery_volts must be a pair")]
    for spec, message in bad:
        with pytest.raises(ValueError, match=message):
            DomainRandomisation.from_mapping(spec)
    with pytest.raises(ValueError, match=r"'domain\.battery_volts' needs a vehicle with T200 thrusters "
                       r"\['bluerov2-heavy'\], got 'odin'"):
        UUVEnv(domain={"battery_volts": [14, 16]})
    # RK4 diverges on a lag far below its sub-step: refused when the env is built, not at a reset
    with pytest.raises(ValueError, match=r"'domain\.thruster_lag_s' = \[0\.001, 0\.05\]: every drawn lag "
                                         r"must be at least half the RK4 sub-step \(0\.00416667 s\)"):
        UUVEnv(domain={"thruster_lag_s": [0.001, 0.05]})
    with pytest.raises(ValueError, match=r"option thruster_lag_s = 0\.001 s is below half the RK4 sub-step"):
        UUVEnv(thruster_lag_s=0.001)
    UUVEnv(domain={"thruster_lag_s": [0.0, 0.0]}).reset(seed=0)  # no lag at all is fine


def test_training_config_reaches_the_sim_to_real_draws_and_obs_noise() -> None:
    from uuvrl.learning.episodes import make_env

    cfg = apply_overrides(Config(), ["env.domain.battery_volts=[14, 16]", "env.obs_noise_std=0.01",
                                     "env.id=uuvrl/BlueROV2DepthAttitude-v0"])
    kw = cfg.env.make_kwargs()
    assert kw["domain"] == {"battery_volts": [14, 16]} and kw["obs_noise_std"] == 0.01
    env = make_env(cfg)
    env.reset(seed=0)
    engine = env.unwrapped.engine
    assert engine.domain.battery_volts == (14.0, 16.0) and 14.0 <= engine.world.battery_volts <= 16.0
    assert engine.noise_std.tolist() == [0.01] * 6
    per_entry = apply_overrides(Config(), ["env.obs_noise_std=[0.01, 0, 0, 0.02, 0, 0]"])
    assert per_entry.env.make_kwargs()["obs_noise_std"] == [0.01, 0.0, 0.0, 0.02, 0.0, 0.0]
    assert "obs_noise_std" not in Config().env.make_kwargs()
    with pytest.raises(ValueError, match=r"env\.obs_noise_std"):
        apply_overrides(Config(), ["env.obs_noise_std=-1"])

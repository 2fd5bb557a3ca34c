"""Classical baselines: LQR (stable closed loop, no offset under a constant force), MPC (thrust
bounds, reaches the task-1 target), the controller registry and its errors, the new metrics."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import uuvrl  # noqa: F401
from uuvrl.controllers.lqr import LQRConfig, LQRController, linearise
from uuvrl.controllers.registry import build_controller, controller_for_env, parse_spec
from uuvrl.experiments.evaluation import evaluate, load_controller
from uuvrl.experiments.metrics import thruster_chatter, thruster_peak
from uuvrl.experiments.scenarios import load_scenario
from uuvrl.rollout import run_episode
from uuvrl.vehicles import get_vehicle, odin

ODIN = odin()


def paper_env(env_id: str = "uuvrl/DepthAttitude-v0", **kw):
    return gym.make(env_id, scenario="paper", early_termination=False, **kw)


@pytest.mark.parametrize(("vehicle", "dt"), [("odin", 0.1), ("odin", 0.5), ("bluerov2-heavy", 0.1)])
def test_lqr_closed_loop_is_stable(vehicle: str, dt: float) -> None:
    ctrl = LQRController(get_vehicle(vehicle), dt)
    for target in ([5.0, 0.0, 0.0], [2.0, 0.2, -0.2]):
        d = ctrl.design(np.array(target))
        eig = d.closed_loop_eigenvalues()
        assert eig.shape == (9,)
        assert np.max(np.abs(eig)) < 1.0, eig
        # the continuous open loop has the pure integrators of z and of the 3 error integrals
        assert np.sum(np.abs(np.linalg.eigvals(d.A)) < 1e-9) >= 3


def test_lqr_equilibrium_force_and_linear_model() -> None:
    p = ODIN
    _, tau_eq, A, B = linearise(p, np.array([5.0, 0.0, 0.0]), np.array([0, 1, 2]),
                                   np.arange(6))
    assert tau_eq == pytest.approx([1224.17 - 1226.25, 0.0, 0.0], abs=1e-6)
    assert A[3, 3] == pytest.approx(-100.0 / (125.0 + 62.39), rel=1e-5)
    assert A[4, 4] == pytest.approx(-230.0 / 4.629, rel=1e-5)
    assert B[3, 0] == pytest.approx(1.0 / (125.0 + 62.39), rel=1e-6)


def test_lqr_integral_removes_constant_force_offset() -> None:
    env = paper_env(current="constant-force", current_params={"value": [25.0, 6.0, -6.0]}, max_steps=400)
    ctrl = controller_for_env("lqr", env)
    rec = run_episode(ctrl, env, seed=0)
    final = rec.errors()[-1]
    assert np.abs(final) == pytest.approx(0.0, abs=5e-3)
    no_int = LQRController(ODIN, 0.1, LQRConfig(integral=()), faults=None)
    rec0 = run_episode(no_int, env, seed=0)
    assert abs(rec0.errors()[-1, 0]) > 10 * abs(final[0])  # without integral action an offset stays


def test_lqr_fault_aware_allocation_credits_the_faulty_thruster() -> None:
    env = paper_env(faults=["4:dead"])
    aware = controller_for_env("lqr:fault_aware=true", env)
    plain = controller_for_env("lqr", env)
    info = {"state": np.array([[4.9, 0.0, 0.0, 0.0, 0.0, 0.0]]), "reference": np.array([[5.0, 0.0, 0.0]]),
            "t": np.array([1.0])}
    for c in (aware, plain):
        c.reset(1)
    assert aware.act(np.zeros((1, 6)), info)[0, 3] == 0.0  # the dead thruster is not used
    assert plain.act(np.zeros((1, 6)), info)[0, 3] != 0.0


@pytest.mark.parametrize("env_id", ["uuvrl/DepthTracking-v0", "uuvrl/BlueROV2DepthAttitude-v0"])
def test_lqr_runs_on_task2_and_bluerov2(env_id: str) -> None:
    env = paper_env(env_id, max_steps=200)
    rec = run_episode(controller_for_env("lqr", env), env, seed=0)
    assert np.all(np.abs(rec.actions) <= 1.0)
    assert np.abs(rec.errors()[-50:]).mean(axis=0)[0] < 0.3


def test_mpc_respects_bounds_and_reaches_the_task1_target() -> None:
    pytest.importorskip("casadi")
    env = paper_env(max_steps=300)
    ctrl = controller_for_env("mpc", env)
    raw = []
    obs, info = env.reset(seed=0)
    ctrl.reset(1)
    from uuvrl.controllers.base import batch_info

    limit = env.unwrapped.vehicle.thrust_limit_n
    for _ in range(300):
        a = ctrl.act(obs[None], batch_info(info))
        raw.append(ctrl.u_raw[0].copy())
        obs, _, _, _, info = env.step(a[0])
        assert np.all(np.abs(info["thrust_command_n"]) <= limit + 1e-9)
    raw_arr = np.array(raw)
    assert np.max(np.abs(raw_arr)) <= 1.0 + 1e-6  # the solver's own commands are within the bounds
    assert np.max(np.abs(raw_arr)) > 0.99  # and it does use full thrust on the 4.8 m step
    state = info["state"]
    assert abs(state[0] - 5.0) < 0.05 and abs(state[1]) < 0.02 and abs(state[2]) < 0.02


def test_mpc_is_odin_only_with_a_clear_error() -> None:
    pytest.importorskip("casadi")
    with pytest.raises(ValueError, match="model of \\['odin'\\] only"):
        build_controller("mpc", get_vehicle("bluerov2-heavy"), 0.1, "depth-attitude")


def test_registry_errors_list_the_choices() -> None:
    choices = r"\['pid', 'pid-tuned', 'lqr', 'mpc'\]"
    with pytest.raises(ValueError, match=rf"unknown controller 'lqg'; choose one of {choices}"):
        parse_spec("lqg")
    with pytest.raises(ValueError, match="has no option 'horizn'; options are"):
        parse_spec("mpc:horizn=3")
    with pytest.raises(ValueError, match="KEY=VALUE"):
        parse_spec("mpc:fault_aware")
    with pytest.raises(ValueError, match="solver 'osqp' is not one of"):
        build_controller("mpc:solver=osqp", ODIN, 0.1, "depth-attitude")
    with pytest.raises(ValueError, match="integral channels \\['psi'\\]"):
        build_controller("lqr:integral=[z,psi]", ODIN, 0.1)
    with pytest.raises(ValueError, match="unknown controller"):
        load_controller("lqg")
    entry, options = parse_spec("lqr:x_max=[0.1,0.05,0.05,0.5,0.5,0.5],fault_aware=true")
    assert entry.name == "lqr" and options["fault_aware"] is True and len(options["x_max"]) == 6


def test_evaluate_a_named_controller_records_compute_per_step() -> None:
    sc = load_scenario("task1-fault")
    _, m = evaluate(load_controller("lqr:fault_aware=true"), sc)
    assert m["label"] == "LQR (fault-aware)"
    assert m["mean"]["compute_ms"]["p99"] > 0
    assert m["mean"]["thruster_peak_n"] >= m["mean"]["thruster_usage_n"] > 0


def test_thruster_peak_and_chatter() -> None:
    f = np.array([[1.0, -1.0], [3.0, -1.0], [-2.0, 0.0]])
    assert thruster_peak(f) == pytest.approx(4.0)
    # steps: |1|+|-1| from zero = 2, then 2 + 0 = 2, then 5 + 1 = 6 -> mean 10/3
    assert thruster_chatter(f) == pytest.approx(10.0 / 3.0)
    assert np.isnan(thruster_chatter(np.zeros((0, 2))))


def test_pid_tuned_reads_the_committed_gains_and_tuning_runs_small() -> None:
    pytest.importorskip("optuna")
    from uuvrl.controllers.pid import PIDController
    from uuvrl.controllers.registry import tuned_gains
    from uuvrl.experiments.pid_tuning import training_scenarios, tune

    for task in ("depth-attitude", "depth-tracking"):
        g = tuned_gains(task)
        ctrl = build_controller("pid-tuned", ODIN, 0.1, task)
        assert isinstance(ctrl, PIDController) and ctrl.config.depth.kp == pytest.approx(g["depth"][0])
        # tuned on random scenarios, checked on others: it beats the paper's PID on its objective
        assert g["objective"]["validation_tuned"] < g["objective"]["validation_paper"]
    a = training_scenarios("depth-attitude", 4, seed=0)
    b = training_scenarios("depth-attitude", 4, seed=1000)
    assert a == training_scenarios("depth-attitude", 4, seed=0) and a != b
    res = tune("depth-attitude", trials=2, seed=0, n_train=1, n_valid=1, n_steps=30)
    assert set(res["objective"]) == {"train_tuned", "train_paper", "validation_tuned", "validation_paper"}


def test_train_expert_takes_any_named_controller() -> None:
    pytest.importorskip("torch")
    from uuvrl.learning.trainer import make_expert

    env = paper_env()
    assert isinstance(make_expert(env, "lqr"), LQRController)
    assert make_expert(env, "paper").dt == pytest.approx(0.1)
    with pytest.raises(ValueError, match=r"train.expert 'bogus' is not known; allowed: 'paper' or one of"):
        make_expert(env, "bogus")


def test_deploy_takes_named_controllers() -> None:
    from uuvrl.hardware.deploy import deploy_controller

    v = get_vehicle("bluerov2-heavy")
    adapter = deploy_controller("lqr", v, "depth-attitude", 0.1)
    adapter.reset()
    x = np.zeros((1, v.n_state))
    x[0, 2] = 1.0
    thrust = adapter.thrust_n(np.zeros((1, 6)), {"state": x, "reference": np.array([[1.5, 0.0, 0.0]]),
                                                "t": np.array([0.0])})
    assert adapter.name == "lqr" and np.all(thrust[:4] == 0) and np.all(thrust[4:] < 0)  # go down
    with pytest.raises(ValueError, match="use 'lqr' or 'pid' there"):
        deploy_controller("mpc", v, "depth-attitude", 0.1)


@pytest.mark.parametrize(("spec", "message"), [
    ("lqr:x_max=3", "LQR x_max must be 6 finite numbers > 0"),
    ("lqr:integral=z", "LQR integral must be a list of channels"),
    ("lqr:fault_aware=maybe", "LQR fault_aware must be true or false"),
    ("lqr:effort=-1", "LQR effort must be a finite number > 0"),
    ("pid:reading=volts", "PID reading 'volts' is not one of"),
])
def test_bad_settings_get_clear_errors(spec: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        build_controller(spec, ODIN, 0.1, "depth-attitude")


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_box_qp_reaches_the_minimum_of_scipy_bounded_least_squares(seed: int) -> None:
    """The MPC's Gauss-Newton step: min |J x + r|^2 + lm |x|^2 within bounds, against scipy's
    bounded least squares (an independent solver), with many bounds active."""
    from scipy.optimize import lsq_linear

    from uuvrl.controllers.mpc import box_qp

    rng = np.random.default_rng(seed)
    jac, r, lm = rng.normal(size=(120, 40)), rng.normal(size=120) * 10, 1e-3
    u = rng.uniform(-1, 1, 40)
    lb, ub = -1 - u, 1 - u
    x = box_qp(jac.T @ jac + lm * np.eye(40), jac.T @ r, lb, ub)
    ref = lsq_linear(np.vstack([jac, np.sqrt(lm) * np.eye(40)]), -np.concatenate([r, np.zeros(40)]),
                     bounds=(lb, ub), method="bvls").x
    assert np.all(x >= lb - 1e-12) and np.all(x <= ub + 1e-12)
    at_bounds = np.sum((np.abs(ref - lb) < 1e-9) | (np.abs(ref - ub) < 1e-9))
    assert at_bounds >= 5  # the bounds matter in this problem
    np.testing.assert_allclose(x, ref, atol=1e-6)

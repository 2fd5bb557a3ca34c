"""Classical baselines: LQR (stable closed loop, no offset under a constant force), MPC (thrust
bounds, reaches the task-1 target on ODIN and the BlueROV2, its 6-DOF model is the vehicle's), the
controller registry and its errors, the new metrics."""

from __future__ import annotations

import dataclasses
import importlib.util
from pathlib import Path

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
from uuvrl.vehicles.bluerov2 import THRUSTER_DIRECTIONS, THRUSTER_POSITIONS_M, bluerov2_heavy_params
from uuvrl.vehicles.rigid_body import RigidBodyParams, rigid_body_vehicle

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


def test_mpc_on_bluerov2_respects_bounds_and_reaches_the_task1_target() -> None:
    pytest.importorskip("casadi")
    from uuvrl.controllers.base import batch_info

    env = paper_env("uuvrl/BlueROV2DepthAttitude-v0", max_steps=200)
    ctrl = controller_for_env("mpc", env)
    obs, info = env.reset(seed=0)
    ctrl.reset(1)
    limit = env.unwrapped.vehicle.thrust_limit_n
    raw, states = [], []
    for _ in range(200):
        a = ctrl.act(obs[None], batch_info(info))
        raw.append(ctrl.u_raw[0].copy())
        obs, _, _, _, info = env.step(a[0])
        assert np.all(np.abs(info["thrust_command_n"]) <= limit + 1e-9)
        assert np.all(info["thrust_command_n"][:4] == 0.0)  # the horizontal thrusters are not used
        states.append(info["state"][[2, 3, 4]])
    raw_arr = np.array(raw)
    assert np.max(np.abs(raw_arr)) <= 1.0 + 1e-6 and np.max(np.abs(raw_arr)) > 0.99
    last = np.abs(np.array(states[-50:]) - [5.0, 0.0, 0.0]).max(axis=0)  # 15-20 s
    assert last[0] < 0.01 and last[1] < 0.01 and last[2] < 0.01, last


def _off_diagonal_rigid_body():
    """A 6-DOF vehicle with every coupling the BlueROV2 lacks: CG off the origin, products of
    inertia, a full added-mass matrix."""
    p = bluerov2_heavy_params()
    ma = np.diag(p.added_mass)
    ma[0, 4] = ma[4, 0] = 0.3
    ma[1, 3] = ma[3, 1] = -0.2
    ma[2, 5] = ma[5, 2] = 0.1
    params = dataclasses.replace(p, r_g=(0.01, -0.005, 0.02), r_b=(0.005, 0.002, -0.03),
                                 I_products=(0.01, -0.02, 0.015), added_mass=tuple(ma.ravel()))
    assert isinstance(params, RigidBodyParams)
    return rigid_body_vehicle("rigid-body-coupled", params, THRUSTER_POSITIONS_M, THRUSTER_DIRECTIONS, 40.0)


@pytest.mark.parametrize("which", ["bluerov2-heavy", "scaled", "coupled"])
def test_mpc_rigid_body_model_is_the_vehicles_derivative(which: str) -> None:
    """The MPC's CasADi 6-DOF model against the vehicle's own compiled derivative at random states
    and thrusts: within 1e-9 relative with |v| exact; with the solver's smoothing of |v| within
    |M^-1| D_quad e / 2 (5.3e-6 m/s^2 at most on the BlueROV2)."""
    ca = pytest.importorskip("casadi")
    from uuvrl.controllers.mpc import ABS_SMOOTHING, rigid_body_casadi
    from uuvrl.vehicles.perturb import scaled_vehicle
    from uuvrl.vehicles.rigid_body import _P_DQUAD, _P_MINV

    if which == "coupled":
        vehicle = _off_diagonal_rigid_body()
    elif which == "scaled":
        vehicle = scaled_vehicle("bluerov2-heavy", {"mass": 1.2, "damping": 0.7, "buoyancy": 1.05})
    else:
        vehicle = get_vehicle(which)
    exact = rigid_body_casadi(ca, vehicle, smoothing=0.0)
    smooth = rigid_body_casadi(ca, vehicle)
    prm = vehicle.params
    m_inv, d_quad = np.abs(prm[_P_MINV:_P_MINV + 36].reshape(6, 6)), prm[_P_DQUAD:_P_DQUAD + 6]
    rng = np.random.default_rng(0)
    for _ in range(100):
        x = np.concatenate([rng.uniform(-5, 5, 3), rng.uniform(-1.3, 1.3, 3), rng.uniform(-1.5, 1.5, 6)])
        tau = vehicle.layout @ (rng.uniform(-1, 1, vehicle.n_thrusters) * vehicle.thrust_limit_n)
        ref = vehicle.deriv_numpy(x, tau)
        got = np.asarray(exact(x, tau)).ravel()
        np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())
        # |v| (sqrt(v^2 + e) - |v|) = |v| e / (sqrt(v^2 + e) + |v|) <= e / 2: each quadratic damping
        # force moves by at most D_quad e / 2
        bound = m_inv @ (d_quad * ABS_SMOOTHING / 2)
        gap = np.abs(np.asarray(smooth(x, tau)).ravel() - got)
        assert np.all(gap[:6] == 0.0) and np.all(gap[6:] <= bound * (1 + 1e-6))


def test_mpc_step_model_is_rk4_of_the_vehicle_derivative() -> None:
    """One control period of the MPC's 9-state model against RK4 of ``Vehicle.deriv_numpy`` on
    the 12 states with the same two sub-steps (x, y, psi random: the 9 states do not read them)."""
    pytest.importorskip("casadi")
    from uuvrl.controllers.mpc import RIGID_BODY_SUBSTEP_S

    v = get_vehicle("bluerov2-heavy")
    ctrl = build_controller("mpc", v, 0.1, "depth-attitude")
    n_sub = round(0.1 / RIGID_BODY_SUBSTEP_S)
    h = 0.1 / n_sub

    def rk4(x, tau):
        for _ in range(n_sub):
            k1 = v.deriv_numpy(x, tau)
            k2 = v.deriv_numpy(x + h / 2 * k1, tau)
            k3 = v.deriv_numpy(x + h / 2 * k2, tau)
            k4 = v.deriv_numpy(x + h * k3, tau)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x

    rng = np.random.default_rng(1)
    for _ in range(20):
        x = np.concatenate([rng.uniform(-5, 5, 3), rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 6)])
        u = rng.uniform(-1, 1, 4)
        thrust = np.zeros(8)
        thrust[4:] = u * v.thrust_limit_n[4:]
        want = rk4(x, v.layout @ thrust)[ctrl.model_idx]
        got = np.asarray(ctrl.step_fn(x[ctrl.model_idx], u, np.zeros(3), np.ones(4))).ravel()
        # the |v| smoothing moves the accelerations by at most |M^-1| D_quad e / 2 (5.3e-6 m/s^2
        # in sway), so one period's velocities by about 5e-7
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)


def test_mpc_refuses_a_vehicle_it_has_no_model_of() -> None:
    pytest.importorskip("casadi")
    other = dataclasses.replace(ODIN, name="odin-like")
    with pytest.raises(ValueError, match=r"model of \['odin', 'bluerov2-heavy'\] only .*not of vehicle "
                                         r"'odin-like'; use 'lqr' or 'pid' there"):
        build_controller("mpc", other, 0.1, "depth-attitude")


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


@pytest.mark.parametrize(("vehicle", "task"), [("odin", "depth-attitude"), ("odin", "depth-tracking"),
                                             ("bluerov2-heavy", "depth-attitude")])
def test_pid_tuned_reads_the_committed_gains_and_beats_the_paper_pid_on_validation(
        vehicle: str, task: str) -> None:
    from uuvrl.controllers.pid import PIDController
    from uuvrl.controllers.registry import tuned_gains

    g = tuned_gains(task, vehicle)
    ctrl = build_controller("pid-tuned", get_vehicle(vehicle), 0.1, task)
    assert isinstance(ctrl, PIDController) and ctrl.config.reading == "newton"
    assert ctrl.config.depth.kp == pytest.approx(g["depth"][0])
    assert ctrl.config.pitch.kd == pytest.approx(g["pitch"][2])
    # tuned on random scenarios, checked on others: it beats the paper's PID on its objective, in
    # every reading the file records (on the BlueROV2 the newton one: the normalized one diverges)
    o = g["objective"]
    papers = {k: v for k, v in o.items() if k.startswith("validation_paper")}
    assert "validation_paper" in papers and (vehicle == "odin" or "validation_paper_newton" in papers)
    assert all(o["validation_tuned"] < v for v in papers.values()), o


def test_pid_tuning_scenarios_follow_the_vehicle_and_a_small_run() -> None:
    pytest.importorskip("optuna")
    from uuvrl.experiments.pid_tuning import RANGES, search_ranges, training_scenarios, tune

    a = training_scenarios("depth-attitude", 4, seed=0)
    b = training_scenarios("depth-attitude", 4, seed=1000)
    assert a == training_scenarios("depth-attitude", 4, seed=0) and a != b
    assert search_ranges("odin") == RANGES
    # the BlueROV2 is ~1/6 of ODIN's heave inertia and ~1/11 of its roll/pitch inertia
    rov = search_ranges("bluerov2-heavy")
    assert rov["depth_kp"][1] == pytest.approx(5000.0 * 32.18 / 187.39)
    assert rov["att_kd"][0] == pytest.approx(0.1 * (0.449 + 0.365) / (2 * 4.629))
    rov_sc = training_scenarios("depth-attitude", 30, seed=0, vehicle="bluerov2-heavy")
    faults = [int(s.options["faults"][0].split(":")[0]) for s in rov_sc if "faults" in s.options]
    currents = [s.options["current_params"] for s in rov_sc if "current" in s.options]
    assert faults and set(faults) <= {5, 6, 7, 8}  # only its vertical thrusters
    assert currents and all(c["channels"] == [2, 3, 4] for c in currents)  # Z, K, M of its 6 rows
    assert max(c["amplitude"][2] for c in currents) < 15.0 * 19.2 / 64.7  # its smaller M capacity
    with pytest.raises(ValueError, match=r"task 'depth-tracking' on vehicle 'bluerov2-heavy'.*"
                                         r"tasks there: \['depth-attitude'\]"):
        training_scenarios("depth-tracking", 1, seed=0, vehicle="bluerov2-heavy")
    res = tune("depth-attitude", trials=2, seed=0, n_train=1, n_valid=1, n_steps=30, vehicle="bluerov2-heavy")
    assert set(res["objective"]) == {"train_tuned", "train_paper", "train_paper_newton", "validation_tuned",
                                     "validation_paper", "validation_paper_newton"}
    assert res["vehicle"] == "bluerov2-heavy" and res["settings"]["ranges"] == rov


def test_tune_pid_merges_one_vehicle_into_the_gains_file(tmp_path: Path,
                                                         capsys: pytest.CaptureFixture[str]) -> None:
    """Tuning the BlueROV2 keeps ODIN's gains; a file of the first layout (ODIN only) is read."""
    pytest.importorskip("optuna")
    import json

    from uuvrl.cli import main
    from uuvrl.controllers.registry import tuned_gains

    out = tmp_path / "gains.json"
    odin_gains = tuned_gains("depth-attitude", "odin")
    out.write_text(json.dumps({"command": "uuvrl tune-pid", "tasks": {"depth-attitude": odin_gains}}))
    assert main(["tune-pid", "--vehicle", "bluerov2-heavy", "--tasks", "depth-tracking",
                 "--out", str(out)]) == 2
    assert "no env for that task; tasks there: ['depth-attitude']" in capsys.readouterr().err
    assert main(["tune-pid", "--vehicle", "bluerov2-heavy", "--trials", "1", "--scenarios", "1",
                 "--out", str(out)]) == 0
    data = json.loads(out.read_text())
    assert list(data["vehicles"]) == ["odin", "bluerov2-heavy"]
    assert tuned_gains("depth-attitude", "odin", out) == odin_gains
    assert tuned_gains("depth-attitude", "bluerov2-heavy", out)["vehicle"] == "bluerov2-heavy"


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
    if importlib.util.find_spec("casadi") is not None:
        mpc = deploy_controller("mpc", v, "depth-attitude", 0.1)
        mpc.reset()
        thrust = mpc.thrust_n(np.zeros((1, 6)), {"state": x, "reference": np.array([[1.5, 0.0, 0.0]]),
                                                 "t": np.array([0.0])})
        assert mpc.name == "mpc" and np.all(thrust[:4] == 0) and np.all(thrust[4:] < 0)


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


def test_learned_labels_tell_apart_runs_that_would_share_one(tmp_path: Path) -> None:
    """Two runs of one task whose folders end in the same seed get their folder names (a shared
    label would make one overwrite the other in the comparison); runs of different tasks, which
    never meet on a scenario, keep the short label."""
    from types import SimpleNamespace

    from uuvrl.experiments.baselines import learned_labels

    def run(path: str, task: str, label: str = "IL-TD3") -> SimpleNamespace:
        folder = tmp_path / path
        folder.mkdir(parents=True)
        return SimpleNamespace(label=label, source=str(folder), task=task, policy=object())

    loaded = [SimpleNamespace(label="PID", source="pid", task=None, policy=None),
              run("bc-from-pid-seed-1", "depth-attitude"), run("bc-from-mpc-seed-1", "depth-attitude"),
              run("paper/task2_algorithm-il-td3_seed-1", "depth-tracking"),
              run("task1-val/seed-0", "depth-attitude", "Residual TD3"),
              run("task2-val/seed-0", "depth-tracking", "Residual TD3")]
    assert learned_labels(loaded) == {
        1: "IL-TD3 (bc-from-pid-seed-1)", 2: "IL-TD3 (bc-from-mpc-seed-1)", 3: "IL-TD3 seed-1",
        4: "Residual TD3 seed-0", 5: "Residual TD3 seed-0"}
    clash = [run("a/seed-2", "depth-attitude"), run("b/seed-2", "depth-attitude")]
    assert set(learned_labels(clash).values()) == {"IL-TD3 (a/seed-2)", "IL-TD3 (b/seed-2)"}


def test_tuned_pid_refuses_a_vehicle_it_was_not_tuned_on(tmp_path: Path) -> None:
    """Gains are per vehicle: another vehicle (here the BlueROV2's model under another name), or
    the BlueROV2 with a file that has only ODIN's gains, is refused, not given someone else's."""
    import json

    from uuvrl.controllers.registry import tuned_gains, tuned_vehicles

    assert set(tuned_vehicles()) == {"odin", "bluerov2-heavy"}
    other = dataclasses.replace(get_vehicle("bluerov2-heavy"), name="rov-like")
    with pytest.raises(ValueError, match=r"'pid-tuned' has gains tuned on \['odin', 'bluerov2-heavy'\] only, "
                                         r"not on vehicle 'rov-like'; use 'pid', 'lqr' or 'mpc'"):
        build_controller("pid-tuned", other, 0.1, "depth-attitude")
    with pytest.raises(ValueError, match=r"no gains for task 'depth-tracking' on vehicle 'bluerov2-heavy'"):
        build_controller("pid-tuned", get_vehicle("bluerov2-heavy"), 0.1, "depth-tracking")
    odin_only = tmp_path / "odin.json"
    odin_only.write_text(json.dumps({"vehicles": {"odin": {"tasks": {"depth-attitude": {}}}}}))
    with pytest.raises(ValueError, match=r"tuned on \['odin'\] only, not on vehicle 'bluerov2-heavy'"):
        tuned_gains("depth-attitude", "bluerov2-heavy", odin_only)

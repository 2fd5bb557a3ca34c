"""The batched simulator against independent references and analytic limits."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from uuvrl.ocean import make_current
from uuvrl.simulator import SimulationError, Simulator
from uuvrl.thrusters import ThrusterFault
from uuvrl.vehicles import OdinParams, odin

DT = 0.1
STEPS = 600  # 60 s


def reference_solution(vehicle, x0, thrust, current, dt):  # type: ignore[no-untyped-def]
    """Tight DOP853 solve of the same equations, thrust held over each step."""
    prof = make_current(current)
    xs = [np.asarray(x0, dtype=float)]
    x = xs[0]
    for k, f in enumerate(thrust):
        tau_thr = vehicle.layout @ f

        def rhs(t, y, tau_thr=tau_thr):  # type: ignore[no-untyped-def]
            tau = tau_thr + prof.force(np.array([t]), vehicle.n_tau)[0]
            vc = prof.velocity(np.array([t]))[0]
            return vehicle.deriv_numpy(y, tau, vc)

        sol = solve_ivp(rhs, (k * dt, (k + 1) * dt), x, method="DOP853", rtol=1e-10, atol=1e-12)
        x = sol.y[:, -1]
        xs.append(x)
    return np.array(xs)


@pytest.mark.parametrize("current", ["none", "paper-task1", "paper-task2"])
def test_odin_matches_tight_ode_solve(current: str) -> None:
    v = odin()
    rng = np.random.default_rng(7)
    thrust = rng.uniform(-60.0, 60.0, size=(STEPS, 4))
    x0 = np.array([0.2, 1.0, -1.0, 0.0, 0.0, 0.0])
    sim = Simulator(v, dt=DT, current=current)
    states, applied = sim.rollout(x0[None], thrust[:, None, :])
    ref = reference_solution(v, x0, thrust, current, DT)
    err = np.abs(states[:, 0, :] - ref).max()
    assert err < 1e-4, f"max state error {err:.2e}"
    np.testing.assert_allclose(applied[:, 0], thrust)


def test_batch_equals_individual_runs() -> None:
    v = odin()
    rng = np.random.default_rng(1)
    n = 5
    x0 = rng.uniform(-0.5, 0.5, size=(n, 6))
    thrust = rng.uniform(-70.0, 70.0, size=(30, n, 4))
    sim = Simulator(v, dt=DT, current="paper-task1")
    batch, _ = sim.rollout(x0, thrust)
    for i in range(n):
        single, _ = sim.rollout(x0[i : i + 1], thrust[:, i : i + 1])
        np.testing.assert_array_equal(batch[:, i], single[:, 0])


def test_steady_heave_speed_is_analytic() -> None:
    """Z_w w + Z_w|w| w|w| = F_net at steady state (zero attitude)."""
    p = OdinParams()
    v = odin()
    f_each = -10.0  # pushes down (positive thrust pushes up)
    f_net = -4 * f_each - (p.B - p.W)  # Z minus the net buoyancy term, N (downward positive)
    w_exact = (-p.Z_w + math.sqrt(p.Z_w**2 + 4 * p.Z_ww * f_net)) / (2 * p.Z_ww)
    sim = Simulator(v, dt=DT)
    states, _ = sim.rollout(np.zeros((1, 6)), np.full((300, 1, 4), f_each))
    assert states[-1, 0, 3] == pytest.approx(w_exact, rel=1e-9)
    # and upward: the quadratic term changes sign with w
    f_each = 30.0
    f_net = -4 * f_each - (p.B - p.W)
    w_exact = (p.Z_w - math.sqrt(p.Z_w**2 - 4 * p.Z_ww * f_net)) / (2 * p.Z_ww)
    states, _ = sim.rollout(np.zeros((1, 6)), np.full((300, 1, 4), f_each))
    assert states[-1, 0, 3] == pytest.approx(w_exact, rel=1e-9)


def test_zero_thrust_sinks_with_net_weight() -> None:
    p = OdinParams()
    sim = Simulator(odin(), dt=DT)
    states, _ = sim.rollout(np.zeros((1, 6)), np.zeros((300, 1, 4)))
    w_exact = (-p.Z_w + math.sqrt(p.Z_w**2 + 4 * p.Z_ww * (p.W - p.B))) / (2 * p.Z_ww)
    # time constant (m + Z_wdot) / Z_w = 1.9 s: after 30 s within exp(-16) of steady state
    assert states[-1, 0, 3] == pytest.approx(w_exact, rel=1e-6)
    assert states[-1, 0, 0] > 0  # depth grows: it sinks


def test_saturation_and_faults() -> None:
    v = odin()
    faults = [ThrusterFault(4, efficiency=0.5, onset_s=0.25), ThrusterFault(2, kind="dead")]
    sim = Simulator(v, dt=DT, faults=faults)
    cmd = np.array([[100.0, 20.0, -30.0, 40.0]])
    before = sim.step(np.zeros((1, 6)), cmd, t=0.2)
    np.testing.assert_allclose(before.thrust_command_n, [[60.0, 20.0, -30.0, 40.0]])
    np.testing.assert_allclose(before.thrust_applied_n, [[60.0, 0.0, -30.0, 40.0]])
    after = sim.step(np.zeros((1, 6)), cmd, t=0.3)
    np.testing.assert_allclose(after.thrust_applied_n, [[60.0, 0.0, -30.0, 20.0]])
    stuck = Simulator(v, faults=[ThrusterFault(1, kind="stuck", stuck_thrust_n=7.0)])
    res = stuck.step(np.zeros((1, 6)), cmd)
    assert res.thrust_applied_n[0, 0] == 7.0


def test_thruster_lag_is_first_order() -> None:
    lag = 0.3
    sim = Simulator(odin(), dt=DT, thruster_lag_s=lag)
    f = np.zeros((1, 4))
    cmd = np.full((1, 4), 10.0)
    x = np.zeros((1, 6))
    for k in range(5):
        res = sim.step(x, cmd, t=k * DT, thrust_state_n=f)
        x, f = res.state, res.thrust_state_n
    expected = 10.0 * (1 - math.exp(-5 * DT / lag))
    np.testing.assert_allclose(f, expected, rtol=1e-6)


def test_thruster_lag_below_half_a_substep_is_refused() -> None:
    """RK4 diverges on the lag once h / lag > 2.79: a lag in (0, h / 2) is refused (h = dt /
    substeps, 1/120 s by default), h / 2 itself stays bounded and settles on the command."""
    h = DT / 12
    with pytest.raises(ValueError, match=r"thruster_lag_s = 0\.001 s is below half the RK4 sub-step "
                       r"\(0\.00833333 s = dt 0\.1 s / 12 substeps\); "
                       r"allowed: 0 \(no lag\) or >= 0\.00416667 s"):
        Simulator(odin(), dt=DT, thruster_lag_s=0.001)
    assert Simulator(odin(), dt=DT, substeps=100, thruster_lag_s=0.001).thruster_lag_s == 0.001
    sim = Simulator(odin(), dt=DT, thruster_lag_s=h / 2)
    assert sim.substep_s == pytest.approx(h)
    with pytest.raises(ValueError, match=r"thruster_lag_s = 1e-05 s .* allowed: 0 \(no lag\)"):
        sim.set_conditions(thruster_lag_s=1e-5)
    assert sim.thruster_lag_s == h / 2  # the refused value is not kept
    with pytest.raises(ValueError, match="thruster_lag_s must be >= 0"):
        sim.set_conditions(thruster_lag_s=-0.1)
    x, f = np.zeros((1, 6)), np.zeros((1, 4))
    for k in range(30):  # +/-60 N, the full range, switched every step
        cmd = np.full((1, 4), 60.0 if k % 2 == 0 else -60.0)
        res = sim.step(x, cmd, t=k * DT, thrust_state_n=f, step_index=k)
        x, f = res.state, res.thrust_state_n
        np.testing.assert_allclose(f, cmd, atol=1e-3)  # 12 sub-steps of RK4's factor 1/3
    sim.set_conditions(thruster_lag_s=0.0)
    assert sim.thruster_lag_s == 0.0


def test_non_finite_state_names_vehicle_state_and_step() -> None:
    sim = Simulator(odin())
    x = np.zeros((3, 6))
    x[2, 4] = np.nan
    with pytest.raises(SimulationError,
                       match=r"step 17 \(t = 0 s\) of vehicle model 'odin' \(batch row 2\): p = nan"):
        sim.step(x, np.zeros((3, 4)), step_index=17)
    with pytest.raises(SimulationError, match=r"batch row 1\): F3"):
        bad = np.zeros((3, 4))
        bad[1, 2] = np.inf
        sim.step(np.zeros((3, 6)), bad)


def test_state_that_overflows_names_the_inputs_of_the_step() -> None:
    sim = Simulator(odin())
    x = np.zeros((1, 6))
    x[0, 0] = x[0, 3] = 1e300
    with pytest.raises(SimulationError, match=r"after step 4 \(t = 0.4 s\).*inputs of the step: "
                       r"state \[z=1e\+300.*thrust command \[F1=0"):
        sim.step(x, np.zeros((1, 4)), t=0.4, step_index=4)


def test_non_finite_parameter_is_rejected() -> None:
    with pytest.raises(ValueError, match=r"params\[0\] is not finite"):
        odin(OdinParams(m=float("nan")))


def test_inputs_are_not_mutated() -> None:
    sim = Simulator(odin(), current="paper-task1")
    x = np.array([[1.0, 0.1, -0.1, 0.0, 0.0, 0.0]])
    cmd = np.array([[100.0, 0.0, 0.0, 0.0]])
    x_copy, cmd_copy = x.copy(), cmd.copy()
    sim.step(x, cmd)
    np.testing.assert_array_equal(x, x_copy)
    np.testing.assert_array_equal(cmd, cmd_copy)


def test_bad_shapes_and_settings() -> None:
    sim = Simulator(odin())
    with pytest.raises(ValueError, match=r"state must have shape \(N, 6\)"):
        sim.step(np.zeros((1, 5)), np.zeros((1, 4)))
    with pytest.raises(ValueError, match="thrust_cmd_n must have shape"):
        sim.step(np.zeros((1, 6)), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="dt must be"):
        Simulator(odin(), dt=0.0)
    with pytest.raises(ValueError, match=r"thrusters 1\.\.4"):
        Simulator(odin(), faults=[ThrusterFault(5, 0.5)])


# -- the compiled step: the numpy laws, out=, threads ---------------------------------------------
def test_kernel_saturation_and_faults_equal_the_thruster_laws() -> None:
    """The kernel's clip and fault gain/offset/onset give what thrusters.saturate/FaultModel give."""
    from uuvrl.thrusters import FaultModel, saturate

    v = odin()
    faults = [ThrusterFault(1, kind="stuck", stuck_thrust_n=-3.0, onset_s=0.4),
              ThrusterFault(3, efficiency=0.3, onset_s=1.0), ThrusterFault(4, kind="dead")]
    sim = Simulator(v, faults=faults)
    rng = np.random.default_rng(3)
    cmd = rng.uniform(-120.0, 120.0, size=(50, 4))
    t = rng.uniform(0.0, 2.0, size=50)
    res = sim.step(np.zeros((50, 6)), cmd, t)
    sat = saturate(cmd, v.thrust_limit_n)
    np.testing.assert_array_equal(res.thrust_command_n, sat)
    np.testing.assert_array_equal(res.thrust_applied_n, FaultModel(faults, 4).apply(sat, t))


def test_out_buffers_are_written_and_fresh_results_are_not_reused() -> None:
    sim = Simulator(odin(), current="paper-task1")
    rng = np.random.default_rng(4)
    x = rng.uniform(-0.5, 0.5, size=(3, 6))
    cmd = rng.uniform(-60.0, 60.0, size=(3, 4))
    fresh = sim.step(x, cmd, 1.5)
    out = sim.new_result(3)
    assert sim.step(x, cmd, 1.5, out=out) is out
    for name in ("state", "thrust_command_n", "thrust_applied_n", "thrust_state_n"):
        np.testing.assert_array_equal(getattr(out, name), getattr(fresh, name), err_msg=name)
    kept = fresh.state.copy()
    sim.step(np.zeros((3, 6)), np.zeros((3, 4)), 0.0)  # a later call leaves earlier results alone
    np.testing.assert_array_equal(fresh.state, kept)
    bad = type(out)(np.zeros((3, 5)), out.thrust_command_n, out.thrust_applied_n, out.thrust_state_n)
    with pytest.raises(ValueError, match=r"out\.state must be .* shape \(3, 6\)"):
        sim.step(x, cmd, out=bad)


def test_non_finite_after_the_step_is_reported() -> None:
    x = np.zeros((2, 6))
    x[1, 3] = 1e200  # w |w| overflows in the heave damping
    with pytest.raises(SimulationError, match=r"non-finite state after step 3 .*\(batch row 1\): "):
        Simulator(odin()).step(x, np.zeros((2, 4)), step_index=3)


def test_thread_settings_give_identical_results_and_restore_numba(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import numba

    rng = np.random.default_rng(5)
    x = rng.uniform(-0.5, 0.5, size=(300, 6))
    cmd = rng.uniform(-60.0, 60.0, size=(300, 4))
    before = numba.get_num_threads()
    results = [Simulator(odin(), threads=k).step(x, cmd).state for k in (1, numba.config.NUMBA_NUM_THREADS)]
    auto = Simulator(odin())
    assert auto.threads is None and auto.threads_for(1) == 1
    results += [auto.step(x, cmd).state for _ in range(3)]
    for other in results[1:]:
        np.testing.assert_array_equal(other, results[0])
    assert numba.get_num_threads() == before
    monkeypatch.setenv("UUVRL_SIM_THREADS", "1")
    assert Simulator(odin()).threads == 1
    assert Simulator(odin(), threads="auto").threads is None  # the argument wins
    monkeypatch.setenv("UUVRL_SIM_THREADS", "many")
    with pytest.raises(ValueError, match=r"UUVRL_SIM_THREADS must be an integer >= 1 or 'auto', got 'many'"):
        Simulator(odin())
    with pytest.raises(ValueError, match=r"threads must be an integer >= 1"):
        Simulator(odin(), threads=0)


def test_thread_chooser_follows_the_faster_setting_and_probes_the_other() -> None:
    from uuvrl.simulator import _ThreadChooser

    ch = _ThreadChooser()
    assert ch.pick() == 0  # Numba's setting first, then one thread, then the faster
    ch.record(0, 5e-3)
    assert ch.pick() == 1
    ch.record(1, 2e-3)

    def run(calls: int, seconds: dict[int, float]) -> list[int]:
        picks = []
        for _ in range(calls):
            k = ch.pick()
            ch.record(k, seconds[k])
            picks.append(k)
        return picks

    picks = run(3 * ch.PROBE, {0: 5e-3, 1: 2e-3})
    probes = [i for i, k in enumerate(picks) if k == 0]
    assert len(probes) == 2 and probes[1] - probes[0] == 2 * ch.PROBE  # a losing probe backs off
    picks = run(8 * ch.PROBE, {0: 1e-3, 1: 2e-3})  # the machine got idle: two threads win
    assert picks[-2 * ch.PROBE:].count(0) >= 2 * ch.PROBE - 1  # (one probe of one thread at most)


def test_kernel_module_falls_back_when_the_cache_is_not_writable(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from uuvrl import simulator
    from uuvrl.vehicles.rigid_body import rigid_body_deriv

    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    monkeypatch.setenv("UUVRL_CACHE_DIR", str(blocked))
    monkeypatch.setattr(simulator, "_KERNELS", {})
    parallel, serial = simulator.rk4_kernel(rigid_body_deriv)
    assert callable(parallel) and callable(serial)
    assert "uuvrl-kernels-" in parallel.py_func.__code__.co_filename

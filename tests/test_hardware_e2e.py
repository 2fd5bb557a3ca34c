"""End-to-end and fault tests: ``deploy`` flies the ``sitl`` twin on loopback (simulated clock)."""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numba
import numpy as np
import pytest

from uuvrl.controllers.base import batch_info
from uuvrl.hardware.deploy import (
    ControllerAdapter,
    DeployConfig,
    DeployError,
    Deployment,
    deploy_controller,
)
from uuvrl.hardware.logplot import plot_log, read_log
from uuvrl.hardware.mavlink_link import (
    ImpairedTransport,
    MavLink,
    MavutilTransport,
    SimClock,
    WallClock,
    loopback_pair,
)
from uuvrl.hardware.safety import NEUTRAL_US, SafetyLimits
from uuvrl.hardware.sitl import SitlTwin, TwinConfig
from uuvrl.vehicles import get_vehicle

numba.set_num_threads(1)  # one vehicle: threads only add latency on a shared machine
VEH = get_vehicle("bluerov2-heavy")
PASSTHROUGH = {f"SERVO{n}_FUNCTION": 58.0 + n for n in range(1, 9)}  # RCIN9..RCIN16
START = [0.3, 0.25, -0.25, 0.0, 0.0, 0.0]
TARGET = (1.5, 0.0, 0.0)


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def pid(rate_hz: float) -> ControllerAdapter:
    return deploy_controller("pid", VEH, "depth-attitude", 1.0 / rate_hz)


class NaNAfter:
    """A controller that returns NaN from cycle ``k`` on (wraps another)."""

    def __init__(self, inner: object, k: int) -> None:
        self.inner, self.k, self.n = inner, k, 0
        self.dt = inner.dt  # type: ignore[attr-defined]

    def reset(self, n_envs: int) -> None:
        self.inner.reset(n_envs)  # type: ignore[attr-defined]

    def act(self, obs, info):  # type: ignore[no-untyped-def]
        self.n += 1
        a = self.inner.act(obs, info)  # type: ignore[attr-defined]
        return np.full_like(a, np.nan) if self.n > self.k else a


def rig(controller: ControllerAdapter, udp: bool = False, twin_params: dict | None = None,
        impair: dict | None = None, log: Path | None = None, twin_key: bytes | None = None,
        deploy_key: bytes | None = None, **cfg_kw: object):
    """(deployment, twin, clock) wired on in-memory or UDP loopback with a simulated clock."""
    clock = SimClock()
    if udp:
        port = free_port()
        deploy_end = MavutilTransport(f"udpin:127.0.0.1:{port}")
        twin_end = MavutilTransport(f"udpout:127.0.0.1:{port}")
    else:
        twin_end, deploy_end = loopback_pair()
    if impair is not None:
        deploy_end = ImpairedTransport(deploy_end, clock, **impair)
    params = {**PASSTHROUGH, **(twin_params or {})}
    twin = SitlTwin(MavLink(twin_end, 1, 1, signing_key=twin_key),
                    TwinConfig(initial_state=START, params=params))
    clock.add_callback(twin.advance_to)
    kw = {"target": TARGET, "arm": True, "rate_hz": 20.0, "duration_s": 30.0, **cfg_kw}
    dep = Deployment(MavLink(deploy_end, 255, 190, accept_systems=[1], signing_key=deploy_key),
                     controller, VEH, clock, DeployConfig(**kw), log)  # type: ignore[arg-type]
    return dep, twin, clock


def settled_errors(twin: SitlTwin, last_s: float = 5.0) -> np.ndarray:
    """Mean |error| of z, phi, theta over the twin's last ``last_s`` seconds (its own state)."""
    t = np.array([h[0] for h in twin.history])
    x = np.array([h[1] for h in twin.history])
    sel = t >= t[-1] - last_s
    idx = [VEH.state_index(n) for n in ("z", "phi", "theta")]
    return np.abs(x[sel][:, idx] - np.asarray(TARGET)).mean(axis=0)


def test_pid_flies_the_twin_to_the_target_and_cleans_up(tmp_path: Path) -> None:
    log = tmp_path / "pid.csv"
    dep, twin, _ = rig(pid(20.0), log=log, twin_params={f"SERVO{n}_FUNCTION": 32.0 + n for n in range(1, 9)},
                       configure_outputs=True)
    res = dep.run()
    assert res.stop_reason == "duration reached" and res.cycles == 600 and res.neutral_cycles == 0
    err = settled_errors(twin)
    print(f"pid settled |error| z, phi, theta: {err}")
    assert err[0] < 0.08 and err[1] < 0.05 and err[2] < 0.05, err
    # shutdown: disarmed, outputs neutral, SERVOn_FUNCTION and RC_OVERRIDE_TIME restored
    assert not twin.armed
    twin.advance_to(twin.t + 0.1)
    np.testing.assert_array_equal(twin.pwm_us, NEUTRAL_US)
    assert twin.params["SERVO5_FUNCTION"] == 37.0 and twin.params["RC_OVERRIDE_TIME"] == 3.0
    rows = read_log(log)
    assert len(rows["t_s"]) == 600 and np.isfinite(np.asarray(rows["obs_z_err"])).all()
    pwm = np.column_stack([rows[f"pwm_us_{n}"] for n in range(1, 9)])
    assert pwm.min() >= 1100 and pwm.max() <= 1900 and np.all(pwm[:, :4] == NEUTRAL_US)
    png = plot_log(log, tmp_path / "fig.png")
    assert png.stat().st_size > 10_000


def test_pid_over_udp_loopback_with_pymavlink() -> None:
    dep, twin, _ = rig(pid(20.0), udp=True, duration_s=12.0)
    try:
        res = dep.run()
    finally:
        dep.link.close()
        twin.link.close()
    assert res.cycles == 240 and res.neutral_cycles == 0
    z = twin.task_state[0]
    assert abs(z - TARGET[0]) < 0.15 and np.abs(twin.task_state[1:3]).max() < 0.1


def test_telemetry_blackout_goes_neutral_within_one_cycle() -> None:
    dep, twin, clock = rig(pid(20.0), impair={"drop_fraction": 0.0}, duration_s=None, max_cycles=10**6)
    dep.controller.reset()
    dep.connect()
    dep.t_start = clock.now()
    for k in range(100):
        clock.sleep_until(dep.t_start + k * dep.period_s)
        dep.cycle()
    assert np.abs(dep.last_pwm_us - NEUTRAL_US).max() > 5  # flying
    dep.link.transport.blackout = True  # type: ignore[attr-defined]
    t_cut = clock.now()
    stale = dep.config.limits.stale_telemetry_s
    cycles_to_neutral = None
    for k in range(100, 140):
        clock.sleep_until(dep.t_start + k * dep.period_s)
        dep.cycle()
        if np.all(dep.last_pwm_us == NEUTRAL_US):
            cycles_to_neutral = (clock.now() - t_cut - stale) / dep.period_s
            break
    assert cycles_to_neutral is not None and cycles_to_neutral <= 1.0 + 1e-9
    assert any("telemetry" in a for a in dep.alarm_counts)
    twin.advance_to(clock.now() + 0.02)
    np.testing.assert_array_equal(twin.pwm_us, NEUTRAL_US)  # the twin got the neutral command
    # no heartbeat either: the loop stops once heartbeat_timeout_s has passed
    for k in range(140, 200):
        clock.sleep_until(dep.t_start + k * dep.period_s)
        if not dep.cycle():
            break
    assert dep.stop_reason.startswith("heartbeat lost")
    hb_age = clock.now() - dep.t_heartbeat
    timeout = dep.config.limits.heartbeat_timeout_s
    assert timeout < hb_age <= timeout + dep.period_s + 1e-9
    dep.shutdown()


def test_nan_controller_output_sends_neutral() -> None:
    base = pid(20.0)
    ctrl = ControllerAdapter(NaNAfter(base.controller, 40), base.thrusters, base.limit_n, 8)
    dep, twin, _ = rig(ctrl, duration_s=3.0)
    res = dep.run()
    assert res.neutral_cycles == 60 - 40
    assert any("non-finite" in a for a in res.alarms)
    t = np.array([h[0] for h in twin.history]) - dep.t_start
    pwm_hist = np.array([h[2] for h in twin.history])
    assert np.abs(pwm_hist[(t > 0.2) & (t < 2.0)] - NEUTRAL_US).max() > 5
    # cycle 41 (t = 2.0 s) computes NaN: neutral reaches the twin in that same cycle
    np.testing.assert_array_equal(pwm_hist[t > 2.0 + 0.011], NEUTRAL_US)


def test_exception_in_controller_gives_neutral_then_disarm() -> None:
    class Boom(NaNAfter):
        def act(self, obs, info):  # type: ignore[no-untyped-def]
            self.n += 1
            if self.n > 20:
                raise RuntimeError("boom")
            return self.inner.act(obs, info)  # type: ignore[attr-defined]

    base = pid(20.0)
    dep, twin, _ = rig(ControllerAdapter(Boom(base.controller, 0), base.thrusters, base.limit_n, 8),
                       duration_s=3.0)
    with pytest.raises(RuntimeError, match="boom"):
        dep.run()
    assert "boom" in dep.stop_reason and not twin.armed
    twin.advance_to(twin.t + 0.05)
    np.testing.assert_array_equal(twin.pwm_us, NEUTRAL_US)


def test_malformed_foreign_and_unsigned_packets_are_ignored_and_counted() -> None:
    key = bytes(range(32))
    dep, twin, clock = rig(pid(20.0), twin_key=key, deploy_key=key, duration_s=2.0)
    intruder_end = twin.link.transport  # inject on the twin's side of the pipe
    intruder = MavLink(intruder_end, 7, 1)  # another system id, unsigned
    stranger = MavLink(intruder_end, 1, 1)  # the vehicle's id, but unsigned

    def inject(t: float) -> None:
        if int(t * 1000) % 100 == 0:
            intruder_end.send(b"\xfd\x09\x00\x00garbage-not-mavlink")
            intruder.send(intruder.mav.heartbeat_encode(12, 3, 0, 0, 4))
            stranger.send(stranger.mav.attitude_encode(0, 3.0, 3.0, 3.0, 0, 0, 0))

    clock.add_callback(inject)
    res = dep.run()
    c = dep.link.counters
    assert c.malformed > 0 and c.unsigned_rejected > 0 and c.received > 100
    assert res.neutral_cycles == 0  # the signed telemetry kept flowing; the fake attitude never got in
    assert np.all(np.abs(np.array([h[1][3] for h in twin.history])) < 1.0)
    # the twin ignores overrides from a system that is not SYSID_MYGCS
    rogue = MavLink(dep.link.transport, 42, 1, signing_key=key)
    before = twin.counters.override_wrong_sender
    rogue.send(rogue.mav.rc_channels_override_encode(1, 1, *([1900] * 8 + [1900] * 10)))
    twin.advance_to(twin.t + 0.02)
    assert twin.counters.override_wrong_sender == before + 1
    np.testing.assert_array_equal(twin.pwm_us, NEUTRAL_US)


def test_refuses_to_fly_a_vehicle_it_was_not_allowed_to_change() -> None:
    dep, _twin, _ = rig(pid(20.0), twin_params={"SERVO5_FUNCTION": 37.0}, duration_s=1.0)
    with pytest.raises(DeployError, match="SERVO5_FUNCTION = 63"):
        dep.run()
    dep2, twin2, _ = rig(pid(20.0), arm=False, duration_s=1.0)
    with pytest.raises(DeployError, match="--arm"):
        dep2.run()
    assert not twin2.armed


def test_dry_run_sends_no_command(tmp_path: Path) -> None:
    dep, twin, _ = rig(pid(20.0), dry_run=True, arm=False, duration_s=2.0, log=tmp_path / "dry.csv")
    res = dep.run()
    assert res.cycles == 40 and twin.counters.overrides == 0 and not twin.armed
    rows = read_log(tmp_path / "dry.csv")
    assert np.abs(np.asarray(rows["thrust_n_5"])).max() > 0  # it computed and logged commands


@pytest.mark.slow  # real time, real UDP and a second process: needs a machine that is not saturated
def test_killed_deploy_process_hits_the_override_timeout(tmp_path: Path) -> None:
    """kill -9 of ``uuvrl deploy``: the twin holds the last command until RC_OVERRIDE_TIME, then
    neutral (what ArduSub does with RC_OVERRIDE_TIME set; docs/deploy.md)."""
    port = free_port()
    clock = WallClock()
    link = MavLink(MavutilTransport(f"udpout:127.0.0.1:{port}"), 1, 1)
    twin = SitlTwin(link, TwinConfig(initial_state=[0.2, 0, 0, 0, 0, 0], physics_dt_s=0.02,
                                     params={"RC_OVERRIDE_TIME": 0.5, **PASSTHROUGH}), t0=clock.now())
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "NUMBA_NUM_THREADS": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "uuvrl", "deploy", "--controller", "pid", "--target", "2.0,0,0",
         "--connection", f"udpin:127.0.0.1:{port}", "--arm", "--rate", "10", "--duration", "60"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        t_end = clock.now() + 40.0
        while clock.now() < t_end and twin.counters.overrides < 20:
            twin.serve(clock, 0.2)
        assert twin.counters.overrides >= 20, proc.stdout.read1().decode() if proc.stdout else ""
        assert twin.armed and np.abs(twin.pwm_us - NEUTRAL_US).max() > 5
        proc.kill()
        proc.wait(10)
        t_kill = clock.now()
        held, went_neutral = [], None
        while clock.now() - t_kill < 2.0:
            twin.serve(clock, 0.02)
            if np.all(twin.pwm_us == NEUTRAL_US):
                went_neutral = clock.now() - t_kill
                break
            held.append(clock.now() - t_kill)
        assert went_neutral is not None and 0.3 < went_neutral < 0.8, (went_neutral, held[-1:])
        assert twin.counters.override_timeouts >= 1
    finally:
        with contextlib.suppress(Exception):
            proc.kill()
        link.close()


TELEMETRY_IDS = frozenset({30, 33, 74, 137})  # ATTITUDE, GLOBAL_POSITION_INT, VFR_HUD, SCALED_PRESSURE2


def is_telemetry(data: bytes) -> bool:
    """Whether a MAVLink 2 datagram carries one of the telemetry streams (message id, bytes 7-9)."""
    return len(data) > 10 and data[0] == 0xFD and int.from_bytes(data[7:10], "little") in TELEMETRY_IDS


@pytest.mark.slow
def test_soak_50hz_with_dropped_and_delayed_telemetry() -> None:
    """Four simulated minutes at 50 Hz, 20 % of telemetry dropped and the rest up to 40 ms late."""
    lim = SafetyLimits(max_thrust_n=35.0, pwm_min_us=1200.0, pwm_max_us=1800.0)
    dep, twin, _ = rig(pid(50.0), impair={"drop_fraction": 0.2, "delay_s": (0.0, 0.04), "seed": 3,
                               "drop_filter": is_telemetry},
                       rate_hz=50.0, duration_s=240.0, limits=lim)
    t0 = time.perf_counter()
    res = dep.run()
    wall = time.perf_counter() - t0
    pwm = np.array([h[2] for h in twin.history])
    assert res.cycles == 12_000 and res.stop_reason == "duration reached"
    assert pwm.min() >= 1200.0 and pwm.max() <= 1800.0
    err = settled_errors(twin, 60.0)
    assert err[0] < 0.1 and err[1] < 0.06 and err[2] < 0.06, err
    print(f"soak: {res.cycles} cycles in {wall:.1f} s wall; neutral {res.neutral_cycles}; compute p99 "
          f"{res.compute_p99_ms:.2f} ms; jitter p99 {res.jitter_p99_ms:.3f} ms (simulated clock); "
          f"dropped {dep.link.transport.dropped}")  # type: ignore[attr-defined]


# -- a trained policy: behaviour-clone the PID with uuvrl's learning code, export, deploy --------
DT = 0.05
ENV_OPTIONS = {"dt": DT, "max_steps": 200, "early_termination": False,
               "task_params": {"start_angle_range_rad": (-0.3, 0.3), "start_depth_range_m": (0.0, 2.0),
                               "target_depth_range_m": (0.5, 2.5), "target_angle_range_rad": (-0.1, 0.1)}}


def clone_pid(run_dir: Path, episodes: int = 24, updates: int = 1500, seed: int = 0) -> Path:
    """Record the (newton-reading) PID on the BlueROV2 env and fit a small actor to it."""
    torch = pytest.importorskip("torch")
    from uuvrl.learning.bc import BehaviourCloning
    from uuvrl.learning.export import export_onnx, policy_metadata, write_policy_json
    from uuvrl.learning.networks import Actor

    env = gym.make("uuvrl/BlueROV2DepthAttitude-v0", **ENV_OPTIONS)
    u = env.unwrapped
    expert = deploy_controller("pid", VEH, "depth-attitude", DT).controller
    obs_l, act_l = [], []
    for ep in range(episodes):
        obs, info = env.reset(seed=seed + ep)
        expert.reset(1)
        for _ in range(200):
            a = expert.act(obs[None], batch_info(info))[0]
            obs_l.append(obs)
            act_l.append(a)
            obs, _, term, trunc, info = env.step(a)
            if term or trunc:
                break
    obs_t = torch.as_tensor(np.array(obs_l), dtype=torch.float32)
    act_t = torch.as_tensor(np.array(act_l), dtype=torch.float32)
    torch.manual_seed(seed)
    actor = Actor(obs_t.shape[1], act_t.shape[1], (64, 64))
    bc = BehaviourCloning(actor, lr=3e-3, l2_coef=0.0, batch_size=256, fused=False)
    gen = torch.Generator().manual_seed(seed)
    for _ in range(updates):
        idx = torch.randint(0, obs_t.shape[0], (256,), generator=gen)
        bc.update(obs_t[idx], act_t[idx])
    run_dir.mkdir(parents=True, exist_ok=True)
    limit = [float(v) for v in u.engine.action_limit_n]
    export_onnx(actor, limit, run_dir / "actor.onnx")
    meta = policy_metadata(
        observation_names=u.engine.observation_names,
        thruster_names=[VEH.thruster_names[i] for i in u.actuated_thrusters], thrust_limit_n=limit,
        dt=DT, task="depth-attitude", env_id="uuvrl/BlueROV2DepthAttitude-v0",
        env_options={k: v for k, v in ENV_OPTIONS.items() if k != "task_params"}, algorithm="bc",
        extra={"observation_set": u.engine.observation, "vehicle": VEH.name,
               "actuated_thrusters": [int(i) + 1 for i in u.actuated_thrusters]})
    write_policy_json(meta, run_dir / "policy.json")
    return run_dir


def test_bc_policy_exported_to_onnx_flies_the_twin(tmp_path: Path) -> None:
    run = clone_pid(tmp_path / "run")
    ctrl = deploy_controller(str(run), VEH, "depth-attitude", DT)
    assert type(ctrl.controller).__name__ == "OnnxPolicy"
    assert list(ctrl.thrusters) == [4, 5, 6, 7]
    dep, twin, _ = rig(ctrl, duration_s=30.0)
    res = dep.run()
    assert res.cycles == 600 and res.neutral_cycles == 0
    err = settled_errors(twin)
    start_err = np.abs(np.asarray(START[:3]) - np.asarray(TARGET))
    print(f"bc policy settled |error| z, phi, theta: {err}")
    assert err[0] < 0.15 and err[1] < 0.08 and err[2] < 0.08, (err, start_err)
    # the same file also loads by its .onnx path
    by_file = deploy_controller(str(run / "actor.onnx"), VEH, "depth-attitude", DT)
    assert by_file.thrusters.tolist() == [4, 5, 6, 7]


def test_cli_sitl_plot_log_and_loopback_guard(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from uuvrl.cli import main

    port = free_port()
    log = tmp_path / "twin.csv"
    assert main(["sitl", "--connection", f"udpout:127.0.0.1:{port}", "--duration", "0.5",
                 "--initial", "1,0,0,0,0,0", "--physics-dt", "0.02", "--log", str(log)]) == 0
    lines = log.read_text().splitlines()
    assert lines[0].startswith("t,x,y,z") and len(lines) > 10
    assert main(["sitl", "--connection", "udpout:10.1.2.3:14550", "--duration", "0.1"]) == 2
    assert "not loopback" in capsys.readouterr().err
    dep_log = tmp_path / "dep.csv"
    dep, _, _ = rig(pid(20.0), duration_s=1.0, log=dep_log)
    dep.run()
    assert main(["plot-log", str(dep_log), "--out", str(tmp_path / "f.png")]) == 0
    assert (tmp_path / "f.png").stat().st_size > 10_000

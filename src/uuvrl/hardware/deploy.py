"""The deploy loop: a uuvrl controller flies an ArduSub vehicle (or the twin) over MAVLink.

:class:`Deployment` does, in order (``docs/deploy.md`` has the ArduSub set-up):

1. :meth:`~Deployment.connect`: waits (with a timeout) for the vehicle's heartbeat, asks for
   the telemetry streams at the loop rate, reads the parameters it relies on
   (``MOT_n_DIRECTION``, ``SERVOn_FUNCTION``, ``BARO2_GND_PRESS``, ``BARO_SPEC_GRAV``,
   ``RC_OVERRIDE_TIME``), waits for usable telemetry, checks that motor n is an RC pass-through of RC channel
   ``rc_channel_base + n - 1`` (or sets that, remembering the old values, with
   ``configure_outputs``), checks the mode, and arms only when ``arm`` is set;
2. :meth:`~Deployment.cycle`, at ``rate_hz``: telemetry -> state (:mod:`.telemetry`) -> the
   task's observation -> controller -> thrust (N) -> safety layer (:mod:`.safety`, T200 curve at
   the measured battery voltage) -> one ``RC_CHANNELS_OVERRIDE`` with a PWM per motor; a CSV row;
3. :meth:`~Deployment.shutdown` (always, also after Ctrl-C or any exception): neutral
   commands, disarm, parameters restored.

Neutral (1500 us on every motor) is sent in the same cycle whenever telemetry is missing or
stale, the controller's output is not finite, or anything raises; a lost heartbeat sends
neutral and stops the loop. ``dry_run`` computes and logs everything but sends no override,
sets no parameter and does not arm.
"""

from __future__ import annotations

import csv
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from uuvrl.envs import action_to_thrust, actuated_thrusters
from uuvrl.experiments.evaluation import load_controller
from uuvrl.hardware.mavlink_link import Clock, MavLink, mavlink, wait_for
from uuvrl.hardware.safety import NEUTRAL_US, SafetyLayer, SafetyLimits
from uuvrl.hardware.sitl import MODE_MANUAL, N_MOTORS, SERVO_FUNCTION_RCIN1
from uuvrl.hardware.telemetry import ObservationBuilder, Telemetry
from uuvrl.thrusters import T200Curve
from uuvrl.vehicles import Vehicle
from uuvrl.vehicles.bluerov2 import ARDUSUB_MOTOR_SIGN

FloatArray = NDArray[np.float64]
STREAMS: tuple[str, ...] = ("ATTITUDE", "SCALED_PRESSURE2", "GLOBAL_POSITION_INT", "VFR_HUD")
"""Streams asked for at the loop rate (``MAV_CMD_SET_MESSAGE_INTERVAL``)."""


class DeployError(RuntimeError):
    """The vehicle is not in a state the loop may fly (the message says what to change)."""


@dataclass(frozen=True)
class DeployConfig:
    """Settings of one deployment (``uuvrl deploy`` options)."""

    target: tuple[float, float, float] = (1.0, 0.0, 0.0)
    """Task 1 target [z (m), phi (rad), theta (rad)]."""
    task: str = "depth-attitude"
    rate_hz: float = 10.0
    """Control rate, Hz (the controller's dt is reported next to it)."""
    battery_volts: float = 16.0
    """Voltage for the T200 curve while no SYS_STATUS / BATTERY_STATUS voltage is fresh, V."""
    dry_run: bool = False
    arm: bool = False
    """Arm the vehicle if it is disarmed (otherwise a disarmed vehicle is an error)."""
    configure_outputs: bool = False
    """Set ``SERVOn_FUNCTION`` to the RC pass-through and ``RC_OVERRIDE_TIME``; restore at exit."""
    rc_channel_base: int = 9
    """Motor n is driven by RC channel ``rc_channel_base + n - 1`` (9: channels 9-16)."""
    rc_override_time_s: float = 0.5
    """``RC_OVERRIDE_TIME`` set with ``configure_outputs``: the vehicle drops stale commands, s."""
    required_mode: int | None = MODE_MANUAL
    """ArduSub custom mode the vehicle must be in (19 MANUAL); None: any."""
    vehicle_system: int = 1
    vehicle_component: int = 1
    gcs_system: int = 255
    """Our system id (ArduSub takes overrides only from ``SYSID_MYGCS``, default 255)."""
    gcs_component: int = 190
    heartbeat_wait_s: float = 10.0
    """How long to wait for the first vehicle heartbeat, s."""
    param_timeout_s: float = 1.0
    """Per-attempt wait for a PARAM_VALUE / COMMAND_ACK, s (3 attempts)."""
    limits: SafetyLimits = field(default_factory=SafetyLimits)
    depth_source: str = "auto"
    surface_pressure_hpa: float | None = None
    """Surface pressure for the external sensor, hPa (None: read ``BARO2_GND_PRESS``)."""
    max_cycles: int = 10**7
    duration_s: float | None = None
    """Stop after this long (None: only ``max_cycles``, a lost heartbeat or Ctrl-C end the loop)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate_hz) and 0 < self.rate_hz <= 200):
            raise ValueError(f"rate_hz must be in (0, 200], got {self.rate_hz!r}")
        if len(self.target) != 3 or not all(math.isfinite(v) for v in self.target):
            raise ValueError(f"target must be 3 finite numbers z,phi,theta, got {self.target!r}")
        if not 1 <= self.rc_channel_base <= 18 - N_MOTORS + 1:
            raise ValueError(
                f"rc_channel_base must be in 1..{18 - N_MOTORS + 1}, got {self.rc_channel_base!r}"
            )


class ControllerAdapter:
    """A :class:`~uuvrl.controllers.base.Controller` with its thruster map: actions (1, k) in
    [-1, 1] for 0-based thrusters ``thrusters`` scaled by ``limit_n`` (k,) -> thrust (n_thr,)."""

    def __init__(self, controller: Any, thrusters: Sequence[int] | NDArray[np.intp],
                 limit_n: Sequence[float] | FloatArray,
                 n_thrusters: int, observation: str | None = None, name: str = "") -> None:
        self.controller = controller
        self.thrusters = np.asarray(thrusters, dtype=np.intp)
        self.limit_n = np.asarray(limit_n, dtype=np.float64)
        self.n_thrusters = int(n_thrusters)
        self.observation = observation
        self.name = name or type(controller).__name__
        self.dt = float(getattr(controller, "dt", math.nan))

    def reset(self) -> None:
        self.controller.reset(1)

    def thrust_n(self, obs: FloatArray, info: Mapping[str, Any]) -> FloatArray:
        """Thrust (n_thr,) in N; NaN entries pass through for the safety layer to catch."""
        a = np.asarray(self.controller.act(obs, info), dtype=np.float64).reshape(-1)
        out = np.zeros(self.n_thrusters)
        if a.shape != self.thrusters.shape:
            return np.full(self.n_thrusters, np.nan)
        finite = np.isfinite(a)
        out[self.thrusters] = np.where(finite, action_to_thrust(np.where(finite, a, 0.0), self.limit_n),
                                       np.nan)
        return out


def deploy_controller(spec: str, vehicle: Vehicle, task: str, dt: float,
                      pid_reading: str = "newton") -> ControllerAdapter:
    """The ``uuvrl deploy --controller`` spec as a :class:`ControllerAdapter` for ``vehicle``:
    a named controller (``pid``: the paper's task PID at period ``dt``, s; ``lqr``, ``mpc``, ...:
    :mod:`uuvrl.controllers.registry`), ``FILE.onnx`` (with ``policy.json``
    beside it) or a run folder (``actor.onnx`` + ``policy.json``; onnxruntime, no torch).

    Policies are loaded by :func:`uuvrl.experiments.evaluation.load_controller` (the one loader,
    which also decides the observation set); this adds the vehicle's thruster map.

    The PID defaults to the ``newton`` reading here: on the BlueROV2 Heavy the ``normalized``
    reading (task 1's default on ODIN) limit-cycles in roll and pitch at 10-20 Hz
    (``docs/deploy.md``)."""
    loaded = load_controller(spec, backend="onnx")
    if loaded.controller is None or loaded.policy is None:
        from uuvrl.controllers.registry import build_controller, parse_spec

        act = actuated_thrusters(vehicle)
        entry, _ = parse_spec(spec)
        extra = {"reading": pid_reading} if entry.name == "pid" else {}
        ctrl = build_controller(spec, vehicle, dt, task, act.tolist(), None, **extra)
        return ControllerAdapter(ctrl, act, vehicle.thrust_limit_n[act], vehicle.n_thrusters, None,
                                 entry.name)
    if loaded.task != task:
        raise ValueError(f"policy {spec} was trained for task {loaded.task!r}, not {task!r}")
    policy = loaded.policy
    thrusters = policy.thruster_indices(vehicle.thruster_names)
    return ControllerAdapter(loaded.controller, thrusters, policy.thrust_limit_n, vehicle.n_thrusters,
                             loaded.observation, Path(spec).name)


@dataclass(frozen=True)
class DeployResult:
    """How a deployment ended."""

    cycles: int
    stop_reason: str
    neutral_cycles: int
    """Cycles that sent neutral because of a safety cause (stale telemetry, NaN, ...)."""
    alarms: dict[str, int]
    """Count of each alarm text."""
    period_s: float
    jitter_p50_ms: float
    """Median |actual - nominal| cycle start offset, ms."""
    jitter_p99_ms: float
    compute_p99_ms: float
    """99th percentile of the cycle's own compute time (telemetry to command), ms."""


class Deployment:
    """One controller on one vehicle link (see the module docstring)."""

    def __init__(self, link: MavLink, controller: ControllerAdapter, vehicle: Vehicle, clock: Clock,
                 config: DeployConfig, log_path: str | Path | None = None) -> None:
        self.link = link
        self.controller = controller
        self.vehicle = vehicle
        self.clock = clock
        self.config = cfg = config
        self.period_s = 1.0 / cfg.rate_hz
        self.telemetry = Telemetry(vehicle, cfg.depth_source,  # type: ignore[arg-type]
                                   cfg.surface_pressure_hpa)
        self.observer = ObservationBuilder(vehicle, cfg.task, controller.observation)
        self.goal = np.asarray(cfg.target, dtype=np.float64)
        self.curve = T200Curve()
        self.mot_direction = np.ones(N_MOTORS)
        self.safety = SafetyLayer(cfg.limits, ARDUSUB_MOTOR_SIGN * self.mot_direction, self.curve)
        self.log_path = None if log_path is None else Path(log_path)
        self._log_fh: IO[str] | None = None
        self._log: Any = None
        self.vehicle_mode: int | None = None
        self.vehicle_armed = False
        self.t_heartbeat = -math.inf
        self.t_gcs_heartbeat = -math.inf
        self.params: dict[str, float] = {}
        self._restore: dict[str, float] = {}
        self.we_armed = False
        self.cycles = 0
        self.neutral_cycles = 0
        self.alarm_counts: dict[str, int] = {}
        self.offsets_ms: list[float] = []
        self.compute_ms: list[float] = []
        self.last_pwm_us = np.full(N_MOTORS, NEUTRAL_US)
        self.stop_reason = ""
        self.t_start = math.nan

    # -- messages ------------------------------------------------------------------------------
    def on_message(self, m: Any) -> None:
        """Route one message from the vehicle: heartbeat state, parameters, telemetry."""
        now = self.clock.now()
        kind = m.get_type()
        if kind == "HEARTBEAT":
            if m.get_srcComponent() == self.config.vehicle_component and m.type == mavlink.MAV_TYPE_SUBMARINE:
                self.t_heartbeat = now
                self.vehicle_mode = int(m.custom_mode)
                self.vehicle_armed = bool(m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
        elif kind == "PARAM_VALUE":
            name = m.param_id.decode() if isinstance(m.param_id, bytes) else str(m.param_id)
            self.params[name.split("\x00")[0]] = float(m.param_value)
        else:
            self.telemetry.update(m, now)

    def drain(self, timeout_s: float = 0.0) -> None:
        for m in self.link.poll(timeout_s):
            self.on_message(m)

    def _send_gcs_heartbeat(self) -> None:
        now = self.clock.now()
        if now - self.t_gcs_heartbeat >= 1.0:
            self.t_gcs_heartbeat = now
            self.link.send(self.link.mav.heartbeat_encode(
                mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, mavlink.MAV_STATE_ACTIVE))

    def _wait(self, predicate: Any, timeout_s: float) -> Any:
        return wait_for(self.link, self.clock, predicate, timeout_s, self.on_message)

    def read_param(self, name: str) -> float | None:
        """A vehicle parameter by name (3 attempts of ``param_timeout_s``), None if unanswered."""
        cfg = self.config
        self.params.pop(name, None)
        for _ in range(3):
            self.link.send(self.link.mav.param_request_read_encode(
                cfg.vehicle_system, cfg.vehicle_component, name.encode(), -1))
            m = self._wait(lambda m: m.get_type() == "PARAM_VALUE" and name in self.params,
                           cfg.param_timeout_s)
            if m is not None or name in self.params:
                return self.params[name]
        return None

    def set_param(self, name: str, value: float) -> None:
        """Set a parameter and check the vehicle's echo (raises :class:`DeployError` if none)."""
        cfg = self.config
        for _ in range(3):
            self.params.pop(name, None)
            self.link.send(self.link.mav.param_set_encode(
                cfg.vehicle_system, cfg.vehicle_component, name.encode(), float(value),
                mavlink.MAV_PARAM_TYPE_REAL32))
            self._wait(lambda m: name in self.params, cfg.param_timeout_s)
            if name in self.params and abs(self.params[name] - value) < 1e-6:
                return
        raise DeployError(f"the vehicle did not confirm {name} = {value:g}")

    def command_long(self, command: int, *params: float) -> int | None:
        """Send a COMMAND_LONG and return the ACK's result (None if unanswered)."""
        cfg = self.config
        p = [*params, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0][:7]
        for attempt in range(3):
            self.link.send(self.link.mav.command_long_encode(
                cfg.vehicle_system, cfg.vehicle_component, command, attempt, *p))
            ack = self._wait(lambda m: m.get_type() == "COMMAND_ACK" and m.command == command,
                             cfg.param_timeout_s)
            if ack is not None:
                return int(ack.result)
        return None

    # -- phases --------------------------------------------------------------------------------
    def connect(self) -> None:
        """Heartbeat, streams, parameters, output check, mode and arming (see module docstring)."""
        cfg = self.config
        self._send_gcs_heartbeat()
        hb = self._wait(lambda m: m.get_type() == "HEARTBEAT" and self.t_heartbeat > -math.inf,
                        cfg.heartbeat_wait_s)
        if hb is None:
            raise DeployError(
                f"no heartbeat from vehicle system {cfg.vehicle_system} within {cfg.heartbeat_wait_s:g} s"
            )
        for name in STREAMS:
            msg_id = getattr(mavlink, f"MAVLINK_MSG_ID_{name}")
            interval_us = max(1e6 / (2.0 * cfg.rate_hz), 1e4)  # twice the loop rate, at most 100 Hz
            self.link.send(self.link.mav.command_long_encode(
                cfg.vehicle_system, cfg.vehicle_component, mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                msg_id, interval_us, 0, 0, 0, 0, 0))
        directions = []
        for n in range(1, N_MOTORS + 1):
            v = self.read_param(f"MOT_{n}_DIRECTION")
            if v is None and not cfg.dry_run:
                raise DeployError(f"cannot read MOT_{n}_DIRECTION from the vehicle")
            directions.append(1.0 if v is None or v >= 0 else -1.0)
        self.mot_direction = np.array(directions)
        self.safety = SafetyLayer(cfg.limits, ARDUSUB_MOTOR_SIGN * self.mot_direction, self.curve)
        if self.telemetry.surface_pressure_hpa is None:
            gnd = self.read_param("BARO2_GND_PRESS")
            if gnd is not None and gnd > 0:
                self.telemetry.surface_pressure_hpa = gnd / 100.0
            sg = self.read_param("BARO_SPEC_GRAV")
            if sg is not None and sg > 0:
                self.telemetry.specific_gravity = sg
        self._check_outputs()
        self._wait(lambda m: self.telemetry.snapshot(self.clock.now(), cfg.limits.stale_telemetry_s).ok,
                   cfg.heartbeat_wait_s)
        snap = self.telemetry.snapshot(self.clock.now(), cfg.limits.stale_telemetry_s)
        if not snap.ok:
            raise DeployError(f"no usable telemetry within {cfg.heartbeat_wait_s:g} s: {snap.reason}")
        if cfg.required_mode is not None and self.vehicle_mode != cfg.required_mode:
            raise DeployError(f"vehicle is in mode {self.vehicle_mode}, the loop needs mode "
                              f"{cfg.required_mode} (MANUAL); switch it first")
        if not self.vehicle_armed and not cfg.dry_run:
            if not cfg.arm:
                raise DeployError("vehicle is disarmed; arm it or pass --arm")
            result = self.command_long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1.0)
            if result != mavlink.MAV_RESULT_ACCEPTED:
                raise DeployError(f"arming was refused (COMMAND_ACK result {result})")
            self.we_armed = True
            # ArduSub reports the armed state in its 1 Hz heartbeat: allow a few of them
            self._wait(lambda m: self.vehicle_armed, max(3.0, cfg.param_timeout_s))
            if not self.vehicle_armed:
                raise DeployError("arming was accepted but no heartbeat within 3 s says armed")

    def _check_outputs(self) -> None:
        cfg = self.config
        wrong: list[tuple[str, float, float]] = []
        for n in range(1, N_MOTORS + 1):
            want = SERVO_FUNCTION_RCIN1 + cfg.rc_channel_base + n - 2
            have = self.read_param(f"SERVO{n}_FUNCTION")
            if have is None and not cfg.dry_run:
                raise DeployError(f"cannot read SERVO{n}_FUNCTION from the vehicle")
            if have is not None and int(have) != want:
                wrong.append((f"SERVO{n}_FUNCTION", have, float(want)))
        if cfg.dry_run:
            return
        if cfg.configure_outputs:
            old = self.read_param("RC_OVERRIDE_TIME")
            if old is not None:
                self._restore["RC_OVERRIDE_TIME"] = old
                self.set_param("RC_OVERRIDE_TIME", cfg.rc_override_time_s)
            for name, old_value, new_value in wrong:
                self._restore[name] = old_value
                self.set_param(name, new_value)
        elif wrong:
            text = ", ".join(f"{n} = {w:g} (is {h:g})" for n, h, w in wrong)
            raise DeployError(f"motor outputs are not RC pass-through: set {text}, "
                              "or pass --configure-outputs (docs/deploy.md)")

    def _send_pwm(self, pwm_us: FloatArray) -> None:
        """One RC_CHANNELS_OVERRIDE: motor n on channel base + n - 1, other channels ignored."""
        cfg = self.config
        chans: list[int] = [65535] * 8 + [0] * 10  # 1-8: UINT16_MAX = ignore; 9-18: 0 = ignore
        for n in range(N_MOTORS):
            chans[cfg.rc_channel_base - 1 + n] = int(np.rint(pwm_us[n]))
        self.last_pwm_us = np.asarray(pwm_us, dtype=np.float64).copy()
        if cfg.dry_run:
            return
        self.link.send(self.link.mav.rc_channels_override_encode(
            cfg.vehicle_system, cfg.vehicle_component, *chans))

    def cycle(self) -> bool:
        """One control cycle at the clock's now; False when the loop must stop."""
        t0_wall = time.perf_counter()
        cfg = self.config
        self.drain()
        now = self.clock.now()
        self._send_gcs_heartbeat()
        hb_age = now - self.t_heartbeat
        snap = self.telemetry.snapshot(now, cfg.limits.stale_telemetry_s)
        volts = snap.volts if math.isfinite(snap.volts) else cfg.battery_volts
        obs = np.full((1, len(self.observer.names)), np.nan)
        thrust = None
        status = "ok"
        if hb_age > cfg.limits.heartbeat_timeout_s:
            self.stop_reason = f"heartbeat lost ({hb_age:.2f} s)"
            pwm = self.safety.neutral(self.stop_reason)
            status = "heartbeat_lost"
        elif not snap.ok:
            pwm = self.safety.neutral(f"telemetry: {snap.reason}")
            status = "stale"
        else:
            obs, info = self.observer.build(snap.state, self.goal, now - self.t_start)
            thrust = self.controller.thrust_n(obs, info)
            pwm = self.safety.command(thrust, self.period_s, volts)
            if not np.all(np.isfinite(thrust)):
                status = "nonfinite"
        self._send_pwm(pwm)
        if status != "ok":
            self.neutral_cycles += 1
        for a in self.safety.alarms:
            key = a.split(" (")[0].split(" stale")[0]
            self.alarm_counts[key] = self.alarm_counts.get(key, 0) + 1
        compute_ms = (time.perf_counter() - t0_wall) * 1000.0
        self.compute_ms.append(compute_ms)
        self._log_row(now, status, snap, obs, thrust, pwm, volts, compute_ms)
        self.cycles += 1
        return status != "heartbeat_lost"

    def run(self) -> DeployResult:
        """connect, then cycles at ``rate_hz`` until a stop; shutdown always (neutral, disarm)."""
        cfg = self.config
        self.controller.reset()
        self._open_log()
        try:
            self.connect()
            self.t_start = self.clock.now()
            end = math.inf if cfg.duration_s is None else self.t_start + cfg.duration_s
            for k in range(cfg.max_cycles):
                due = self.t_start + k * self.period_s
                if due >= end:
                    self.stop_reason = self.stop_reason or "duration reached"
                    break
                self._wait_until(due)
                self.offsets_ms.append((self.clock.now() - due) * 1000.0)
                if not self.cycle():
                    break
            else:
                self.stop_reason = "max_cycles reached"
        except KeyboardInterrupt:
            self.stop_reason = "interrupted (Ctrl-C)"
        except BaseException as err:
            self.stop_reason = f"error: {type(err).__name__}: {err}"
            self.shutdown()
            raise
        self.shutdown()
        return self.result()

    def _wait_until(self, due: float) -> None:
        """Receive messages until ``due`` (clock time); bounded by the wait's length."""
        if not self.clock.realtime:
            self.clock.sleep_until(due)
            return
        for _ in range(10_000):
            remaining = due - self.clock.now()
            if remaining <= 0:
                return
            self.drain(timeout_s=min(remaining, 0.02))

    def shutdown(self) -> None:
        """Neutral on every motor, disarm, restore what was changed, close the log (no raise)."""
        cfg = self.config
        try:
            pwm = self.safety.neutral("shutdown")
            for _ in range(3):
                self._send_pwm(pwm)
            if not cfg.dry_run and (self.vehicle_armed or self.we_armed):
                self.command_long(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0.0)
            for name, value in self._restore.items():
                try:
                    self.set_param(name, value)
                except DeployError:
                    self.stop_reason += f"; could not restore {name} = {value:g}"
        except Exception as err:  # shutdown must finish; the cause is recorded
            self.stop_reason += f"; shutdown error {type(err).__name__}: {err}"
        finally:
            if self._log_fh is not None:
                self._log_fh.close()
                self._log_fh = None

    def result(self) -> DeployResult:
        offs = np.abs(np.asarray(self.offsets_ms)) if self.offsets_ms else np.zeros(1)
        comp = np.asarray(self.compute_ms) if self.compute_ms else np.zeros(1)
        return DeployResult(self.cycles, self.stop_reason, self.neutral_cycles, dict(self.alarm_counts),
                            self.period_s, float(np.percentile(offs, 50)), float(np.percentile(offs, 99)),
                            float(np.percentile(comp, 99)))

    # -- log -----------------------------------------------------------------------------------
    def log_header(self) -> list[str]:
        thr = [f"thrust_n_{n}" for n in range(1, N_MOTORS + 1)]
        pwm = [f"pwm_us_{n}" for n in range(1, N_MOTORS + 1)]
        srv = [f"servo_raw_{n}" for n in range(1, N_MOTORS + 1)]
        obs = [f"obs_{name}" for name in self.observer.names]
        return ["cycle", "t_s", "status", "alarms", "z_m", "phi_rad", "theta_rad", "psi_rad", "w_mps",
                "p_radps", "q_radps", "r_radps", "z_target_m", "phi_target_rad", "theta_target_rad",
                "volts", "attitude_age_s", "depth_age_s", "depth_source", "heave_source", *obs, *thr,
                *pwm, *srv, "compute_ms"]

    def _open_log(self) -> None:
        if self.log_path is None:
            return
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        self._log_fh = open(self.log_path, "w", newline="", encoding="utf-8")  # noqa: SIM115
        self._log = csv.writer(self._log_fh)
        self._log.writerow(self.log_header())

    def _log_row(self, now: float, status: str, snap: Any, obs: FloatArray, thrust: FloatArray | None,
                 pwm: FloatArray, volts: float, compute_ms: float) -> None:
        if self._log is None:
            return
        v = self.vehicle
        x = snap.state
        att = [x[v.state_index(n)] for n in ("z", "phi", "theta", "psi", "w", "p", "q", "r")]
        th = np.full(N_MOTORS, np.nan) if thrust is None else self.safety.last_thrust_n
        servo = self.telemetry.servo_raw or (0,) * N_MOTORS
        t_rel = now - self.t_start if math.isfinite(self.t_start) else 0.0
        self._log.writerow([
            self.cycles, f"{t_rel:.4f}", status, "|".join(self.safety.alarms),
            *(f"{a:.5f}" for a in att), *(f"{g:.5f}" for g in self.goal), f"{volts:.3f}",
            f"{snap.attitude_age_s:.4f}", f"{snap.depth_age_s:.4f}", snap.depth_source, snap.heave_source,
            *(f"{o:.5f}" for o in np.asarray(obs).reshape(-1)), *(f"{f:.3f}" for f in th),
            *(f"{p:.0f}" for p in pwm), *servo, f"{compute_ms:.3f}",
        ])
        if self.cycles % 50 == 0 and self._log_fh is not None:
            self._log_fh.flush()


__all__ = [
    "STREAMS",
    "ControllerAdapter",
    "DeployConfig",
    "DeployError",
    "DeployResult",
    "Deployment",
    "deploy_controller",
]

"""A software twin of an ArduSub vehicle: the uuvrl simulator behind a MAVLink link.

:class:`SitlTwin` integrates one vehicle (``Simulator`` with N = 1) at ``physics_dt_s`` and speaks
the part of ArduSub's MAVLink that ``uuvrl deploy`` uses:

- sends ``HEARTBEAT`` (1 Hz; submarine, ArduPilot, MANUAL mode, armed flag), ``ATTITUDE``,
  ``SCALED_PRESSURE2`` (external pressure), ``VFR_HUD``, ``GLOBAL_POSITION_INT``, ``SYS_STATUS``
  and ``SERVO_OUTPUT_RAW`` at the rates of :class:`TwinConfig` (``MAV_CMD_SET_MESSAGE_INTERVAL``
  changes them);
- answers ``PARAM_REQUEST_READ``, ``PARAM_REQUEST_LIST`` and ``PARAM_SET`` with ``PARAM_VALUE``
  (a small table: ``SERVOn_FUNCTION``, ``MOT_n_DIRECTION``, ``RC_OVERRIDE_TIME``, ``SYSID_MYGCS``,
  ``BARO2_GND_PRESS``, ``BARO_SPEC_GRAV``), and ``COMMAND_LONG`` arm/disarm and message-interval
  with ``COMMAND_ACK``;
- takes ``RC_CHANNELS_OVERRIDE`` only from system ``SYSID_MYGCS`` addressed to itself.

Motor n's PWM (ArduSub's behaviour as modelled here, ``docs/deploy.md``): neutral 1500 us while
disarmed; when ``SERVOn_FUNCTION`` is an RC pass-through (``RCIN1..RCIN16`` = 51..66) the
overridden value of that RC channel, or neutral if the last override is older than
``RC_OVERRIDE_TIME`` (s; ArduPilot's default 3 s) or the channel was released; with any other
function (e.g. ArduSub's ``Motor1..8`` = 33..40, driven by a pilot the twin does not have)
neutral. The thrust is ``ARDUSUB_MOTOR_SIGN[n] * MOT_n_DIRECTION * T200(pwm, volts)`` in our
convention (positive along the thruster direction), then the simulator (saturation, thruster
lag, faults, currents) does the rest.

The twin can be a vehicle that is not the model a controller was designed on: ``model_scale``
(mass, added mass, damping, buoyancy multipliers, :mod:`uuvrl.vehicles.perturb`), a thruster lag,
and sensors with Gaussian noise and a constant bias (:class:`SensorModel`) on what it reports:
depth (pressure and the depth estimate), roll and pitch, body rates and velocities. The
integrated state, its ``history`` and ``--log`` stay the true ones.
"""

from __future__ import annotations

import collections
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from uuvrl.hardware.mavlink_link import Clock, MavLink, mavlink
from uuvrl.hardware.telemetry import pressure_from_depth
from uuvrl.ocean import make_current
from uuvrl.simulator import Simulator
from uuvrl.tasks import task_state_indices
from uuvrl.thrusters import T200Curve, ThrusterFault
from uuvrl.vehicles import get_vehicle
from uuvrl.vehicles.bluerov2 import ARDUSUB_MOTOR_SIGN
from uuvrl.vehicles.perturb import ModelScale, scaled_vehicle
from uuvrl.vehicles.rigid_body import Rzyx

FloatArray = NDArray[np.float64]
NEUTRAL_US = T200Curve.NEUTRAL_US
MODE_MANUAL = 19
"""ArduSub custom mode number of MANUAL."""
SERVO_FUNCTION_MOTOR1 = 33
"""ArduPilot ``SERVOn_FUNCTION`` of Motor1 (Motor n = 32 + n)."""
SERVO_FUNCTION_RCIN1 = 51
"""ArduPilot ``SERVOn_FUNCTION`` of RCIN1 (RC input channel c passed through = 50 + c)."""
N_MOTORS = 8
DEFAULT_RATES_HZ: dict[str, float] = {
    "HEARTBEAT": 1.0, "ATTITUDE": 50.0, "SCALED_PRESSURE2": 50.0, "GLOBAL_POSITION_INT": 25.0,
    "VFR_HUD": 10.0, "SYS_STATUS": 2.0, "SERVO_OUTPUT_RAW": 10.0,
}
_MSG_IDS = {
    "HEARTBEAT": mavlink.MAVLINK_MSG_ID_HEARTBEAT, "ATTITUDE": mavlink.MAVLINK_MSG_ID_ATTITUDE,
    "SCALED_PRESSURE2": mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE2,
    "GLOBAL_POSITION_INT": mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    "VFR_HUD": mavlink.MAVLINK_MSG_ID_VFR_HUD, "SYS_STATUS": mavlink.MAVLINK_MSG_ID_SYS_STATUS,
    "SERVO_OUTPUT_RAW": mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW,
}


def default_params(surface_pressure_hpa: float = 1013.25) -> dict[str, float]:
    """The twin's parameter table at boot (ArduSub names and defaults; motors on the mixer)."""
    params: dict[str, float] = {}
    for n in range(1, N_MOTORS + 1):
        params[f"SERVO{n}_FUNCTION"] = float(SERVO_FUNCTION_MOTOR1 + n - 1)
        params[f"MOT_{n}_DIRECTION"] = 1.0
    params.update({"RC_OVERRIDE_TIME": 3.0, "SYSID_MYGCS": 255.0, "SYSID_THISMAV": 1.0,
                   "BARO2_GND_PRESS": surface_pressure_hpa * 100.0, "BARO_SPEC_GRAV": 1.0})
    return params


@dataclass(frozen=True)
class SensorModel:
    """Noise (Gaussian std, per message) and bias (constant) of what the twin reports."""

    depth_noise_m: float = 0.0
    depth_bias_m: float = 0.0
    attitude_noise_rad: float = 0.0
    """Std of the roll and pitch (and yaw) estimate's noise."""
    attitude_bias_rad: tuple[float, float] = (0.0, 0.0)
    """Constant roll and pitch offsets of the attitude estimate (an AHRS level error)."""
    rate_noise_radps: float = 0.0
    velocity_noise_mps: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("depth_noise_m", "attitude_noise_rad", "rate_noise_radps", "velocity_noise_mps"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"sensors.{name} must be a number >= 0, got {v!r}")
        bias = tuple(float(b) for b in self.attitude_bias_rad)
        if len(bias) != 2 or not all(math.isfinite(b) and abs(b) < 1.0 for b in bias) \
                or not (math.isfinite(self.depth_bias_m) and abs(self.depth_bias_m) < 100.0):
            raise ValueError(f"sensors: depth_bias_m must be finite and attitude_bias_rad two "
                             f"angles below 1 rad, got {self.depth_bias_m!r}, {self.attitude_bias_rad!r}")
        object.__setattr__(self, "attitude_bias_rad", bias)


@dataclass(frozen=True)
class TwinConfig:
    """Settings of the twin (``uuvrl sitl`` options)."""

    vehicle: str = "bluerov2-heavy"
    """Vehicle registry name (8 thrusters in ArduSub motor order)."""
    physics_dt_s: float = 0.01
    """Integration step of the twin, s (commands are held over a step)."""
    initial_state: Sequence[float] | None = None
    """Start: 6 task-state values [z, phi, theta, w, p, q] or a full vehicle state; None: 0."""
    current: str | None = None
    """Current profile name (``uuvrl.ocean.make_current``); None: still water."""
    current_params: Mapping[str, Any] = field(default_factory=dict)
    """Keyword parameters of the current profile."""
    faults: Sequence[str] = ()
    """Thruster faults like ``"4:0.5"`` (1-based ArduSub motor numbers)."""
    battery_volts: float = 16.0
    """Battery voltage the twin's thrusters run at and that ``SYS_STATUS`` reports, V."""
    model_scale: Mapping[str, float] = field(default_factory=dict)
    """Multipliers ``mass``, ``added_mass``, ``damping``, ``buoyancy`` of the twin's model ({}: nominal)."""
    thruster_lag_s: float = 0.0
    """First-order lag from the ESC's thrust to the produced thrust, s (0: none)."""
    sensors: SensorModel = field(default_factory=SensorModel)
    """Noise and bias of the reported depth, attitude, rates and velocities."""
    surface_pressure_hpa: float = 1013.25
    """Pressure at the surface (reported as ``BARO2_GND_PRESS``), hPa."""
    system_id: int = 1
    component_id: int = 1
    rates_hz: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_RATES_HZ))
    """Telemetry stream rates, Hz (0 stops a stream)."""
    params: Mapping[str, float] = field(default_factory=dict)
    """Parameter overrides at boot (e.g. ``{"RC_OVERRIDE_TIME": 0.5}``)."""
    history_len: int = 200_000
    """Rows of (t, state, pwm) kept in memory for tests and ``--log`` (oldest dropped)."""
    single_thread: bool = True
    """Run Numba on one thread (process-wide): for one vehicle the threaded kernel only adds
    wake-up latency (measured 15 ms vs 0.1 ms per step on a loaded 2-core machine)."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.physics_dt_s) and 0 < self.physics_dt_s <= 0.1):
            raise ValueError(f"physics_dt_s must be in (0, 0.1] s, got {self.physics_dt_s!r}")
        if not (math.isfinite(self.battery_volts) and self.battery_volts > 0):
            raise ValueError(f"battery_volts must be > 0, got {self.battery_volts!r}")
        bad = sorted(set(self.rates_hz) - set(DEFAULT_RATES_HZ))
        if bad:
            raise ValueError(f"rates_hz has unknown message(s) {bad}; known are {list(DEFAULT_RATES_HZ)}")


@dataclass
class TwinCounters:
    """What the twin ignored (beyond the link's own counters)."""

    override_wrong_sender: int = 0
    """``RC_CHANNELS_OVERRIDE`` from a system other than ``SYSID_MYGCS`` or for another target."""
    overrides: int = 0
    """Overrides accepted."""
    override_timeouts: int = 0
    """Times the override aged past ``RC_OVERRIDE_TIME`` and the outputs went neutral."""


class SitlTwin:
    """The twin: call :meth:`advance_to` with the clock's time (a :class:`SimClock` callback, or
    :meth:`serve` with a wall clock)."""

    def __init__(self, link: MavLink, config: TwinConfig | None = None, t0: float = 0.0) -> None:
        self.config = cfg = config or TwinConfig()
        self.link = link
        self.vehicle = get_vehicle(cfg.vehicle)
        if self.vehicle.n_thrusters != N_MOTORS:
            raise ValueError(f"the twin needs an 8-thruster vehicle (ArduSub Heavy), got {cfg.vehicle!r}")
        faults = [ThrusterFault.parse(f) for f in cfg.faults]
        if cfg.single_thread:
            numba.set_num_threads(1)
        scale = ModelScale.from_mapping(cfg.model_scale)
        plant = self.vehicle if scale.nominal else scaled_vehicle(cfg.vehicle, scale)
        self.sim = Simulator(plant, dt=cfg.physics_dt_s,
                             current=make_current(cfg.current or "none", **dict(cfg.current_params)),
                             faults=faults, thruster_lag_s=cfg.thruster_lag_s)
        self._lagged = np.zeros((1, self.vehicle.n_thrusters))
        self._noise = np.random.default_rng(cfg.sensors.seed)
        self.curve = T200Curve()
        self.x = np.zeros((1, self.vehicle.n_state))
        if cfg.initial_state is not None:
            init = np.asarray(cfg.initial_state, dtype=np.float64).reshape(-1)
            if init.size == 6:
                self.x[0, task_state_indices(self.vehicle)] = init
            elif init.size == self.vehicle.n_state:
                self.x[0] = init
            else:
                raise ValueError(
                    f"initial_state needs 6 values [z,phi,theta,w,p,q] or {self.vehicle.n_state} "
                    f"{list(self.vehicle.state_names)}, got {init.size}"
                )
        self.params = default_params(cfg.surface_pressure_hpa)
        unknown = sorted(set(cfg.params) - set(self.params))
        if unknown:
            raise ValueError(f"unknown twin parameter(s) {unknown}; known are {sorted(self.params)}")
        self.params.update({k: float(v) for k, v in cfg.params.items()})
        self.t0 = float(t0)
        self.t = float(t0)
        self.step_count = 0
        self.armed = False
        self.mode = MODE_MANUAL
        self.rc = np.zeros(19, dtype=np.int64)  # index = RC channel 1..18; 0 = no input
        self.t_override = -math.inf
        self._override_live = False
        self.pwm_us = np.full(N_MOTORS, NEUTRAL_US)
        self.thrust_n = np.zeros(N_MOTORS)
        self.counters = TwinCounters()
        self.intervals_s = {k: (1.0 / v if v > 0 else math.inf) for k, v in cfg.rates_hz.items()}
        for k in DEFAULT_RATES_HZ:
            self.intervals_s.setdefault(k, 1.0 / DEFAULT_RATES_HZ[k])
        self._next_send = dict.fromkeys(self.intervals_s, self.t)
        self.silent = False
        """When True the twin sends nothing (a vehicle whose telemetry stopped)."""
        self.history: collections.deque[tuple[float, FloatArray, FloatArray]] = collections.deque(
            maxlen=cfg.history_len)

    # -- time ----------------------------------------------------------------------------------
    def advance_to(self, t: float) -> None:
        """Handle what arrived, then integrate and send telemetry up to time ``t`` (s)."""
        self.handle_incoming()
        dt = self.config.physics_dt_s
        for _ in range(100_000):  # bounded: at most 1000 s of physics per call
            if self.t + dt > t + 1e-12:
                break
            self._update_outputs()
            res = self.sim.step(self.x, self.thrust_n[None, :], np.array([self.t - self.t0]),
                                step_index=self.step_count, thrust_state_n=self._lagged)
            self.x = res.state
            self._lagged = res.thrust_state_n
            self.step_count += 1
            self.t = self.t0 + self.step_count * dt
            self.history.append((self.t, self.x[0].copy(), self.pwm_us.copy()))
            self._send_due()
            self.handle_incoming()

    def serve(self, clock: Clock, duration_s: float | None = None, max_steps: int = 10**9) -> None:
        """Run in real time on ``clock`` for ``duration_s`` (None: until interrupted)."""
        dt = self.config.physics_dt_s
        end = math.inf if duration_s is None else clock.now() + duration_s
        for _ in range(max_steps):
            now = clock.now()
            if now >= end:
                return
            self.advance_to(now)
            deadline = min(end, self.t + dt)
            if clock.realtime:
                for _ in range(100):  # wait for the next step while answering messages
                    remaining = deadline - clock.now()
                    if remaining <= 0:
                        break
                    self.handle_incoming(timeout_s=min(remaining, 0.005))
            clock.sleep_until(deadline)

    # -- state ---------------------------------------------------------------------------------
    @property
    def task_state(self) -> FloatArray:
        """[z, phi, theta, w, p, q] of the vehicle now (6,)."""
        return self.x[0, task_state_indices(self.vehicle)].copy()

    def esc_sign(self) -> FloatArray:
        """Our thrust per unit of ESC (T200) thrust, per motor: ArduSub sign x ``MOT_n_DIRECTION``."""
        direction = np.array([1.0 if self.params[f"MOT_{n}_DIRECTION"] >= 0 else -1.0
                              for n in range(1, N_MOTORS + 1)])
        return ARDUSUB_MOTOR_SIGN * direction

    def _update_outputs(self) -> None:
        age = self.t - self.t_override
        timeout = self.params["RC_OVERRIDE_TIME"]
        live = age <= timeout if timeout >= 0 else True
        if self._override_live and not live:
            self.counters.override_timeouts += 1
        self._override_live = live and math.isfinite(self.t_override)
        pwm = np.full(N_MOTORS, NEUTRAL_US)
        if self.armed and self._override_live:
            for n in range(1, N_MOTORS + 1):
                ch = int(self.params[f"SERVO{n}_FUNCTION"]) - SERVO_FUNCTION_RCIN1 + 1
                if 1 <= ch <= 16 and self.rc[ch] > 0:
                    pwm[n - 1] = float(np.clip(self.rc[ch], 800, 2200))
        self.pwm_us = pwm
        self.thrust_n = self.esc_sign() * self.curve.thrust_from_pwm(pwm, self.config.battery_volts)

    # -- messages in ---------------------------------------------------------------------------
    def handle_incoming(self, timeout_s: float = 0.0) -> None:
        """Parse and act on every message that has arrived (bounded by the link's poll)."""
        for m in self.link.poll(timeout_s):
            kind = m.get_type()
            if kind == "RC_CHANNELS_OVERRIDE":
                self._on_override(m)
            elif kind == "PARAM_REQUEST_READ" and self._for_me(m):
                self._send_param(m.param_id if m.param_index < 0 else None, m.param_index)
            elif kind == "PARAM_REQUEST_LIST" and self._for_me(m):
                for i in range(len(self.params)):
                    self._send_param(None, i)
            elif kind == "PARAM_SET" and self._for_me(m):
                name = _param_name(m.param_id)
                if name in self.params and math.isfinite(m.param_value):
                    self.params[name] = float(m.param_value)
                    self._send_param(name, -1)
            elif kind == "COMMAND_LONG" and self._for_me(m):
                self._on_command(m)

    def _for_me(self, m: Any) -> bool:
        return int(m.target_system) in (0, self.config.system_id)

    def _on_override(self, m: Any) -> None:
        if m.target_system != self.config.system_id or m.get_srcSystem() != int(self.params["SYSID_MYGCS"]):
            self.counters.override_wrong_sender += 1
            return
        for ch in range(1, 19):
            v = int(getattr(m, f"chan{ch}_raw", 0))
            if v == 65535 or (ch > 8 and v == 0):
                continue  # ignore this field
            if (ch <= 8 and v == 0) or (ch > 8 and v == 65534):
                self.rc[ch] = 0  # released back to the (absent) RC radio: no input
            else:
                self.rc[ch] = v
        self.t_override = self.t
        self.counters.overrides += 1

    def _on_command(self, m: Any) -> None:
        result = mavlink.MAV_RESULT_UNSUPPORTED
        if m.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            self.armed = m.param1 >= 0.5
            result = mavlink.MAV_RESULT_ACCEPTED
        elif m.command == mavlink.MAV_CMD_SET_MESSAGE_INTERVAL:
            names = [k for k, v in _MSG_IDS.items() if v == int(m.param1)]
            if names:
                us = m.param2
                self.intervals_s[names[0]] = math.inf if us < 0 else (
                    1.0 / DEFAULT_RATES_HZ[names[0]] if us == 0 else us / 1e6)
                result = mavlink.MAV_RESULT_ACCEPTED
            else:
                result = mavlink.MAV_RESULT_DENIED
        self.link.send(self.link.mav.command_ack_encode(m.command, result, 0, 0,
                                                        m.get_srcSystem(), m.get_srcComponent()))
        if m.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM:
            self._send_heartbeat()

    def _send_param(self, name: str | bytes | None, index: int) -> None:
        names = list(self.params)
        if name is not None:
            key = _param_name(name)
            if key not in self.params:
                return  # ArduPilot does not answer for an unknown name
            index = names.index(key)
        if not 0 <= index < len(names):
            return
        key = names[index]
        self.link.send(self.link.mav.param_value_encode(
            key.encode(), self.params[key], mavlink.MAV_PARAM_TYPE_REAL32, len(names), index))

    # -- messages out --------------------------------------------------------------------------
    def _send_due(self) -> None:
        if self.silent:
            return
        for kind, interval in self.intervals_s.items():
            if self.t + 1e-9 >= self._next_send[kind]:
                self._next_send[kind] = max(self._next_send[kind] + interval, self.t)
                self._send(kind)

    def _send_heartbeat(self) -> None:
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if self.armed:
            base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        status = mavlink.MAV_STATE_ACTIVE if self.armed else mavlink.MAV_STATE_STANDBY
        self.link.send(self.link.mav.heartbeat_encode(
            mavlink.MAV_TYPE_SUBMARINE, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base, self.mode, status))

    def _send(self, kind: str) -> None:
        mav = self.link.mav
        x = self.x[0]
        v = self.vehicle
        z, phi, theta, psi = (float(x[v.state_index(n)]) for n in ("z", "phi", "theta", "psi"))
        p, q, r = (float(x[v.state_index(n)]) for n in ("p", "q", "r"))
        nu_lin = np.array([x[v.state_index(n)] for n in ("u", "v", "w")])
        v_ned = Rzyx(phi, theta, psi) @ nu_lin
        sen = self.config.sensors
        if kind == "ATTITUDE":
            e = self._noise.standard_normal(6)
            phi += sen.attitude_bias_rad[0] + sen.attitude_noise_rad * e[0]
            theta += sen.attitude_bias_rad[1] + sen.attitude_noise_rad * e[1]
            psi += sen.attitude_noise_rad * e[2]
            p, q, r = (w + sen.rate_noise_radps * ei for w, ei in zip((p, q, r), e[3:]))
        elif kind in ("SCALED_PRESSURE2", "GLOBAL_POSITION_INT", "VFR_HUD"):
            e = self._noise.standard_normal(4)
            z += sen.depth_bias_m + sen.depth_noise_m * e[0]
            v_ned = v_ned + sen.velocity_noise_mps * e[1:]
        boot_ms = round((self.t - self.t0) * 1000.0) & 0xFFFFFFFF
        heading = math.degrees(psi) % 360.0
        if kind == "HEARTBEAT":
            self._send_heartbeat()
        elif kind == "ATTITUDE":
            self.link.send(mav.attitude_encode(boot_ms, phi, theta, psi, p, q, r))
        elif kind == "SCALED_PRESSURE2":
            press = pressure_from_depth(z, self.params["BARO2_GND_PRESS"] / 100.0,
                                        self.params["BARO_SPEC_GRAV"])
            self.link.send(mav.scaled_pressure2_encode(boot_ms, press, 0.0, 2000))
        elif kind == "GLOBAL_POSITION_INT":
            cms = np.clip(np.round(v_ned * 100.0), -32767, 32767).astype(int)
            self.link.send(mav.global_position_int_encode(
                boot_ms, 0, 0, round(-z * 1000.0), round(-z * 1000.0),
                int(cms[0]), int(cms[1]), int(cms[2]), round(heading * 100.0) % 36000))
        elif kind == "VFR_HUD":
            self.link.send(mav.vfr_hud_encode(0.0, float(np.hypot(v_ned[0], v_ned[1])),
                                              int(heading), 0, -z, -float(v_ned[2])))
        elif kind == "SYS_STATUS":
            mv = round(self.config.battery_volts * 1000.0)
            self.link.send(mav.sys_status_encode(0, 0, 0, 0, mv, -1, -1, 0, 0, 0, 0, 0, 0))
        elif kind == "SERVO_OUTPUT_RAW":
            raw = [round(u) for u in self.pwm_us]
            self.link.send(mav.servo_output_raw_encode(int((self.t - self.t0) * 1e6) & 0xFFFFFFFF, 0,
                                                       *raw))


def parse_model_scale(text: str | None) -> dict[str, float]:
    """``mass=1.2,damping=0.8`` as a mapping (checked by :class:`ModelScale`); None or "" -> {}."""
    if not text:
        return {}
    out: dict[str, float] = {}
    for part in text.split(","):
        key, sep, value = part.partition("=")
        try:
            out[key.strip()] = float(value)
        except ValueError:
            sep = ""
        if not sep:
            raise ValueError(f"--model-scale {text!r}: expected KEY=NUMBER,... with keys "
                             f"mass, added_mass, damping, buoyancy")
    ModelScale.from_mapping(out)  # names an unknown key or a value out of range
    return out


def _param_name(raw: str | bytes) -> str:
    text = raw.decode(errors="replace") if isinstance(raw, bytes) else str(raw)
    return text.split("\x00")[0]


__all__ = ["DEFAULT_RATES_HZ", "MODE_MANUAL", "SensorModel", "SitlTwin", "TwinConfig", "default_params",
           "parse_model_scale"]

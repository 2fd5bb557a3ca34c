"""``uuvrl sitl``: the uuvrl simulator behind ArduSub-like MAVLink, in real time."""

from __future__ import annotations

import argparse
import signal
from typing import Any

import numpy as np

from uuvrl.cli import CLIError

HELP = "run a software twin of an ArduSub BlueROV2 Heavy (uuvrl simulator behind MAVLink)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--vehicle", default="bluerov2-heavy", help="vehicle model (8 thrusters)")
    p.add_argument("--connection", default="udpout:127.0.0.1:14550",
                   help="MAVLink URL (default udpout:127.0.0.1:14550: sends to a deploy on udpin)")
    p.add_argument("--initial", default=None, metavar="z,phi,theta,w,p,q", help="start state")
    p.add_argument("--current", default=None, help="current profile (uuvrl.ocean), e.g. paper-task1")
    p.add_argument("--fault", action="append", default=[], metavar="MOTOR:EFFICIENCY[@ONSET]",
                   help="thruster fault on an ArduSub motor, e.g. 4:0.5 (repeatable)")
    p.add_argument("--battery-volts", type=float, default=16.0)
    p.add_argument("--model-scale", default=None, metavar="KEY=X,...",
                   help="model mismatch: multipliers mass, added_mass, damping, buoyancy, "
                        "e.g. mass=1.2,damping=0.8")
    p.add_argument("--thruster-lag", type=float, default=0.0, metavar="S",
                   help="first-order thruster lag, s (default 0)")
    p.add_argument("--depth-noise", type=float, default=0.0, metavar="M", help="std of the depth noise, m")
    p.add_argument("--depth-bias", type=float, default=0.0, metavar="M", help="depth sensor offset, m")
    p.add_argument("--attitude-noise", type=float, default=0.0, metavar="RAD",
                   help="std of the attitude noise")
    p.add_argument("--attitude-bias", default="0,0", metavar="ROLL,PITCH", help="attitude offsets, rad")
    p.add_argument("--rate-noise", type=float, default=0.0, metavar="RAD/S",
                   help="std of the body-rate noise")
    p.add_argument("--velocity-noise", type=float, default=0.0, metavar="M/S",
                   help="std of the velocity noise")
    p.add_argument("--sensor-seed", type=int, default=0, help="seed of the sensor noise")
    p.add_argument("--physics-dt", type=float, default=0.01, help="integration step, s")
    p.add_argument("--rc-override-time", type=float, default=3.0,
                   help="RC_OVERRIDE_TIME at boot: overrides older than this -> neutral, s")
    p.add_argument("--passthrough", action="store_true",
                   help="boot with SERVOn_FUNCTION already RC pass-through (RCIN9..16)")
    p.add_argument("--duration", type=float, default=None, help="stop after S seconds")
    p.add_argument("--log", default=None, metavar="FILE.csv", help="write t, state and PWM at exit")
    p.add_argument("--signing-key", default=None, metavar="FILE", help="MAVLink 2 signing key file")
    p.add_argument("--allow-remote", action="store_true", help="allow a non-loopback address")


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    from uuvrl.hardware.mavlink_link import MavLink, MavutilTransport, WallClock
    from uuvrl.hardware.signing import load_key
    from uuvrl.hardware.sitl import SensorModel, SitlTwin, TwinConfig, parse_model_scale
    from uuvrl.io import write_table_csv

    initial = None
    if args.initial:
        try:
            initial = [float(s) for s in args.initial.split(",")]
        except ValueError:
            raise CLIError(f"--initial {args.initial!r}: expected numbers z,phi,theta,w,p,q") from None
    params: dict[str, float] = {"RC_OVERRIDE_TIME": args.rc_override_time}
    if args.passthrough:
        params.update({f"SERVO{n}_FUNCTION": 58.0 + n for n in range(1, 9)})
    try:
        bias = [float(v) for v in args.attitude_bias.split(",")]
        sensors = SensorModel(args.depth_noise, args.depth_bias, args.attitude_noise, tuple(bias),  # type: ignore[arg-type]
                              args.rate_noise, args.velocity_noise, args.sensor_seed)
        cfg = TwinConfig(vehicle=args.vehicle, physics_dt_s=args.physics_dt, initial_state=initial,
                         current=args.current, faults=tuple(args.fault), battery_volts=args.battery_volts,
                         params=params, model_scale=parse_model_scale(args.model_scale),
                         thruster_lag_s=args.thruster_lag, sensors=sensors)
    except ValueError as err:
        raise CLIError(str(err)) from None
    key = load_key(args.signing_key) if args.signing_key else None
    transport = MavutilTransport(args.connection, allow_remote=args.allow_remote)
    link = MavLink(transport, cfg.system_id, cfg.component_id, signing_key=key)
    clock = WallClock()
    try:
        twin = SitlTwin(link, cfg, t0=clock.now())
    except ValueError as err:
        link.close()
        if str(err).startswith("thruster_lag_s"):  # name the flag that set it
            raise CLIError(f"--thruster-lag {args.thruster_lag:g}: {err}") from None
        raise
    print(f"sitl: {args.vehicle} on {args.connection}", flush=True)
    old = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        twin.serve(clock, args.duration)
    except KeyboardInterrupt:
        pass
    finally:
        signal.signal(signal.SIGTERM, old)
        link.close()
        if args.log and twin.history:
            t = np.array([h[0] - twin.t0 for h in twin.history])
            x = np.array([h[1] for h in twin.history])
            pwm = np.array([h[2] for h in twin.history])
            header = ("t", *twin.vehicle.state_names, *(f"pwm_us_{n}" for n in range(1, 9)))
            write_table_csv(args.log, header, np.column_stack([t, x, pwm]))
    c, tc = link.counters, twin.counters
    print(f"sitl: stopped at t = {twin.t - twin.t0:.2f} s; ignored {c.malformed} malformed, "
          f"{c.unsigned_rejected} unsigned, {tc.override_wrong_sender} overrides from other systems; "
          f"{tc.override_timeouts} override timeouts", flush=True)
    return 0

"""``uuvrl deploy``: fly a controller (PID, ONNX policy, run folder) on an ArduSub vehicle or twin."""

from __future__ import annotations

import argparse
import signal
from typing import Any

from uuvrl.cli import CLIError

HELP = "fly a controller on an ArduSub vehicle (or the uuvrl sitl twin) over MAVLink"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--controller", required=True, metavar="RUN_DIR|NAME[:OPTS]|FILE.onnx",
                   help="a named controller ('pid': paper gains, 'lqr', 'mpc'; options as "
                        "NAME:KEY=VALUE,...), an actor.onnx (policy.json beside it) or a run folder")
    p.add_argument("--task", default="depth-attitude", choices=["depth-attitude"], help="task (task 1)")
    p.add_argument("--target", required=True, metavar="z,phi,theta",
                   help="target depth (m), roll and pitch (rad), e.g. 1.5,0,0")
    p.add_argument("--connection", default="udpin:127.0.0.1:14550",
                   help="MAVLink URL: udpin:HOST:PORT (the vehicle sends to us; default), udpout:, "
                        "tcp:HOST:PORT or a serial device /dev/ttyACM0,115200")
    p.add_argument("--rate", type=float, default=10.0, metavar="HZ", help="control rate (default 10)")
    p.add_argument("--battery-volts", type=float, default=16.0, metavar="V",
                   help="voltage for the T200 curve while none is measured (default 16)")
    p.add_argument("--dry-run", action="store_true",
                   help="compute and log, but send no command, set no parameter, do not arm")
    p.add_argument("--arm", action="store_true", help="arm the vehicle if it is disarmed")
    p.add_argument("--configure-outputs", action="store_true",
                   help="set SERVOn_FUNCTION to RC pass-through and RC_OVERRIDE_TIME; restore at exit")
    p.add_argument("--rc-channel-base", type=int, default=9,
                   help="motor n is RC channel BASE+n-1 (default 9: channels 9-16)")
    p.add_argument("--log", default=None, metavar="FILE.csv", help="write every cycle to this CSV")
    p.add_argument("--duration", type=float, default=None, metavar="S", help="stop after S seconds")
    p.add_argument("--pid-reading", default="newton", choices=["newton", "normalized"],
                   help="PID output reading (default newton: see docs/deploy.md)")
    p.add_argument("--stale-ms", type=float, default=300.0, help="telemetry age that forces neutral")
    p.add_argument("--heartbeat-timeout", type=float, default=3.0, help="heartbeat loss that stops, s")
    p.add_argument("--max-thrust", type=float, default=40.0, help="per-thruster thrust limit, N")
    p.add_argument("--max-slew", type=float, default=4000.0, help="PWM slew limit, us/s")
    p.add_argument("--depth-source", default="auto", choices=["auto", "pressure", "estimate"])
    p.add_argument("--surface-pressure-hpa", type=float, default=None,
                   help="surface pressure for the external sensor (default: read BARO2_GND_PRESS)")
    p.add_argument("--vehicle-sysid", type=int, default=1)
    p.add_argument("--any-mode", action="store_true", help="do not require MANUAL mode")
    p.add_argument("--signing-key", default=None, metavar="FILE",
                   help="MAVLink 2 signing key file (32 bytes, 64 hex digits or a passphrase)")
    p.add_argument("--allow-remote", action="store_true", help="allow a non-loopback address")


def parse_target(text: str) -> tuple[float, float, float]:
    parts = [s.strip() for s in text.split(",")]
    try:
        values = tuple(float(s) for s in parts)
    except ValueError:
        raise CLIError(f"--target {text!r}: expected three numbers z,phi,theta") from None
    if len(values) != 3:
        raise CLIError(f"--target {text!r}: expected three numbers z,phi,theta, got {len(values)}")
    return values  # type: ignore[return-value]


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    from uuvrl.hardware.deploy import DeployConfig, DeployError, Deployment, deploy_controller
    from uuvrl.hardware.mavlink_link import MavLink, MavutilTransport, WallClock
    from uuvrl.hardware.safety import SafetyLimits
    from uuvrl.hardware.signing import load_key
    from uuvrl.vehicles import get_vehicle

    target = parse_target(args.target)
    vehicle = get_vehicle("bluerov2-heavy")
    dt = 1.0 / args.rate
    controller = deploy_controller(args.controller, vehicle, args.task, dt, args.pid_reading)
    if abs(controller.dt - dt) > 1e-9:
        print(f"note: the controller was made for dt = {controller.dt:g} s, the loop runs at {dt:g} s")
    limits = SafetyLimits(max_thrust_n=args.max_thrust, max_slew_us_per_s=args.max_slew,
                          stale_telemetry_s=args.stale_ms / 1000.0,
                          heartbeat_timeout_s=args.heartbeat_timeout)
    cfg = DeployConfig(target=target, task=args.task, rate_hz=args.rate, battery_volts=args.battery_volts,
                       dry_run=args.dry_run, arm=args.arm, configure_outputs=args.configure_outputs,
                       rc_channel_base=args.rc_channel_base, vehicle_system=args.vehicle_sysid,
                       required_mode=None if args.any_mode else 19, limits=limits,
                       depth_source=args.depth_source, surface_pressure_hpa=args.surface_pressure_hpa,
                       duration_s=args.duration)
    key = load_key(args.signing_key) if args.signing_key else None
    transport = MavutilTransport(args.connection, allow_remote=args.allow_remote)
    link = MavLink(transport, 255, 190, accept_systems=[args.vehicle_sysid], signing_key=key)
    dep = Deployment(link, controller, vehicle, WallClock(), cfg, args.log)
    old = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        result = dep.run()
    except DeployError as err:
        raise CLIError(str(err)) from None
    finally:
        signal.signal(signal.SIGTERM, old)
        link.close()
    c = link.counters
    print(f"stopped: {result.stop_reason}; {result.cycles} cycles at {args.rate:g} Hz, "
          f"{result.neutral_cycles} neutral; jitter p50 {result.jitter_p50_ms:.2f} ms, "
          f"p99 {result.jitter_p99_ms:.2f} ms; compute p99 {result.compute_p99_ms:.2f} ms")
    print(f"link: {c.received} received, {c.malformed} malformed, {c.foreign_system} from other "
          f"systems, {c.unsigned_rejected} unsigned/bad signature; alarms {result.alarms}")
    return 0 if not result.stop_reason.startswith(("heartbeat", "error")) else 1

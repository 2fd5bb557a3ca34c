"""``uuvrl tank-test``: the paper's tank test flown on the twin over MAVLink (section 6)."""

from __future__ import annotations

import argparse
from pathlib import Path

from uuvrl.cli import CLIError, command_line

HELP = ("fly controllers on the BlueROV2 twin over MAVLink (UDP loopback, simulated clock) under "
        "perturbed conditions; write metrics.json, REPORT.md and figures")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--controller", action="append", required=True, metavar="[LABEL=]SPEC",
                   help="pid, pid-tuned, lqr, mpc, a run folder or an .onnx (repeatable; the same "
                        "LABEL groups seeds in the figures)")
    p.add_argument("--conditions", nargs="+", default=None, metavar="NAME",
                   help="twin conditions (default: all of uuvrl.hardware.tank_test.CONDITIONS)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--rate", type=float, default=20.0, help="control rate, Hz (default 20)")
    p.add_argument("--duration", type=float, default=30.0, help="flight length, s (default 30)")
    p.add_argument("--logs", action="store_true", help="keep every flight's deploy log CSV in OUT/logs")


def _split(text: str) -> tuple[str, str | None]:
    label, sep, spec = text.partition("=")
    if sep and "/" not in label and not Path(text).exists():
        return spec, label
    return text, None


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from uuvrl.experiments.evaluation import load_controller
    from uuvrl.hardware.tank_test import CONDITIONS, FlightSettings, fly, write_results

    conditions = args.conditions or list(CONDITIONS)
    bad = [c for c in conditions if c not in CONDITIONS]
    if bad:
        raise CLIError(f"--conditions: unknown {bad}; choose from {list(CONDITIONS)}")
    try:
        settings = FlightSettings(rate_hz=args.rate, duration_s=args.duration)
    except ValueError as err:
        raise CLIError(str(err)) from None
    specs = []
    for text in args.controller:  # every controller loads before the first flight
        spec, label = _split(text)
        try:
            loaded = load_controller(spec, backend="onnx")
        except (ValueError, FileNotFoundError) as err:
            raise CLIError(f"--controller {text!r}: {err}") from None
        specs.append((spec, label or loaded.label))
    out = Path(args.out)
    flights = []
    jobs = [(c, s, lab) for c in conditions for s, lab in specs]
    for cond, spec, label in tqdm(jobs, desc="tank-test flights", unit="flight", disable=None):
        log = None
        if args.logs:
            name = f"{cond}--{label}--{Path(spec).name}".replace(" ", "_").replace("/", "_")
            log = out / "logs" / f"{name}.csv"
            log.parent.mkdir(parents=True, exist_ok=True)
        flights.append(fly(spec, cond, settings, log, label))
    command = command_line("tank-test") or "uuvrl tank-test"
    path = write_results(flights, out, settings, command)
    for f in flights:
        m = f.metrics
        reach = m["time_to_depth_s"]
        print(f"{f.condition:24s} {f.label:18s} {Path(f.controller).name:12s} "
              f"depth {m['depth_error_m']:.3f} m pitch {m['pitch_error_rad']:.3f} roll "
              f"{m['roll_error_rad']:.3f} rad, time to depth {'never' if reach is None else round(reach, 2)}")
    print(f"wrote {path}, {out / 'REPORT.md'}")
    return 0

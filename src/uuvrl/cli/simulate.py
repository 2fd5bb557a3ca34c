"""``uuvrl simulate``: replay a thrust log through the simulator and write the states."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from uuvrl.cli import bounded_float, check_out_file, positive_int
from uuvrl.io import read_thrust_csv, write_table_csv
from uuvrl.ocean import CURRENT_NAMES
from uuvrl.simulator import SimulationError, Simulator
from uuvrl.thrusters import ThrusterFault
from uuvrl.vehicles import get_vehicle, vehicle_names

HELP = "replay a thrust log (CSV, newtons) through the simulator and write the state history"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--vehicle", default="odin", help=f"vehicle model: {', '.join(vehicle_names())}")
    p.add_argument("--x0", default=None,
                   help="initial state, comma-separated in the vehicle's state order "
                        "(ODIN: z,phi,theta,w,p,q); default all zeros")
    p.add_argument("--thrust", required=True, metavar="FILE.csv",
                   help="thrust log: header F1,...,Fn, one row per control step (N), held for dt")
    p.add_argument("--dt", type=bounded_float(1e-4, MAX_DT_S), default=0.1,
                   help=f"control period, s, in [1e-4, {MAX_DT_S:g}] (default 0.1)")
    p.add_argument("--substeps", type=positive_int(MAX_SUBSTEPS), default=None,
                   help=f"RK4 sub-steps per period, 1..{MAX_SUBSTEPS}")
    p.add_argument("--current", default="none", help=f"current profile: {', '.join(CURRENT_NAMES)}")
    p.add_argument("--fault", action="append", default=[], metavar="THRUSTER:EFFICIENCY[@ONSET]",
                   help="thruster fault, e.g. 4:0.5, 4:dead@10, 2:stuck=5 (repeatable)")
    p.add_argument("--thruster-lag", type=bounded_float(0.0, 100.0), default=0.0,
                   help="first-order thruster lag, s, in [0, 100]")
    p.add_argument("--out", required=True, type=Path, metavar="states.csv",
                   help="output CSV (t + states)")


MAX_DT_S = 10.0
"""Longest control period, s."""
MAX_SUBSTEPS = 10_000
MAX_ABS_X0 = 1e4
"""Largest magnitude of an initial-state entry (m, rad, m/s, rad/s)."""
MAX_ROWS = 10**6
"""Most rows of a thrust log."""


def parse_state(text: str | None, names: tuple[str, ...]) -> np.ndarray:
    """Parse a comma-separated initial state with an error naming the expected layout."""
    if text is None:
        return np.zeros(len(names))
    parts = [s.strip() for s in text.split(",")]
    if len(parts) != len(names):
        raise ValueError(f"--x0 has {len(parts)} values, the vehicle's state is {','.join(names)}")
    try:
        values = [float(s) for s in parts]
    except ValueError:
        raise ValueError(f"--x0 {text!r}: every value must be a number ({','.join(names)})") from None
    for name, v in zip(names, values):
        if not (math.isfinite(v) and abs(v) <= MAX_ABS_X0):
            raise ValueError(f"--x0: {name} = {v!r} must be finite and within +/-{MAX_ABS_X0:g}")
    return np.array(values)


def run(args: argparse.Namespace) -> int:
    out = check_out_file(args.out)
    vehicle = get_vehicle(args.vehicle)
    x0 = parse_state(args.x0, vehicle.state_names)
    thrust = read_thrust_csv(args.thrust, vehicle.thruster_names)
    if thrust.shape[0] > MAX_ROWS:
        raise ValueError(f"{args.thrust}: {thrust.shape[0]} rows; at most {MAX_ROWS}")
    faults = [ThrusterFault.parse(f) for f in args.fault]
    try:
        sim = Simulator(vehicle, dt=args.dt, substeps=args.substeps, current=args.current,
                        faults=faults, thruster_lag_s=args.thruster_lag)
    except ValueError as err:
        if str(err).startswith("thruster_lag_s"):  # name the flag that set it
            raise ValueError(f"--thruster-lag {args.thruster_lag:g}: {err}") from None
        raise
    try:
        states, _ = sim.rollout(x0[None, :], thrust[:, None, :])
    except SimulationError as err:  # step k is line k + 2 of the log (after the header)
        raise SimulationError(f"{args.thrust}: {err} (step k is line k + 2 of the file)") from None
    t = np.arange(states.shape[0]) * sim.dt
    write_table_csv(out, ("t", *vehicle.state_names), np.column_stack([t, states[:, 0, :]]))
    print(f"wrote {states.shape[0]} rows ({thrust.shape[0]} steps of {sim.dt} s) to {out}")
    return 0

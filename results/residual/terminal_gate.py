"""How much of a task-1 residual's result from the paper's start comes from its correction inside
the reward's terminal case? (issue 17)

The paper's task-1 start (0.2 m to a 5 m target, roll +1 rad, pitch -1 rad) lies in the terminal
case of eq. 27 (every error at or beyond (4.5 m, 0.2 rad, 0.2 rad)), and the vehicle stays there
for the first 4-6 s. Trained with early termination, an actor never acts in that region (such
episodes end at their first step), so its correction there is whatever its network extrapolates.
This script flies each given residual run from the paper's start on the three task-1 scenarios
twice: as trained, and with the correction switched off (the base PID alone) wherever the
observed errors are in the terminal case, and prints the depth error change against the PID
(10-60 s window) and the worst roll/pitch error for both.

Usage: terminal_gate.py OUT.json RUN [RUN ...]   (run folders with a residual policy.json)
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
from selection import _pid, _verdict, fly  # results/residual/selection.py, beside this script

from uuvrl.controllers.residual import ResidualController, residual_action
from uuvrl.experiments.evaluation import load_controller
from uuvrl.tasks.depth_attitude import DepthAttitudeTask

FAR = np.asarray(DepthAttitudeTask().far_tolerance)


class OffInTerminalCase:
    """``inner`` (a ResidualController on the "errors" observation) with its correction set to
    0 in the rows whose |z_err|, |phi_err|, |theta_err| are all at or beyond the terminal case's
    tolerances."""

    def __init__(self, inner: ResidualController) -> None:
        self.inner, self.dt = inner, inner.dt

    def reset(self, n_envs: int) -> None:
        self.inner.reset(n_envs)

    def act(self, obs: Any, info: Any) -> Any:
        base = self.inner.base.act(obs, info)
        r = np.asarray(self.inner.residual.act(obs, info), dtype=np.float64).reshape(base.shape)
        off = np.all(np.abs(np.asarray(obs)[..., :3]) >= FAR, axis=-1)
        return residual_action(base, r * ~off[..., None], self.inner.scale)


def _fly(loaded: Any, pid: dict[str, float]) -> dict[str, Any]:
    v = _verdict(fly(loaded), pid)
    return {"changes": v["changes"], "attitude_rad": v["attitude_rad"]}


def main(out: Path, runs: list[str]) -> None:
    pid = _pid()
    rows = []
    for run in runs:
        loaded = load_controller(run)
        if not isinstance(loaded.controller, ResidualController) or loaded.observation != "errors":
            raise SystemExit(f"{run}: not a residual policy on task 1's 'errors' observation")
        gated = dataclasses.replace(loaded, controller=OffInTerminalCase(loaded.controller))
        row = {"run": run, "as_trained": _fly(loaded, pid), "off_in_terminal_case": _fly(gated, pid)}
        rows.append(row)
        for k in ("as_trained", "off_in_terminal_case"):
            print(f"{run} {k:21s} " + " / ".join(f"{c:+.0%}" for c in row[k]["changes"].values())
                  + f", attitude {row[k]['attitude_rad']:.4f}", flush=True)
    out.write_text(json.dumps({"pid_depth_mae_m": pid, "runs": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main(Path(sys.argv[1]), sys.argv[2:])

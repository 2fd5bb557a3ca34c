"""Summarise results/residual/NAME/seed-N/metrics-*.json (uuvrl evaluate --compare pid) into
NAME-summary.json and NAME-summary.md: per seed and scenario, the residual controller's and the
PID's window MAE per channel, thruster usage, and the changes against the PID. With the
evaluation folder (``summarise.py HERE NAME EVAL_DIR``) also the depth MAE over 20 s to the end
from the time series (after the arrival at depth: the transient left out)."""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path


def late_depth_mae(path: Path, start_s: float = 20.0) -> float:
    """Mean |z_ref - z| over t >= start_s of a timeseries.csv of uuvrl evaluate."""
    with path.open(newline="") as fh:
        err = [abs(float(r["z_ref"]) - float(r["z"])) for r in csv.DictReader(fh)
               if float(r["t_s"]) >= start_s]
    return sum(err) / len(err)


def attitude_mae(path: Path) -> tuple[float, float]:
    """Mean |phi| and |theta| over a whole timeseries.csv (task 2's metrics have depth only;
    its PID holds both at 0)."""
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    return (sum(abs(float(r["phi"])) for r in rows) / len(rows),
            sum(abs(float(r["theta"])) for r in rows) / len(rows))


def main(here: Path, task: str, eval_dir: Path | None = None) -> None:
    rows = []
    for seed_dir in sorted((here / task).glob("seed-*")):
        for path in sorted(seed_dir.glob("metrics-*.json")):
            m = json.loads(path.read_text())
            learned = next(k for k in m if k != "PID")  # the residual's label ("Residual TD3")
            res, pid = m[learned]["mean"], m["PID"]["mean"]
            row = {"seed": int(seed_dir.name.split("-")[1]), "scenario": path.stem[len("metrics-"):],
                   "window_s": m["PID"]["window_s"]}
            for ch in pid["channels"]:
                r, p = res["channels"][ch]["mae_window"], pid["channels"][ch]["mae_window"]
                row[f"{ch}_mae"], row[f"{ch}_mae_pid"] = r, p
                row[f"{ch}_change"] = (r - p) / p if p > 0 else None
            u, up = res["thruster_usage_n"], pid["thruster_usage_n"]
            row["usage_n"], row["usage_n_pid"], row["usage_change"] = u, up, (u - up) / up
            if eval_dir is not None:
                ev = eval_dir / seed_dir.name / row["scenario"]
                row["z_mae_from_20s"] = late_depth_mae(ev / "timeseries.csv")
                row["z_mae_from_20s_pid"] = late_depth_mae(ev / "timeseries_pid.csv")
                if "phi" not in pid["channels"]:
                    row["phi_abs"], row["theta_abs"] = attitude_mae(ev / "timeseries.csv")
                    row["phi_abs_pid"], row["theta_abs_pid"] = attitude_mae(ev / "timeseries_pid.csv")
            rows.append(row)
    (here / f"{task}-summary.json").write_text(json.dumps(rows, indent=1) + "\n")
    chans = [k[:-4] for k in rows[0] if k.endswith("_mae")]
    late = "z_mae_from_20s" in rows[0]
    head = (["seed", "scenario"] + [f"{c} MAE (PID) [change]" for c in chans] + ["usage N (PID) [change]"]
            + (["z MAE from 20 s (PID)"] if late else []))
    att = "phi_abs" in rows[0]
    if att:
        head += ["mean abs phi, theta, whole episode (PID)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [str(r["seed"]), r["scenario"]]
        for c in chans:
            ch = r[f"{c}_change"]
            change = "" if ch is None else f"{ch:+.0%}"
            cells.append(f"{r[f'{c}_mae']:.4f} ({r[f'{c}_mae_pid']:.4f}) [{change}]")
        cells.append(f"{r['usage_n']:.1f} ({r['usage_n_pid']:.1f}) [{r['usage_change']:+.0%}]")
        if late:
            cells.append(f"{r['z_mae_from_20s']:.4f} ({r['z_mae_from_20s_pid']:.4f})")
        if att:
            cells.append(f"{r['phi_abs']:.4f}, {r['theta_abs']:.4f} "
                         f"({r['phi_abs_pid']:.4f}, {r['theta_abs_pid']:.4f})")
        lines.append("| " + " | ".join(cells) + " |")
    (here / f"{task}-summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main(Path(sys.argv[1]), sys.argv[2], Path(sys.argv[3]) if len(sys.argv) > 3 else None)

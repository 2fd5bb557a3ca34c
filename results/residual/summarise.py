"""Summarise results/residual/TASK/seed-N/metrics-*.json (uuvrl evaluate --compare pid) into
TASK-summary.json and TASK-summary.md: per seed and scenario, the residual controller's and the
PID's window MAE per channel, thruster usage, and the changes against the PID."""

from __future__ import annotations

import json
import sys
from pathlib import Path


def main(here: Path, task: str) -> None:
    rows = []
    for seed_dir in sorted((here / task).glob("seed-*")):
        for path in sorted(seed_dir.glob("metrics-*.json")):
            m = json.loads(path.read_text())
            res, pid = m["RESIDUAL-TD3"]["mean"], m["PID"]["mean"]
            row = {"seed": int(seed_dir.name.split("-")[1]), "scenario": path.stem[len("metrics-"):],
                   "window_s": m["PID"]["window_s"]}
            for ch in pid["channels"]:
                r, p = res["channels"][ch]["mae_window"], pid["channels"][ch]["mae_window"]
                row[f"{ch}_mae"], row[f"{ch}_mae_pid"] = r, p
                row[f"{ch}_change"] = (r - p) / p if p > 0 else None
            row["usage_n"], row["usage_n_pid"] = res["thruster_usage_n"], pid["thruster_usage_n"]
            row["usage_change"] = (res["thruster_usage_n"] - pid["thruster_usage_n"]) / pid["thruster_usage_n"]
            rows.append(row)
    (here / f"{task}-summary.json").write_text(json.dumps(rows, indent=1) + "\n")
    chans = [k[:-4] for k in rows[0] if k.endswith("_mae")]
    head = ["seed", "scenario"] + [f"{c} MAE (PID) [change]" for c in chans] + ["usage N (PID) [change]"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [str(r["seed"]), r["scenario"]]
        for c in chans:
            ch = r[f"{c}_change"]
            cells.append(f"{r[f'{c}_mae']:.4f} ({r[f'{c}_mae_pid']:.4f}) [{'' if ch is None else f'{ch:+.0%}'}]")
        cells.append(f"{r['usage_n']:.1f} ({r['usage_n_pid']:.1f}) [{r['usage_change']:+.0%}]")
        lines.append("| " + " | ".join(cells) + " |")
    (here / f"{task}-summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main(Path(sys.argv[1]), sys.argv[2])

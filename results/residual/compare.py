"""One table over residual-TD3 variants (results/residual/NAME*): per seed, the depth error
change against the PID on the task's three paper scenarios, the worst roll/pitch error, the
thrust change, the held-out test score (generalisation.py; PID = 1), the best validation score
the RL episodes until validation first beat the PID, and whether the seed meets issue 17's
task-1 bars (depth error at most the PID's on normal and fault, at most half of it under the
current, roll and pitch error at most 0.02 rad on all three). Usage: compare.py OUT.md NAME [NAME ...]
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def meets_task1_bars(normal: float, current: float, fault: float, attitude_rad: float) -> bool:
    """Issue 17's task-1 bars, from the depth error changes against the PID (-0.5 = half its
    error) and the worst roll/pitch error: normal and fault at most the PID's, current at most
    half of it, roll and pitch at most 0.02 rad."""
    return normal <= 0 and fault <= 0 and current <= -0.5 and attitude_rad <= 0.02


def _validation(path: Path) -> tuple[float | None, int | None]:
    if not path.exists():
        return None, None
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    best = min(float(r["score"]) for r in rows) if rows else None
    first = next((int(r["episode"]) for r in rows if float(r["score"]) < 1.0), None)
    return best, first


def main(out: Path, names: list[str]) -> None:
    lines = ["| variant | seed | depth change normal / current / fault | worst roll, pitch MAE rad | "
             "thrust change | test score | best validation (episode first < 1) | beats PID on all 3 | "
             "issue bars |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name in names:
        rows = json.loads((HERE / f"{name}-summary.json").read_text())
        gen_path = HERE / f"{name}-generalisation.json"
        gen = json.loads(gen_path.read_text()) if gen_path.exists() else []
        seeds = sorted({r["seed"] for r in rows})
        wins = bars = 0
        for s in seeds:
            mine = {r["scenario"].split("-")[1]: r for r in rows if r["seed"] == s}
            ch = [mine[k]["z_change"] for k in ("normal", "current", "fault")]
            att = max(max(mine[k].get("phi_mae", 0.0), mine[k].get("theta_mae", 0.0)) for k in mine)
            usage = sum(mine[k]["usage_change"] for k in mine) / len(mine)
            test = next((g["test_score"] for g in gen if g["run"].endswith(f"seed-{s}")), None)
            best, first = _validation(HERE / name / f"seed-{s}" / "validation.csv")
            all3 = all(c <= 0 for c in ch)
            meets = meets_task1_bars(ch[0], ch[1], ch[2], att)
            wins += all3
            bars += meets
            lines.append(
                f"| {name} | {s} | {' / '.join(f'{c:+.0%}' for c in ch)} | {att:.4f} | {usage:+.0%} | "
                f"{'' if test is None else f'{test:.2f}'} | "
                f"{'' if best is None else f'{best:.2f}'} ({'' if first is None else first}) | "
                f"{'yes' if all3 else 'no'} | {'yes' if meets else 'no'} |")
        lines.append(f"| **{name}** | | **{wins} of {len(seeds)} seeds at or below the PID on all three**, "
                     f"**{bars} meet the bars** | | | | | | |")
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main(Path(sys.argv[1]), sys.argv[2:])

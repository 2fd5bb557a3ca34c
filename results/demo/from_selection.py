"""Would `uuvrl demo` (the task-1 preset trained 60 episodes) meet its bar on more seeds with
other training settings? Read off committed selection files, without training again.

A selection file (results/residual/selection.py) holds, for every validated actor a run kept,
its depth error change against the PID from the paper's start on task1-normal / -current /
-fault, and the run's own validation scores. Runs repeat each other's training bit for bit up to
any episode, so a run's pick among its episodes <= H is what a run of H episodes would have
exported. The demo's bar (issue 17): at most the PID's depth error on task1-normal and less
under task1-current.

Usage: python results/demo/from_selection.py H SELECTION.json [SELECTION.json ...]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def meets_demo_bar(normal: float, current: float) -> bool:
    """The demo's bar from depth error changes against the PID (any unit, negative is better):
    at most the PID's error on task1-normal and less under task1-current."""
    return normal <= 0 and current < 0


def picks(path: Path, horizon: int) -> list[tuple[str, int, float, float]]:
    """(seed folder, picked episode, normal change %, current change %) of each run in ``path``."""
    out = []
    for run in json.loads(path.read_text())["runs"]:
        scores = run["scores"]["run"]
        episodes = [int(e) for e in scores if int(e) <= horizon and e in run["verdicts"]]
        if not episodes:
            raise SystemExit(f"{path}: {run['run']} has no validated actor at or before episode {horizon}")
        best = min(episodes, key=lambda e: scores[str(e)])
        changes = run["verdicts"][str(best)]["changes"]
        out.append((Path(run["run"]).name, best,
                    100 * changes["task1-normal"], 100 * changes["task1-current"]))
    return out


def main(argv: list[str]) -> None:
    if len(argv) < 2:
        raise SystemExit(__doc__)
    horizon = int(argv[0])
    print(f"| selection file | seed: pick at episode <= {horizon}, normal / current % | demo bar met |")
    print("|---|---|---|")
    for name in argv[1:]:
        rows = picks(Path(name), horizon)
        met = sum(meets_demo_bar(n, c) for _, _, n, c in rows)
        cells = ", ".join(f"{s} ep {e}: {n:+.0f} / {c:+.0f}" for s, e, n, c in rows)
        print(f"| {Path(name).name} | {cells} | {met} of {len(rows)} |")


if __name__ == "__main__":
    main(sys.argv[1:])

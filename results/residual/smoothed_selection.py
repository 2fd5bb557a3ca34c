"""Does smoothing the validation score over neighbouring checkpoints pick better? (issue 17)

Post hoc, from the committed ``*-selection.json`` files of ``selection.py`` (every validated
actor of a run, its validation score under the run's rule and its depth error change against
the PID from the paper's start on task1-normal / -current / -fault). A rule here picks the
checkpoint whose mean score over a window of ``w`` validations (5 episodes apart) is lowest:
``center`` (the checkpoint and its neighbours either side) or ``trail`` (it and the ones
before). ``w = 1`` is the run's own rule (what it exported), a check that the picks match the
tables of README.md. Prints, per rule and run, how many seeds' picks meet issue 17's task-1
bars (``meets_bars``) and how many are ahead of the PID on all three scenarios.
Usage: python results/residual/smoothed_selection.py SELECTION.json [...]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

SCENARIOS = ("task1-normal", "task1-current", "task1-fault")
RULES = ((1, "center"), (3, "center"), (5, "center"), (3, "trail"), (5, "trail"))


def pick(episodes: list[int], scores: np.ndarray, width: int, mode: str) -> int:
    """The episode whose window of ``width`` validation scores has the lowest mean (the first
    of equals, as the run's rule keeps its first best)."""
    means = []
    for i in range(len(episodes)):
        lo, hi = ((max(0, i - width // 2), min(len(episodes), i + width // 2 + 1)) if mode == "center"
                  else (max(0, i - width + 1), i + 1))
        means.append(float(np.mean(scores[lo:hi])))
    return episodes[int(np.argmin(means))]


def main(paths: list[str]) -> None:
    for width, mode in RULES:
        print(f"window {width} ({mode})")
        for path in paths:
            runs = json.loads(Path(path).read_text())["runs"]
            picks, bars, ahead = [], 0, 0
            for r in runs:
                by_ep = r["scores"]["run"]
                episodes = sorted(int(e) for e in by_ep)
                e = pick(episodes, np.array([by_ep[str(k)] for k in episodes]), width, mode)
                v = r["verdicts"][str(e)]
                bars += bool(v["meets_bars"])
                ahead += bool(v["beats_pid_on_all_3"])
                change = " / ".join(f"{100 * v['changes'][s]:+.0f}" for s in SCENARIOS)
                picks.append(f"{Path(r['run']).name} ep {e}: {change}")
            print(f"  {Path(path).stem}: within every bar {bars} of {len(runs)}, ahead on all 3 "
                  f"{ahead}; " + "; ".join(picks))


if __name__ == "__main__":
    main(sys.argv[1:])

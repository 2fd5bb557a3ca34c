"""Each training seed of each learned controller over the suite: the interquartile mean of its
PID-normalised episode errors (metrics.csv's normalised_error, every scenario and episode seed of
its task) and the share of its episodes better than the PID's. The leaderboard pools a
controller's seeds; this says whether one seed carries or sinks it.
Usage: python results/benchmark/per_seed.py [results/benchmark] > results/benchmark/per_seed.md
"""

from __future__ import annotations

import csv
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
from scipy import stats


def main(folder: Path) -> None:
    errors: dict[tuple[str, str], list[float]] = defaultdict(list)
    with (folder / "metrics.csv").open(newline="") as fh:
        for r in csv.DictReader(fh):
            if r["member"]:
                errors[(r["label"], Path(r["member"]).name)].append(float(r["normalised_error"]))
    print("| controller | training seed | episodes | IQM of error / PID's | share better than the PID |")
    print("|---|---|---|---|---|")
    for (label, member), v in sorted(errors.items()):
        a = np.asarray(v)
        print(f"| {label} | {member} | {len(a)} | {stats.trim_mean(a, 0.25):.3f} | {np.mean(a < 1):.2f} |")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("results/benchmark"))

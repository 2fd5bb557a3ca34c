"""The numbers results/paper/README.md quotes for the critic warm-up ablation, from two campaign
folders: ``python results/ablation-critic-warmup/stats.py results/ablation-critic-warmup
results/paper`` (the ablation, then the campaign without the warm-up)."""

from __future__ import annotations

import csv
import json
import statistics
import sys
from pathlib import Path


def steps(run: Path) -> list[float]:
    with (run / "progress.csv").open(newline="") as fh:
        return [float(r["mean_step_reward"]) for r in csv.DictReader(fh)]


def depth(run: Path, scenario: str) -> float:
    res = json.loads((run / "result.json").read_text())
    return float(res["scenarios"][scenario]["channels"]["z"]["mae_window"])


def runs(root: Path, task: str) -> list[Path]:
    return [root / "runs" / f"{task}_algorithm-il-td3_seed-{s}" for s in range(5)]


def block(rs: list[Path], lo: int, hi: int) -> float:
    """Mean reward per step over episodes lo..hi (1-based, inclusive), mean over the runs."""
    return statistics.mean(statistics.mean(steps(r)[lo - 1:hi]) for r in rs)


def main(ablation: str, campaign: str) -> None:
    for name, root in (("warm-up", Path(ablation)), ("campaign", Path(campaign))):
        t2, t1 = runs(root, "task2"), runs(root, "task1")
        imit = [statistics.mean(steps(r)[:100]) for r in t2]
        print(f"{name} task2: imitation {min(imit):.2f} to {max(imit):.2f}; blocks "
              + ", ".join(f"{lo}-{lo + 19}: {block(t2, lo, lo + 19):.2f}" for lo in range(101, 200, 20)))
        cur = [depth(r, "task2-current") for r in t2]
        print(f"  task2-current depth per seed {[round(v, 3) for v in cur]}, mean {statistics.mean(cur):.2f}")
        print(f"{name} task1: episodes 91-120 {block(t1, 91, 120):.2f}, last 10 {block(t1, 391, 400):.2f}")
        for sc in ("task1-normal", "task1-current"):
            d = [depth(r, sc) for r in t1]
            print(f"  {sc} depth per seed {[round(v, 3) for v in d]}, mean {statistics.mean(d):.2f}, "
                  f"median {statistics.median(d):.2f}, seeds over 1 m {sum(v > 1 for v in d)}")


if __name__ == "__main__":
    main(*sys.argv[1:3])

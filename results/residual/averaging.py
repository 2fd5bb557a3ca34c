"""Does averaging a run's validated actors steady the paper-start result? (issue 17)

Post hoc, on runs trained with ``train.keep_validated_actors``: for each seed, the weights of
the K validated actors with the best validation scores (``top``) and of the last K (``last``)
are averaged into one actor (same network, uniform weights), which is flown with the run's PID
from the paper's start on the three task-1 scenarios, beside the run's own pick. No test data
chooses anything: the averaged sets come from the validation scores or the episode order.

Usage: averaging.py OUT.json K RUN/seed-N [RUN/seed-M ...]
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path
from typing import Any

import torch
from selection import _paper, _pid, _verdict, actor_sets  # results/residual/selection.py, beside this script

from uuvrl.learning.export import load_actor, save_actor
from uuvrl.learning.validation import validated_actor_path


def averaged(run: Path, episodes: list[int], dest: Path) -> Path:
    """The mean of the given episodes' kept actors, saved as ``dest``."""
    actors = [load_actor(validated_actor_path(run, e)) for e in episodes]
    states = [a.state_dict() for a in actors]
    mean = actors[0]
    mean.load_state_dict({k: torch.stack([s[k] for s in states]).mean(dim=0) for k in states[0]})
    save_actor(mean, dest)
    return dest


def main(out: Path, k: int, runs: list[Path]) -> None:
    pid = _pid()
    rows: list[dict[str, Any]] = []
    for run in runs:
        sets = actor_sets(run, [k])
        row: dict[str, Any] = {"run": str(run)}
        with tempfile.TemporaryDirectory() as tmp:
            for label, eps in sets.items():
                v = _verdict(_paper(run, averaged(run, eps, Path(tmp) / f"{len(eps)}.safetensors")), pid)
                row[label] = {"episodes": eps, **v}
                print(f"{run} {label:10s} " + " / ".join(f"{c:+.0%}" for c in v["changes"].values())
                      + f", attitude {v['attitude_rad']:.4f}, bars {v['meets_bars']}", flush=True)
        rows.append(row)
    out.write_text(json.dumps({"k": k, "pid_depth_mae_m": pid, "runs": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main(Path(sys.argv[1]), int(sys.argv[2]), [Path(p) for p in sys.argv[3:]])

"""Does averaging the actions of a run's validated actors steady the paper-start result? (issue 17)

Averaging their weights did not (averaging.py, refuted). Here the K actors stay separate and
the correction is the mean of their outputs, ``r(obs) = mean_k tanh(MLP_k(obs))`` (still in
[-1, 1], so the residual bound holds). Post hoc, on runs trained with
``train.keep_validated_actors``: for each seed, the K kept actors with the best validation
scores (``topK``) and the last K (``lastK``) are flown with the run's PID from the paper's
start on the three task-1 scenarios, beside the run's own pick. The sets come from the
validation scores or the episode order, never from the test scenarios.

Usage: ensemble.py OUT.json "K1 K2 ..." RUN/seed-N [RUN/seed-M ...]
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

import torch
from selection import _pid, _verdict, actor_sets, fly  # results/residual/selection.py, beside this script
from torch import nn

from uuvrl.experiments.evaluation import load_controller
from uuvrl.learning.export import load_actor
from uuvrl.learning.validation import validated_actor_path


class MeanActor(nn.Module):
    """The mean of several actors' outputs, with the shape attributes TorchPolicy checks."""

    def __init__(self, actors: list[nn.Module]) -> None:
        super().__init__()
        self.members = nn.ModuleList(actors)
        self.obs_dim, self.act_dim = actors[0].obs_dim, actors[0].act_dim

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.stack([a(obs) for a in self.members]).mean(dim=0)


def flown(run: Path, episodes: list[int]) -> dict[str, Any]:
    """The mean of the given episodes' kept actors, with the run's PID, on the three scenarios."""
    with tempfile.TemporaryDirectory() as tmp:
        shutil.copy(run / "policy.json", Path(tmp) / "policy.json")
        shutil.copy(validated_actor_path(run, episodes[0]), Path(tmp) / "actor.safetensors")
        loaded = load_controller(tmp)  # torch: the folder has actor.safetensors
    policy = loaded.controller.residual  # type: ignore[union-attr]
    policy.actor = MeanActor([load_actor(validated_actor_path(run, e)) for e in episodes]).eval()
    return fly(loaded)


def main(out: Path, ks: list[int], runs: list[Path]) -> None:
    pid = _pid()
    rows: list[dict[str, Any]] = []
    for run in runs:
        sets = actor_sets(run, ks)
        row: dict[str, Any] = {"run": str(run)}
        for label, eps in sets.items():
            v = _verdict(flown(run, eps), pid)
            row[label] = {"episodes": eps, **v}
            print(f"{run} {label:10s} " + " / ".join(f"{c:+.0%}" for c in v["changes"].values())
                  + f", attitude {v['attitude_rad']:.4f}, bars {v['meets_bars']}", flush=True)
        rows.append(row)
    labels = [k for k in rows[0] if k != "run"]
    summary = {label: {"within_every_bar": sum(r[label]["meets_bars"] for r in rows),
                       "ahead_on_all_3": sum(r[label]["beats_pid_on_all_3"] for r in rows),
                       "seeds": len(rows)} for label in labels}
    for label, s in summary.items():
        print(f"{label:10s} within every bar {s['within_every_bar']}/{s['seeds']}, "
              f"ahead on all 3 {s['ahead_on_all_3']}/{s['seeds']}")
    out.write_text(json.dumps({"ks": ks, "pid_depth_mae_m": pid, "summary": summary, "runs": rows},
                              indent=1) + "\n")


if __name__ == "__main__":
    main(Path(sys.argv[1]), [int(k) for k in sys.argv[2].split()], [Path(p) for p in sys.argv[3:]])

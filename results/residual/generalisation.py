"""Test score of trained runs on held-out random episodes (not the training or validation ones).

For each run folder: its exported actor flies 16 episodes of its own env (random starts and
targets, a current in 60 %, a fault in 40 %, model mismatch; uuvrl.learning.validation's
VALIDATION_DOMAIN) drawn from seed 4242, never used in training or validation, the same for every run (a run's
own validation settings, such as far starts, are not carried over); the score is
its summed tracking error over the paper PID's on the same episodes (1 = the PID, lower is
better). Usage: generalisation.py OUT.json RUN [RUN ...]
"""

from __future__ import annotations

import dataclasses
import json
import sys
import tempfile
from pathlib import Path

from uuvrl.learning.export import load_actor
from uuvrl.learning.run_folder import read_run_config
from uuvrl.learning.validation import Validator, read_validation

TEST_SEED, TEST_EPISODES = 4242, 16


def main(out: Path, runs: list[Path]) -> None:
    rows = []
    for run in runs:
        cfg = read_run_config(run)
        cfg = dataclasses.replace(cfg, train=dataclasses.replace(
            cfg.train, validation_seed=TEST_SEED, validation_episodes=TEST_EPISODES, validation_domain={},
            validation_far_start_probability=0.0, keep_validated_actors=False))
        with tempfile.TemporaryDirectory() as tmp:
            v = Validator(cfg, Path(tmp))
            v.start()
            v(load_actor(run / "actor.safetensors"), 0, 0, "test")
            row = read_validation(Path(tmp) / "validation.csv")[0]
        rows.append({"run": str(run), "test_score": float(row["score"]),
                     **{k: float(row[k]) for k in ("depth_mae_m", "attitude_mae_rad", "thrust_abs_n",
                                                   "pid_depth_mae_m", "pid_attitude_mae_rad",
                                                   "pid_thrust_abs_n")}})
        print(f"{run}: test score {rows[-1]['test_score']:.3f}")
    out.write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main(Path(sys.argv[1]), [Path(p) for p in sys.argv[2:]])

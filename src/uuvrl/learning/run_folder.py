"""The run folder that ``uuvrl train`` writes, and the one reader and writer of its files.

One seed's run folder (``RUN_DIR``; with ``train.n_seeds`` > 1 one per seed, ``RUN_DIR/seed-N``,
and the batch's ``config.yaml`` in ``RUN_DIR``):

- ``config.yaml``: the exact resolved config (:func:`read_run_config` reads it back);
- ``progress.csv``: one :class:`ProgressRow` per episode (:data:`PROGRESS_COLUMNS`; floats
  written by ``repr`` so they read back exactly, ``nan`` where a quantity was not trained);
- ``tb/``: TensorBoard events of the same numbers;
- ``checkpoint.safetensors``: the latest checkpoint (:mod:`uuvrl.learning.checkpoint`; single
  seed only);
- at the end: ``actor.safetensors``, ``actor.onnx`` and ``policy.json`` (:mod:`uuvrl.learning.export`).

Torch-free: reports and sweeps read run folders through this module.
"""

from __future__ import annotations

import csv
import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from uuvrl.learning.config import Config, config_from_dict

CONFIG_FILE = "config.yaml"
PROGRESS_FILE = "progress.csv"
CHECKPOINT_FILE = "checkpoint.safetensors"
TENSORBOARD_DIR = "tb"
PROGRESS_COLUMNS: tuple[str, ...] = (
    "episode", "env_steps", "phase", "mean_step_reward", "episode_return", "bc_loss",
    "critic_loss", "actor_loss", "mean_q", "wall_s",
)


@dataclass(frozen=True)
class ProgressRow:
    """One row of ``progress.csv``: episode (1-based), env steps so far, phase, rewards, mean
    losses and Q over the episode's updates (NaN where none), wall time since the run began, s."""

    episode: int
    env_steps: int
    phase: str
    mean_step_reward: float
    episode_return: float
    bc_loss: float
    critic_loss: float
    actor_loss: float
    mean_q: float
    wall_s: float


def seed_dir(run_dir: str | Path, seed: int) -> Path:
    """The folder of ``seed`` inside a several-seed run folder."""
    return Path(run_dir) / f"seed-{seed}"


def start_progress(path: Path) -> None:
    """A fresh ``progress.csv`` holding only the header."""
    with path.open("w", newline="") as fh:
        csv.writer(fh).writerow(PROGRESS_COLUMNS)


def append_progress(path: Path, row: ProgressRow) -> None:
    """Append one episode row (floats by ``repr``, so they read back exactly; NumPy scalars as
    plain floats, not ``np.float64(...)``)."""
    cells = [repr(float(v)) if isinstance(v, (float, np.floating)) else v
             for v in dataclasses.astuple(row)]
    with path.open("a", newline="") as fh:
        csv.writer(fh).writerow(cells)


def truncate_progress(path: Path, episodes: int) -> None:
    """Keep the header and the rows of episodes 1..``episodes`` (a resumed run continues from its
    checkpoint); written to a temporary file and moved into place."""
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    if not rows:
        raise ValueError(f"{path}: empty progress file (no header); the run folder is damaged")
    kept = [rows[0]] + [r for r in rows[1:] if r and int(r[0]) <= episodes]
    tmp = path.with_name(f".{path.name}.tmp")
    with tmp.open("w", newline="") as fh:
        csv.writer(fh).writerows(kept)
    tmp.replace(path)


def read_progress(path: str | Path) -> dict[str, np.ndarray]:
    """A run's ``progress.csv`` as columns (numbers; ``phase`` kept as text)."""
    with Path(path).open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise ValueError(f"{path}: no episodes logged")
    out: dict[str, np.ndarray] = {}
    for key in rows[0]:
        values = [r[key] for r in rows]
        try:
            out[key] = np.array([float(v) if v != "" else np.nan for v in values])
        except ValueError:
            out[key] = np.array(values)
    return out


def read_run_config(run_dir: str | Path) -> Config:
    """The resolved config saved in a run folder."""
    path = Path(run_dir) / CONFIG_FILE
    if not path.exists():
        raise FileNotFoundError(f"no {CONFIG_FILE} in run folder {run_dir}")
    data: Any = yaml.safe_load(path.read_text(encoding="utf-8"))
    try:
        return config_from_dict(data)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None

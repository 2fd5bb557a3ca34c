"""The run folder that ``uuvrl train`` writes, and the one reader and writer of its files.

One seed's run folder (``RUN_DIR``; with ``train.n_seeds`` > 1 one per seed, ``RUN_DIR/seed-N``,
and the batch's ``config.yaml`` in ``RUN_DIR``):

- ``config.yaml``: the exact resolved config (:func:`write_run_config`, :func:`read_run_config`);
- ``progress.csv``: one :class:`ProgressRow` per episode (:data:`PROGRESS_COLUMNS`; floats
  written by ``repr`` so they read back exactly, ``nan`` where a quantity was not trained);
- ``tb/``: TensorBoard events of the same numbers;
- ``checkpoint.safetensors``: the latest checkpoint (:mod:`uuvrl.learning.checkpoint`; single
  seed only);
- at the end: ``actor.safetensors``, ``actor.onnx`` and ``policy.json`` (:mod:`uuvrl.learning.export`).

Every file but ``progress.csv`` is written whole to a temporary name and renamed into place;
``progress.csv`` grows by one appended row per episode, and a resumed run rewrites it (the
rows up to its checkpoint, :func:`kept_progress`) the same way, once the resume has begun.

Torch-free: reports and sweeps read run folders through this module.
"""

from __future__ import annotations

import csv
import dataclasses
import io
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uuvrl.io import FileFormatError, atomic_path, atomic_write_text, load_yaml
from uuvrl.learning.config import Config, config_from_dict, dump_config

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
    """A fresh ``progress.csv`` holding only the header (written atomically)."""
    write_progress_rows(path, [list(PROGRESS_COLUMNS)])


def write_progress_rows(path: Path, rows: Sequence[Sequence[Any]]) -> None:
    """Replace ``progress.csv`` by ``rows`` (header first), atomically: a kill leaves the old
    file or the new one, whole."""
    buf = io.StringIO()
    csv.writer(buf).writerows(rows)
    atomic_write_text(path, buf.getvalue())


def append_progress(path: Path, row: ProgressRow) -> None:
    """Append one episode row (floats by ``repr``, so they read back exactly; NumPy scalars as
    plain floats, not ``np.float64(...)``)."""
    cells = [repr(float(v)) if isinstance(v, (float, np.floating)) else v
             for v in dataclasses.astuple(row)]
    with path.open("a", newline="") as fh:
        csv.writer(fh).writerow(cells)


def kept_progress(path: Path, episodes: int) -> list[list[str]]:
    """The header and the rows of episodes 1..``episodes`` of a run's ``progress.csv``: what a
    run resumed from its checkpoint of ``episodes`` keeps (rows after them, played past the
    checkpoint and perhaps cut short by a kill, are dropped). Reads only: the caller writes
    them back (:func:`write_progress_rows`) once the resume has begun. Raises
    :class:`~uuvrl.io.FileFormatError` naming the file and line where it is missing, empty, not
    text, has another header, or lacks a whole, numeric row of an episode up to ``episodes``."""
    damaged = "; the run folder is damaged (start a new run with --out, or restore the file)"
    if not path.is_file():
        raise FileFormatError(f"{path}: missing or not a file, but the checkpoint is at episode "
                              f"{episodes}{damaged}")
    try:
        rows = list(csv.reader(io.StringIO(path.read_text(encoding="utf-8"), newline="")))
    except UnicodeDecodeError:
        raise FileFormatError(f"{path}: not a UTF-8 text file{damaged}") from None
    except csv.Error as err:
        raise FileFormatError(f"{path}: not a CSV file ({err}){damaged}") from None
    if not rows:
        raise FileFormatError(f"{path}: empty (no header {','.join(PROGRESS_COLUMNS)}){damaged}")
    if tuple(rows[0]) != PROGRESS_COLUMNS:
        raise FileFormatError(f"{path}: line 1: header {rows[0]} is not "
                              f"{','.join(PROGRESS_COLUMNS)}{damaged}")
    kept = [rows[0]]
    for line_no, row in enumerate(rows[1:], start=2):
        if len(kept) > episodes:
            break
        if not row:
            continue
        want = len(kept)
        if len(row) != len(PROGRESS_COLUMNS) or row[0] != str(want) or not _numeric(row):
            raise FileFormatError(f"{path}: line {line_no}: expected the whole row of episode {want} "
                                  f"({len(PROGRESS_COLUMNS)} values), got {row!r}{damaged}")
        kept.append(row)
    if len(kept) <= episodes:
        raise FileFormatError(f"{path}: holds {len(kept) - 1} episodes but the checkpoint is at "
                              f"episode {episodes}{damaged}")
    return kept


def _numeric(row: Sequence[str]) -> bool:
    """Whether every column of a progress row but ``phase`` holds a number."""
    try:
        for column, cell in zip(PROGRESS_COLUMNS, row):
            if column != "phase":
                float(cell)
    except ValueError:
        return False
    return True


def read_progress(path: str | Path) -> dict[str, np.ndarray]:
    """A run's ``progress.csv`` as columns (numbers; ``phase`` kept as text); a file that is not
    UTF-8 text, or holds no episode, raises :class:`~uuvrl.io.FileFormatError` naming it."""
    try:
        with Path(path).open(newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
    except UnicodeDecodeError:
        raise FileFormatError(f"{path}: not a UTF-8 text file") from None
    except (csv.Error, IsADirectoryError) as err:
        raise FileFormatError(f"{path}: not a readable progress file ({err})") from None
    if not rows:
        raise FileFormatError(f"{path}: no episodes logged")
    out: dict[str, np.ndarray] = {}
    for key in rows[0]:
        values = [r[key] for r in rows]
        try:
            out[key] = np.array([float(v) if v != "" else np.nan for v in values])
        except (ValueError, TypeError):
            out[key] = np.array(values)
    return out


def write_run_config(cfg: Config, path: Path) -> None:
    """Write a run's ``config.yaml`` (:func:`~uuvrl.learning.config.dump_config`) atomically."""
    with atomic_path(path) as tmp:
        dump_config(cfg, tmp)


def read_run_config(run_dir: str | Path) -> Config:
    """The resolved config saved in a run folder."""
    path = Path(run_dir) / CONFIG_FILE
    if not path.exists():
        raise FileNotFoundError(f"no {CONFIG_FILE} in run folder {run_dir}")
    data: Any = load_yaml(path, "run config")
    try:
        return config_from_dict(data)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None

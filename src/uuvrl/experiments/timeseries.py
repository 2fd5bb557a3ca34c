"""``timeseries.csv``: one evaluated episode, a row per time sample; its one writer and one reader.

Columns, in this order (``EpisodeRecord.columns`` gives them):

- ``t_s``: time since the episode start, s;
- one column per state in the vehicle's order, named as the vehicle names them, in its units
  (ODIN: ``z`` m, ``phi`` and ``theta`` rad, ``w`` m/s, ``p`` and ``q`` rad/s);
- ``NAME_ref`` per reference channel: the target of state ``NAME`` (m or rad);
- ``action_NAME`` per actuated thruster: the normalised action in [-1, 1];
- ``NAME_command_n`` per thruster: the commanded thrust after saturation, N;
- ``NAME_applied_n`` per thruster: the thrust after faults, N;
- ``reward``, then ``reward_TERM`` per reward term (summing to ``reward``).

An episode of T control steps has T+1 rows: states and references at the start of each step and
after the last; the action, thrust and reward cells of the last row are empty (no step follows).
Numbers are written with 9 significant digits, an empty cell is NaN. Observations are not stored.
A gzipped copy (``timeseries.csv.gz``, as ``uuvrl report --export`` writes) reads the same.
"""

from __future__ import annotations

import csv
import gzip
import io
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from uuvrl.experiments.episode import EpisodeRecord
from uuvrl.io import FileFormatError, atomic_write_text

FILE_NAME = "timeseries.csv"
"""The file's name in an evaluation folder (``runs/RUN_ID/eval/SCENARIO/``)."""


def write_timeseries(path: str | Path, record: EpisodeRecord) -> None:
    """Write ``record`` as ``timeseries.csv`` (see the module docstring), atomically."""
    columns = record.columns()
    names = list(columns)
    rows = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    for row in rows:
        w.writerow(["" if math.isnan(v) else f"{v:.9g}" for v in row])
    atomic_write_text(path, buf.getvalue())


def read_timeseries(path: str | Path, label: str = "") -> EpisodeRecord:
    """The :class:`EpisodeRecord` stored in a ``timeseries.csv`` or ``timeseries.csv.gz`` (a zero
    column stands in for the observations); a malformed file raises
    :class:`~uuvrl.io.FileFormatError` naming the file, and the line and column where it can."""
    path = Path(path)
    head, col = _read_columns(path)
    ref_names = tuple(h[: -len("_ref")] for h in head if h.endswith("_ref"))
    if not ref_names:
        raise FileFormatError(f"{path}: no NAME_ref column; not a {FILE_NAME} (header {head})")
    first_ref = next(i for i, h in enumerate(head) if h.endswith("_ref"))
    state_names = tuple(head[1:first_ref])
    thrusters = tuple(h[: -len("_command_n")] for h in head if h.endswith("_command_n"))
    actions = tuple(h[len("action_"):] for h in head if h.startswith("action_"))
    needed = [*(f"{f}_applied_n" for f in thrusters), "reward"]
    missing = [h for h in needed if h not in col]
    if missing:
        raise FileFormatError(f"{path}: missing column(s) {missing}; not a {FILE_NAME} (header {head})")
    t = col["t_s"]
    n = len(t) - 1
    terms = {h[len("reward_"):]: col[h][:n] for h in head if h.startswith("reward_")}
    return EpisodeRecord(
        t=t, states=_matrix(col, state_names, n + 1),
        references=_matrix(col, [f"{r}_ref" for r in ref_names], n + 1),
        observations=np.zeros((n + 1, 1)), actions=_matrix(col, [f"action_{a}" for a in actions], n),
        thrust_command_n=_matrix(col, [f"{f}_command_n" for f in thrusters], n),
        thrust_applied_n=_matrix(col, [f"{f}_applied_n" for f in thrusters], n),
        rewards=col["reward"][:n], reward_terms=terms, terminated=False, truncated=True,
        state_names=state_names, reference_names=ref_names, thruster_names=thrusters,
        action_names=actions, dt=float(t[1] - t[0]) if n else 0.0, label=label)


def _matrix(col: dict[str, np.ndarray], names: Sequence[str], rows: int) -> np.ndarray:
    """The first ``rows`` values of the columns ``names``, side by side (rows, len(names))."""
    if not names:
        return np.zeros((rows, 0))
    return np.column_stack([col[name][:rows] for name in names])


def _read_columns(path: Path) -> tuple[list[str], dict[str, np.ndarray]]:
    """The header and the numeric columns of a (gzipped) CSV whose first column is ``t_s``."""
    opener = gzip.open if path.suffix == ".gz" else open
    try:
        with opener(path, "rt", newline="") as fh:
            rows = list(csv.reader(fh))
    except (gzip.BadGzipFile, EOFError, UnicodeDecodeError) as err:
        raise FileFormatError(f"{path}: not a readable {FILE_NAME}: {err}") from None
    if not rows or not rows[0]:
        raise FileFormatError(f"{path}: empty file; expected a {FILE_NAME} header starting with t_s")
    head = [h.strip() for h in rows[0]]
    if head[0] != "t_s":
        raise FileFormatError(f"{path}: line 1: the first column is {head[0]!r}, expected t_s")
    body = []
    for line_no, row in enumerate(rows[1:], start=2):
        if len(row) != len(head):
            raise FileFormatError(f"{path}: line {line_no}: {len(row)} cells, expected {len(head)}")
        values = []
        for name, cell in zip(head, row):
            try:
                values.append(float(cell) if cell.strip() else math.nan)
            except ValueError:
                raise FileFormatError(f"{path}: line {line_no}, column {name}: {cell.strip()!r} "
                                      "is not a number") from None
        body.append(values)
    if not body:
        raise FileFormatError(f"{path}: no data rows after the header")
    data = np.asarray(body, dtype=np.float64)
    return head, {name: data[:, i] for i, name in enumerate(head)}

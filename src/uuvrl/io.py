"""Small, validated file formats: thrust logs in, state logs out (CSV), written atomically."""

from __future__ import annotations

import contextlib
import csv
import hashlib
import json
import math
import os
import secrets
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray


class FileFormatError(ValueError):
    """A file does not have the expected layout; the message names the row and column."""


def read_thrust_csv(path: str | Path, thruster_names: Sequence[str]) -> NDArray[np.float64]:
    """Read a thrust log (T, n): header exactly ``F1,...,Fn`` (newtons), one row per control step.

    Every problem is reported with the file, the 1-based line number and the column name.
    """
    path = Path(path)
    names = list(thruster_names)
    with path.open(newline="") as fh:
        reader = csv.reader(fh)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise FileFormatError(f"{path}: empty file; expected a header {','.join(names)}") from None
        if header != names:
            missing = [n for n in names if n not in header]
            extra = [h for h in header if h not in names]
            detail = []
            if missing:
                detail.append(f"missing columns {missing}")
            if extra:
                detail.append(f"unexpected columns {extra}")
            if not detail:
                detail.append("columns out of order")
            raise FileFormatError(
                f"{path}: line 1: header {header} does not match the vehicle's thrusters: "
                f"{'; '.join(detail)}; expected exactly {','.join(names)}"
            )
        rows: list[list[float]] = []
        for line_no, row in enumerate(reader, start=2):
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != len(names):
                raise FileFormatError(
                    f"{path}: line {line_no}: {len(row)} values, expected {len(names)} ({','.join(names)})"
                )
            values = []
            for name, cell in zip(names, row):
                try:
                    v = float(cell)
                except ValueError:
                    raise FileFormatError(
                        f"{path}: line {line_no}, column {name}: {cell.strip()!r} is not a number"
                    ) from None
                if not math.isfinite(v):
                    raise FileFormatError(
                        f"{path}: line {line_no}, column {name}: {cell.strip()!r} is not finite"
                    )
                values.append(v)
            rows.append(values)
    if not rows:
        raise FileFormatError(f"{path}: no data rows after the header")
    return np.asarray(rows, dtype=np.float64)


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file and a rename (never half-written)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", newline="") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_json(path: str | Path, error: type[ValueError] = FileFormatError) -> Any:
    """The data of a JSON file. A missing file raises FileNotFoundError; a folder, a file that is
    not UTF-8 text or not valid JSON raises ``error`` (a ValueError) naming the file and, for
    JSON, the line and column."""
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"no such file: {p}")
    if not p.is_file():
        raise error(f"{p}: is a folder, not a JSON file")
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise error(f"{p}: not a UTF-8 text file") from None
    except json.JSONDecodeError as err:
        raise error(f"{p}: not valid JSON ({err.msg} at line {err.lineno}, column {err.colno})") from None


def write_json(path: str | Path, data: Any) -> None:
    """Write ``data`` as indented JSON, atomically; numpy arrays and scalars become lists/numbers."""
    atomic_write_text(path, json.dumps(data, indent=2, default=_json_default) + "\n")


def _json_default(obj: Any) -> Any:
    if hasattr(obj, "tolist"):
        return obj.tolist()
    raise TypeError(f"{type(obj).__name__} is not JSON serialisable")


def write_table_csv(path: str | Path, header: Sequence[str], rows: NDArray[np.float64]) -> None:
    """Write a numeric table with a header, atomically, with full float precision."""
    lines = [",".join(header)]
    lines.extend(",".join(repr(float(v)) for v in row) for row in np.asarray(rows))
    atomic_write_text(path, "\n".join(lines) + "\n")


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A fresh temporary name beside ``path`` for a writer that takes a file name (safetensors,
    ONNX, YAML dumpers); moved onto ``path`` when the block ends, removed if it raises, so
    ``path`` is always either its old self or the whole new file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file and a rename (never half-written)."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def sha256_hex(data: bytes) -> str:
    """The SHA-256 of ``data`` as 64 lower-case hex digits (the checksums in run folders)."""
    return hashlib.sha256(data).hexdigest()


def check_path_name(name: Any, what: str) -> str:
    """``name`` if it is a single plain file or folder name, safe as one component of an output
    path; a ValueError naming ``what`` for anything that could leave the output folder (empty,
    ``.``, ``..``, path separators, NUL) or that is not text."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"{what} must be a non-empty name, got {name!r}")
    seps = {"/", "\\", "\0", os.sep, *(x for x in (os.altsep,) if x)}
    if name in (".", "..") or any(s in name for s in seps):
        raise ValueError(f"{what} {name!r} must be a plain name (no path separators, not '.' or "
                         "'..'): it names a folder inside the output folder")
    return name

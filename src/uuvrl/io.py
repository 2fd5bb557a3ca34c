"""Small, validated file formats: thrust logs in, state logs out (CSV), written atomically; the
one YAML reader (:func:`load_yaml`: duplicated keys refused, every error naming the file)."""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import math
import os
import re
import secrets
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray


class FileFormatError(ValueError):
    """A file does not have the expected layout; the message names the row and column."""


MAX_ABS_THRUST_N = 1e6
"""Largest thrust magnitude a thrust log may hold, N (the simulator saturates to the vehicle's
limits; a value beyond this is a typo, not a command)."""


def read_thrust_csv(path: str | Path, thruster_names: Sequence[str]) -> NDArray[np.float64]:
    """Read a thrust log (T, n): header exactly ``F1,...,Fn`` (newtons), one row per control step.

    Every problem is reported with the file, the 1-based line number and the column name.
    """
    path = Path(path)
    names = list(thruster_names)
    text = read_text(path, "thrust log")
    with io.StringIO(text, newline="") as fh:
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
                if abs(v) > MAX_ABS_THRUST_N:
                    raise FileFormatError(
                        f"{path}: line {line_no}, column {name}: {cell.strip()!r} N is beyond any "
                        f"thruster; allowed: within +/-{MAX_ABS_THRUST_N:g} N"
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
    try:
        text = read_text(p, "JSON file")
    except FileFormatError as err:
        raise error(str(err)) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise error(f"{p}: not valid JSON ({err.msg} at line {err.lineno}, column {err.colno})") from None
    except RecursionError:
        raise error(f"{p}: JSON nested too deeply") from None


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


MAX_TEXT_BYTES = 64 * 2**20
"""Largest text file (configs, scenarios, grids, logs) the readers take, bytes."""


def read_text(path: str | Path, what: str = "file") -> str:
    """The UTF-8 text of a file. A missing path raises FileNotFoundError naming it; a folder, a
    device or fifo, a file over :data:`MAX_TEXT_BYTES` or one that is not UTF-8 text raises
    :class:`FileFormatError` naming the file and ``what`` it should have been."""
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{what} {p} does not exist")
    if p.is_dir():
        raise FileFormatError(f"{p}: is a folder, expected a {what}")
    if p.is_file() and p.stat().st_size > MAX_TEXT_BYTES:
        raise FileFormatError(f"{p}: {p.stat().st_size} bytes; a {what} may hold at most "
                              f"{MAX_TEXT_BYTES} bytes")
    with p.open("rb") as fh:  # a fifo or device is read to at most the limit
        data = fh.read(MAX_TEXT_BYTES + 1)
    if len(data) > MAX_TEXT_BYTES:
        raise FileFormatError(f"{p}: more than {MAX_TEXT_BYTES} bytes; not a {what}")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise FileFormatError(f"{p}: not UTF-8 text (byte {err.start}); expected a {what}") from None
    if "\x00" in text:
        raise FileFormatError(f"{p}: holds NUL bytes (a binary file?); expected a {what}")
    return text


_FLOAT_1_2 = re.compile(r"^[-+]?(?:[0-9][0-9_]*)?(?:\.[0-9_]*)?[eE][-+]?[0-9]+$")
"""YAML 1.2 floats that YAML 1.1 (PyYAML) reads as text: ``1e-4``, ``3E5`` (no dot)."""


class StrictYamlLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses a key given twice in one mapping (instead of keeping
    the last) and reads ``1e-4`` as the number it looks like (YAML 1.2)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                hash(key)
            except TypeError:
                raise yaml.constructor.ConstructorError(
                    None, None, f"a mapping key must be a plain value, got {key!r}",
                    key_node.start_mark) from None
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} is given twice (lines {seen[key]} and "
                    f"{key_node.start_mark.line + 1}); give each key once", key_node.start_mark)
            seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep=deep)


StrictYamlLoader.yaml_implicit_resolvers = {
    k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
StrictYamlLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_1_2, list("-+0123456789."))


def load_yaml(source: str | Path, what: str, *, text: str | None = None, empty_ok: bool = False
              ) -> Any:
    """The data of a YAML file ``source`` (or of ``text``, with ``source`` naming it in errors).

    Every problem raises :class:`FileFormatError` naming ``source`` and ``what`` it is: not UTF-8,
    not valid YAML (with line and column), a key given twice, nesting too deep, and, unless
    ``empty_ok``, an empty document (0 bytes, only comments, ``/dev/null``). A missing file
    raises FileNotFoundError."""
    if text is None:
        text = read_text(source, what)
    try:
        data = yaml.load(text, Loader=StrictYamlLoader)  # a SafeLoader subclass
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        why = err.problem or err.context or "syntax error"
        raise FileFormatError(f"{source}: not valid YAML{where}: {why}") from None
    except yaml.YAMLError as err:
        raise FileFormatError(f"{source}: not valid YAML: {err}") from None
    except RecursionError:
        raise FileFormatError(f"{source}: YAML nested too deeply") from None
    if data is None and not empty_ok:
        raise FileFormatError(f"{source}: empty {what} (no settings, only comments or nothing); "
                              "give at least one key")
    return data

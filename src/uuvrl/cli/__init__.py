"""The ``uuvrl`` command: one subcommand per module of this package.

Each submodule ``uuvrl.cli.<name>`` defines ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args) -> int``; the dispatcher finds them, so adding a command is adding a module.

:func:`main` is the one error boundary: an expected failure (bad input, a missing or unreadable
file, a simulation that went non-finite) prints one line ``uuvrl CMD: error: ...`` and exits 2;
anything else prints one line saying it is an internal error and exits 1; Ctrl-C exits 130. The
traceback is shown only with ``--debug`` (before or after the command) or ``UUVRL_DEBUG=1``.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import pkgutil
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

DEBUG_ENV = "UUVRL_DEBUG"
"""Environment variable that, set to 1, shows the traceback of any failure (as ``--debug``)."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="uuvrl",
        description="Underwater-vehicle motion control: simulator, PID experts, IL-TD3/TD3/DDPG.",
    )
    from uuvrl import __version__

    parser.add_argument("--version", action="version", version=f"uuvrl {__version__}")
    parser.add_argument("--debug", action="store_true",
                        help=f"show the Python traceback of a failure (or set {DEBUG_ENV}=1)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        p = sub.add_parser(info.name.replace("_", "-"), help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                       help=f"show the Python traceback of a failure (or set {DEBUG_ENV}=1)")
        p.set_defaults(_run=module.run)
    return parser


def command_line(name: str) -> str:
    """The command as typed (``uuvrl NAME ARGS...``, shell-quoted) when this process was started
    as ``uuvrl NAME ...``; "" otherwise (called from Python), for the files that record it."""
    import shlex

    if sys.argv[1:2] != [name]:
        return ""
    return shlex.join(["uuvrl", *sys.argv[1:]])


class CLIError(Exception):
    """A user error: printed as ``uuvrl CMD: error: ...`` with exit code 2, no traceback."""


def _library_error(err: BaseException) -> bool:
    """Errors of the file libraries the readers call (a damaged safetensors or ONNX file)."""
    module = type(err).__module__ or ""
    return module.split(".")[0] in ("safetensors", "onnx", "onnxruntime", "google")


EXPECTED: tuple[type[BaseException], ...] = (
    CLIError, ValueError, OSError, ArithmeticError, RecursionError, IndexError, KeyError,
    MemoryError,
)
"""What bad input can raise: ValueError (with ScenarioError, FileFormatError, JSON and decode
errors), OSError (missing file, a folder where a file belongs, permissions), ArithmeticError
(SimulationError, OverflowError, ZeroDivisionError), RecursionError, IndexError / KeyError (a
reader's missing entry), MemoryError (sizes too large); YAML errors come as FileFormatError."""


def error_message(err: BaseException) -> str:
    """One line for an expected failure: the message, with the file of an OSError."""
    if isinstance(err, KeyError) and err.args:
        text = str(err.args[0])
    elif isinstance(err, OSError) and err.strerror and err.filename is not None:
        text = f"{err.filename}: {err.strerror.lower()}"
    elif isinstance(err, RecursionError):
        text = "input nested too deeply (recursion limit reached)"
    elif isinstance(err, MemoryError):
        text = "out of memory: a size or count in the input is too large"
    elif isinstance(err, (OverflowError, ZeroDivisionError)):
        text = f"a value is out of range ({type(err).__name__}: {err})"
    else:
        text = str(err) or type(err).__name__
    return "; ".join(line.strip() for line in text.splitlines() if line.strip())


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    # the command line to start again with (``uuvrl train`` may restart itself, see there);
    # None when called in-process with an argv of its own (tests, scripts)
    args._restart_argv = list(sys.argv[1:]) if argv is None else None
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    debug = bool(getattr(args, "debug", False)) or os.environ.get(DEBUG_ENV, "") not in ("", "0")
    try:
        return int(args._run(args) or 0)
    except KeyboardInterrupt:
        if debug:
            raise
        print(f"uuvrl {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as err:
        if debug:
            raise
        if isinstance(err, EXPECTED) or _library_error(err):
            print(f"uuvrl {args.command}: error: {error_message(err)}", file=sys.stderr)
            return 2
        print(f"uuvrl {args.command}: internal error: {type(err).__name__}: "
              f"{error_message(err)[:300]}; rerun with --debug (or {DEBUG_ENV}=1) for the "
              "traceback, and report it", file=sys.stderr)
        return 1


# ---- argparse types: bad option values fail as usage errors naming the option ----------------
def positive_int(limit: int = 10_000) -> Callable[[str], int]:
    """An argparse type: an integer in [1, limit]."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number (1..{limit})") from None
        if not 1 <= value <= limit:
            raise argparse.ArgumentTypeError(f"{value} is out of range: give 1..{limit}")
        return value
    parse.__name__ = "positive integer"
    return parse


def bounded_float(lo: float, hi: float, lo_open: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number in [lo, hi] (``(lo, hi]`` with ``lo_open``)."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        low_ok = value > lo if lo_open else value >= lo
        if not (math.isfinite(value) and low_ok and value <= hi):
            raise argparse.ArgumentTypeError(
                f"{text} is out of range: give a finite number in {'(' if lo_open else '['}{lo:g}, {hi:g}]")
        return value
    parse.__name__ = "number"
    return parse


def _device(path: Path) -> bool:
    """``/dev/null`` or another path under ``/dev`` (never an output)."""
    resolved = path.resolve()
    return resolved == Path(os.devnull).resolve() or resolved.parts[:2] == ("/", "dev")


def check_out_folder(path: Path, flag: str = "--out") -> Path:
    """``path`` as an output folder: refused if it exists and is not a folder (a file,
    ``/dev/null``), before any work starts."""
    if _device(path):
        raise CLIError(f"{flag} {path}: a device, not a folder; give a folder (new or existing)")
    if path.exists() and not path.is_dir():
        raise CLIError(f"{flag} {path}: exists and is not a folder; give a folder (new or existing)")
    for parent in path.absolute().parents:
        if parent.exists():
            if not parent.is_dir():
                raise CLIError(f"{flag} {path}: {parent} is not a folder")
            break
    return path


def check_out_file(path: Path, flag: str = "--out") -> Path:
    """``path`` as an output file: refused if it is a folder or not a regular file (``/dev/null``,
    a device), or if its folder is a file, before any work starts."""
    if _device(path) or (path.exists() and not path.is_file()):
        raise CLIError(f"{flag} {path}: exists and is not a regular file; give a file path")
    if path.parent.exists() and not path.parent.is_dir():
        raise CLIError(f"{flag} {path}: {path.parent} is not a folder")
    return path


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

"""The ``uuvrl`` command: one subcommand per module of this package.

Each submodule ``uuvrl.cli.<name>`` defines ``HELP`` (one line), ``add_arguments(parser)`` and
``run(args) -> int``; the dispatcher finds them, so adding a command is adding a module.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="uuvrl",
        description="Underwater-vehicle motion control: simulator, PID experts, IL-TD3/TD3/DDPG.",
    )
    from uuvrl import __version__

    parser.add_argument("--version", action="version", version=f"uuvrl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        p = sub.add_parser(info.name.replace("_", "-"), help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


class CLIError(Exception):
    """A user error: printed as ``uuvrl: error: ...`` with exit code 2, no traceback."""


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    # the command line to start again with (``uuvrl train`` may restart itself, see there);
    # None when called in-process with an argv of its own (tests, scripts)
    args._restart_argv = list(sys.argv[1:]) if argv is None else None
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except (CLIError, ValueError, FileNotFoundError, KeyError) as err:
        msg = err.args[0] if isinstance(err, KeyError) and err.args else err
        print(f"uuvrl {args.command}: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

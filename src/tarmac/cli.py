"""``tarmac`` command line: a thin argparse layer over the library.

Each sub-command lives in its own module under :mod:`tarmac.commands` and exposes
``register(subparsers)``, which adds its parser and sets ``func(args) -> int``.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from tarmac import __version__
from tarmac.errors import TarmacError

#: Commands listed first by ``tarmac --help``, in this order (the main job, then the camera
#: and remap tools); every other module of :mod:`tarmac.commands` follows by name, so a new
#: command is one new module and no edit here.
FIRST = ["demo", "calibrate", "table", "undistort", "rectify", "synth", "scene", "show"]


def command_modules() -> list[str]:
    """Names of the sub-command modules under :mod:`tarmac.commands`, in help order."""
    import pkgutil  # noqa: PLC0415

    import tarmac.commands as pkg  # noqa: PLC0415

    found = sorted(m.name for m in pkgutil.iter_modules(pkg.__path__) if not m.name.startswith("_"))
    return [n for n in FIRST if n in found] + [n for n in found if n not in FIRST]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tarmac",
        description="All-weather multispectral vision: FPGA cores, golden models, host tools.",
    )
    parser.add_argument("--version", action="version", version=f"tarmac {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in command_modules():
        importlib.import_module(f"tarmac.commands.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except TarmacError as exc:
        print(f"tarmac {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"tarmac {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

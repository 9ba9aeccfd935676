"""The ``tarmac`` sub-commands, one module each; ``register(sub)`` adds its parser to the CLI.
What every command's parser shares lives here."""

from __future__ import annotations

import argparse


def add_command(sub, name: str, help: str, doc: str | None) -> argparse.ArgumentParser:
    """The parser of sub-command ``name``: one line of ``help`` in the command list, the
    module's docstring ``doc`` as the description, printed as written."""
    return sub.add_parser(name, help=help, description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)


def frame_range(text: str) -> tuple[int, int | None]:
    """``--frames A:B`` (either side may be empty): ``(A or 0, B or None)``."""
    try:
        a, _, b = text.partition(":")
        return int(a or 0), (int(b) if b else None)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected A:B frame numbers, got {text!r}") from None

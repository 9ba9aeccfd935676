"""One entry point per core: run a stage on the golden model or on the simulated RTL.

``run(core, inputs, settings, backend="model" | "rtl")`` is how every command (and the
coming ``tarmac run`` pipeline) applies a core, so model and RTL are chosen the same way for
every stage::

    from tarmac import stages
    out, info = stages.run("remap", {"frame": img, "table": table},
                           {"n_lines": 256, "fill": 0}, backend="rtl")

A core takes part by having a module ``tarmac/stages/<name>.py`` (``<name>`` is the core's
Tarmac name with ``/`` as ``_``: ``remap``, ``common_line_buffer``); nothing else lists it.
The module defines

``INPUTS``
    tuple of the input names ``run`` requires (arrays: frames, tables, ...);
``SETTINGS``
    dict of the settings it accepts and their defaults (``run`` fills in the defaults and
    rejects any other name);
``model(inputs, settings) -> (out, info)``
    the bit-exact golden model (``tarmac.models.<core>``);
``rtl(inputs, settings) -> (out, info)``
    the RTL under Verilator (``tarmac.sim``), same ``out`` bit for bit;
``warm_up(inputs, settings)`` (optional)
    load the model's compiled kernels, so that a timing of ``run`` excludes them.

``run`` turns a model's ``ValueError`` into a :class:`TarmacError`, a missing RTL wrapper
into a clear message, and an RTL build or simulation failure into one line.
"""

from __future__ import annotations

import importlib
import os
import pkgutil
from collections.abc import Mapping
from dataclasses import dataclass
from types import ModuleType
from typing import Any

from tarmac.errors import TarmacError

BACKENDS = ("model", "rtl")


@dataclass(frozen=True)
class Stage:
    """A core's entry point: its module and what it takes."""

    core: str
    module: ModuleType
    inputs: tuple[str, ...]
    settings: dict[str, Any]


def _module_name(core: str) -> str:
    return core.replace("/", "_")


_LISTED: dict = {}


def list_stages() -> list[str]:
    """Names of the cores that have an entry point (module names, ``_`` for ``/``).

    Kept per search path and the folders' modification times: ``tarmac run`` calls a stage
    about ten times a frame, and a folder scan each time cost ~2 ms per frame."""
    try:
        key = tuple((p, os.stat(p).st_mtime_ns) for p in __path__)
    except OSError:
        key = None
    names = _LISTED.get(key) if key is not None else None
    if names is None:
        names = sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))
        if key is not None:
            _LISTED.clear()
            _LISTED[key] = names
    return list(names)


def get_stage(core: str) -> Stage:
    """The entry point of ``core``; TarmacError when it has none or it is incomplete."""
    name = _module_name(core)
    if name not in list_stages():
        raise TarmacError(f"no stage {core!r} (stages: {', '.join(list_stages()) or 'none'})")
    mod = importlib.import_module(f"{__name__}.{name}")
    missing = [a for a in ("INPUTS", "SETTINGS", "model", "rtl") if not hasattr(mod, a)]
    if missing:
        raise TarmacError(f"stage module {mod.__name__} lacks {', '.join(missing)}")
    return Stage(core, mod, tuple(mod.INPUTS), dict(mod.SETTINGS))


def _checked(stage: Stage, inputs: Mapping[str, Any], settings: Mapping[str, Any] | None,
             backend: str) -> dict[str, Any]:
    if backend not in BACKENDS:
        raise TarmacError(f"backend must be one of {', '.join(BACKENDS)} (got '{backend}')")
    absent = [k for k in stage.inputs if k not in inputs]
    extra = [k for k in inputs if k not in stage.inputs]
    if absent or extra:
        raise TarmacError(f"stage {stage.core!r} takes inputs {', '.join(stage.inputs)}"
                          + (f"; missing: {', '.join(absent)}" if absent else "")
                          + (f"; unknown: {', '.join(extra)}" if extra else ""))
    settings = dict(settings or {})
    unknown = [k for k in settings if k not in stage.settings]
    if unknown:
        raise TarmacError(f"stage {stage.core!r} has no setting {', '.join(unknown)} "
                          f"(settings: {', '.join(stage.settings) or 'none'})")
    return {**stage.settings, **settings}


def run(core: str, inputs: Mapping[str, Any], settings: Mapping[str, Any] | None = None,
        backend: str = "model") -> tuple[Any, dict]:
    """Apply ``core`` to ``inputs`` with ``settings`` on ``backend``; return ``(out, info)``.

    Raises
    ------
    TarmacError
        Unknown core, backend, input or setting; bad input (the model's ``ValueError`` or the
        RTL wrapper's own checks); the RTL wrapper missing; a build or simulation failure
        (its first line; the full message is the exception's ``__cause__``).
    """
    stage = get_stage(core)
    full = _checked(stage, inputs, settings, backend)
    if backend == "model":
        try:
            return stage.module.model(dict(inputs), full)
        except ValueError as exc:
            raise TarmacError(str(exc)) from None
    try:
        return stage.module.rtl(dict(inputs), full)
    except TarmacError:
        raise
    except ImportError as exc:
        raise TarmacError(f"--backend rtl needs the RTL simulation wrapper {exc.name}, "
                          f"which is not available ({exc})") from None
    except Exception as exc:  # build or simulation failure: one line for the user
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise TarmacError(f"the RTL backend failed: {first}") from exc


def warm_up(core: str, inputs: Mapping[str, Any], settings: Mapping[str, Any] | None = None,
            backend: str = "model") -> None:
    """Load the model's compiled kernels for inputs like these (no-op for the RTL)."""
    stage = get_stage(core)
    full = _checked(stage, inputs, settings, backend)
    if backend == "model" and hasattr(stage.module, "warm_up"):
        stage.module.warm_up(dict(inputs), full)

"""Core descriptions: the FuseSoC CAPI2 ``.core`` file next to each core's RTL.

Every core and common block is described once, in ``rtl/<folder>/tarmac_<block>.core``
(format in docs/harness.md, "Core description (.core)"). This module finds them by glob
(``**/*.core`` under a root, ``rtl/`` by default), parses them with PyYAML (FuseSoC itself
is not needed for Tarmac's own flows) and answers what the flows ask:

* :func:`list_cores` / :func:`get_core`: the cores, by Tarmac name (``remap``,
  ``common/skid_buffer``) or by VLNV (``tarmac:core:remap``, version optional);
* :func:`core_sources`: the core's files and those of its dependencies, dependencies first;
* ``Core.top``, ``Core.syn_configs`` (``syn_<config>`` targets: parameters and the
  ``tarmac synth`` targets to run), ``Core.test_configs`` (``test_<config>`` targets);
* :func:`syn_jobs`: every (core, configuration, synthesis target) that
  ``syn/run_reports.sh`` runs.

The Tarmac name comes from the VLNV: ``tarmac:core:<name>`` is ``<name>``, any other
library ``tarmac:<lib>:<name>`` is ``<lib>/<name>`` (the common blocks are
``tarmac:common:<block>`` = ``common/<block>``, the names the synthesis reports use).

A malformed file, an unknown dependency, a missing source and a dependency cycle are
:class:`~tarmac.errors.TarmacError` with the file named.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from tarmac.errors import TarmacError
from tarmac.paths import RTL_DIR

#: ``tarmac synth`` targets (Virtex-6 resources, ECP5 place and route).
SYN_TARGETS = ("xc6v", "ecp5")

#: File types that are HDL sources for the simulator and synthesis (CAPI2 names).
SOURCE_TYPES = ("systemVerilogSource", "verilogSource")

_SYN_PREFIX = "syn_"
_TEST_PREFIX = "test_"
#: The CAPI2 ``tools`` entry that holds what FuseSoC has no field for.
_TARMAC_TOOL = "tarmac"
_VLNV_RE = re.compile(r"^[<>=~^!]*([^:\s]+):([^:\s]+):([^:\s]+)(?::([^:\s]+))?$")


@dataclass(frozen=True)
class SynConfig:
    """One synthesis configuration: the ``syn_<name>`` target of a core."""

    name: str
    params: dict[str, int | str]
    #: ``tarmac synth --target`` values this configuration is reported on.
    targets: tuple[str, ...] = SYN_TARGETS
    description: str = ""
    #: Targets of ``targets`` whose report is not committed yet (``tools.tarmac.pending``):
    #: ``syn/run_reports.sh`` still runs them; the report check does not expect them.
    pending: tuple[str, ...] = ()
    #: Extra ``nextpnr-ecp5`` options for this configuration (``tools.tarmac.nextpnr``, e.g.
    #: ``[--router, router2]``), appended to the flow's own; empty for most configurations.
    nextpnr: tuple[str, ...] = ()


#: nextpnr options the flow sets itself (device, files, seed, clock target, threads):
#: a configuration's ``tools.tarmac.nextpnr`` may not repeat or override them.
FLOW_NEXTPNR_OPTIONS = frozenset({
    "--12k", "--25k", "--45k", "--85k", "--um-25k", "--um-45k", "--um-85k", "--um5g-25k",
    "--um5g-45k", "--um5g-85k", "--package", "--speed", "--out-of-context", "--json",
    "--freq", "--seed", "--timing-allow-fail", "--threads", "--report", "-l", "--log",
    "--textcfg", "--write", "-o", "--quiet", "-q",
})


@dataclass(frozen=True)
class Core:
    """A parsed ``.core`` file."""

    name: str  # Tarmac name: "remap", "common/skid_buffer"
    vlnv: str  # "tarmac:core:remap:0.1.0"
    path: Path
    description: str
    top: str
    #: This core's own source files (in order), without its dependencies.
    files: tuple[Path, ...]
    #: Dependencies as ``vendor:library:name`` (version dropped).
    depends: tuple[str, ...]
    syn_configs: dict[str, SynConfig] = field(default_factory=dict)
    default_config: str = "default"
    #: Test configuration name -> parameters (``test_<name>`` targets).
    test_configs: dict[str, dict[str, int | str]] = field(default_factory=dict)
    #: Declared parameters (the CAPI2 ``parameters`` section).
    parameters: dict[str, dict] = field(default_factory=dict)

    @property
    def vln(self) -> str:
        """``vendor:library:name`` (the VLNV without its version)."""
        return ":".join(self.vlnv.split(":")[:3])

    def config_params(self, config: str) -> dict[str, int | str]:
        """Parameters of a synthesis configuration; ``default`` is the module's own."""
        if config == "default" and config not in self.syn_configs:
            return {}
        try:
            return dict(self.syn_configs[config].params)
        except KeyError:
            names = ", ".join(self.syn_configs) or "none"
            raise TarmacError(f"core {self.name!r} has no synthesis configuration {config!r} "
                              f"(known: {names}; see {self.path})") from None

    def test_params(self, config: str) -> dict[str, int | str]:
        """Parameters of a test configuration (``test_<config>`` in the .core)."""
        try:
            return dict(self.test_configs[config])
        except KeyError:
            names = ", ".join(self.test_configs) or "none"
            raise TarmacError(f"core {self.name!r} has no test configuration {config!r} "
                              f"(known: {names}; see {self.path})") from None


# ------------------------------------------------------------------------------ parsing


def tarmac_name(vlnv: str) -> str:
    """``tarmac:core:remap[:v]`` -> ``remap``; ``tarmac:common:x[:v]`` -> ``common/x``."""
    m = _VLNV_RE.match(vlnv.strip())
    if not m:
        raise TarmacError(f"{vlnv!r} is not a VLNV (vendor:library:name[:version])")
    _vendor, library, name, _version = m.groups()
    return name if library == "core" else f"{library}/{name}"


def _vln(text: str) -> str:
    m = _VLNV_RE.match(text.strip())
    if not m:
        raise TarmacError(f"{text!r} is not a VLNV (vendor:library:name[:version])")
    return ":".join(m.groups()[:3])


def _file_entries(path: Path, fs_name: str, fs: dict) -> list[Path]:
    default_type = fs.get("file_type")
    out = []
    for entry in fs.get("files") or []:
        opts: dict = {}
        if isinstance(entry, dict):
            if len(entry) != 1:
                raise TarmacError(f"{path}: fileset {fs_name!r}: a file entry must be a name "
                                  f"or {{name: {{options}}}}, got {entry!r}")
            (name, opts), = entry.items()
            opts = opts or {}
        else:
            name = entry
        if not isinstance(name, str):
            raise TarmacError(f"{path}: fileset {fs_name!r}: file {name!r} is not a path")
        ftype = opts.get("file_type", default_type)
        if ftype not in SOURCE_TYPES or opts.get("is_include_file"):
            continue
        f = (path.parent / name).resolve()
        if not f.is_file():
            raise TarmacError(f"{path}: fileset {fs_name!r} lists {name}, which does not exist")
        out.append(f)
    return out


def _params(path: Path, target: str, items, declared: dict) -> dict[str, int | str]:
    if items is None:
        return {}
    if not isinstance(items, list):
        raise TarmacError(f"{path}: target {target!r}: parameters must be a list of NAME=VALUE")
    out: dict[str, int | str] = {}
    for it in items:
        if not isinstance(it, str) or "=" not in it:
            raise TarmacError(f"{path}: target {target!r}: parameter {it!r} is not NAME=VALUE")
        k, v = (s.strip() for s in it.split("=", 1))
        if k not in declared:
            raise TarmacError(f"{path}: target {target!r}: parameter {k} is not declared in "
                              "the 'parameters' section")
        if declared[k].get("datatype") in ("int", "bool"):
            try:
                out[k] = int(v, 0)
            except ValueError:
                raise TarmacError(f"{path}: target {target!r}: {k}={v} is not an integer") from None
        else:
            out[k] = v
    return out


def _nextpnr_args(path: Path, target: str, items, targets: tuple[str, ...]) -> tuple[str, ...]:
    """``tools.tarmac.nextpnr``: a list of strings (options and their values), ECP5 only."""
    if items is None:
        return ()
    where = f"{path}: target {target!r}: tools.{_TARMAC_TOOL}.nextpnr"
    if not isinstance(items, list) or not all(isinstance(x, str) and x.strip() for x in items):
        raise TarmacError(f"{where} must be a list of non-empty strings, got {items!r}")
    if "ecp5" not in targets:
        raise TarmacError(f"{where}: the configuration is not run on ecp5 (targets {list(targets)})")
    if not items[0].startswith("-"):
        raise TarmacError(f"{where}: {items[0]!r} is not an option (options start with '-')")
    clash = [x for x in items if x.split("=", 1)[0] in FLOW_NEXTPNR_OPTIONS]
    if clash:
        raise TarmacError(f"{where}: {', '.join(clash)} is set by the flow itself")
    return tuple(items)


def parse_core(path: Path) -> Core:
    """Parse one ``.core`` file (CAPI2); raise TarmacError naming the file when malformed."""
    path = Path(path).resolve()
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise TarmacError(f"cannot read {path}: {exc}") from None
    if not text.lstrip().startswith("CAPI=2:"):
        raise TarmacError(f"{path}: not a CAPI2 core description (first line must be 'CAPI=2:')")
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise TarmacError(f"{path}: YAML error: {exc}".replace("\n", " ")) from None
    if not isinstance(doc, dict) or not isinstance(doc.get("name"), str):
        raise TarmacError(f"{path}: no 'name: vendor:library:name:version'")
    vlnv = doc["name"]
    try:
        name = tarmac_name(vlnv)
    except TarmacError as exc:
        raise TarmacError(f"{path}: name: {exc}") from None
    declared = doc.get("parameters") or {}
    filesets = doc.get("filesets") or {}
    targets = doc.get("targets") or {}
    if not isinstance(declared, dict) or not isinstance(filesets, dict) \
            or not isinstance(targets, dict):
        raise TarmacError(f"{path}: 'parameters', 'filesets' and 'targets' must be mappings")
    default = targets.get("default")
    if not isinstance(default, dict) or not default.get("toplevel"):
        raise TarmacError(f"{path}: no 'default' target with a 'toplevel'")
    top = default["toplevel"]
    files: list[Path] = []
    depends: list[str] = []
    for fs_name in default.get("filesets") or []:
        fs = filesets.get(fs_name)
        if not isinstance(fs, dict):
            raise TarmacError(f"{path}: target 'default' uses fileset {fs_name!r}, "
                              "which is not defined")
        files += _file_entries(path, fs_name, fs)
        for d in fs.get("depend") or []:
            try:
                depends.append(_vln(str(d)))
            except TarmacError as exc:
                raise TarmacError(f"{path}: fileset {fs_name!r}: depend: {exc}") from None
    syn: dict[str, SynConfig] = {}
    tests: dict[str, dict[str, int | str]] = {}
    default_cfgs = []
    for tname, t in targets.items():
        if not isinstance(t, dict):
            raise TarmacError(f"{path}: target {tname!r} must be a mapping")
        if t.get("toplevel", top) != top:
            raise TarmacError(f"{path}: target {tname!r} has toplevel {t['toplevel']!r}, "
                              f"the core's is {top!r}")
        tarmac = (t.get("tools") or {}).get(_TARMAC_TOOL) or {}
        if not isinstance(tarmac, dict):
            raise TarmacError(f"{path}: target {tname!r}: tools.{_TARMAC_TOOL} must be a mapping")
        params = _params(path, tname, t.get("parameters"), declared)
        if tname.startswith(_SYN_PREFIX):
            cfg = tname[len(_SYN_PREFIX):]
            tg = tuple(tarmac.get("targets", SYN_TARGETS))
            bad = [x for x in tg if x not in SYN_TARGETS]
            if bad or not tg:
                raise TarmacError(f"{path}: target {tname!r}: tools.tarmac.targets {list(tg)} "
                                  f"(choose from {', '.join(SYN_TARGETS)})")
            pend = tuple(tarmac.get("pending", ()))
            if any(x not in tg for x in pend):
                raise TarmacError(f"{path}: target {tname!r}: tools.tarmac.pending {list(pend)} "
                                  f"must be among its targets {list(tg)}")
            pnr = _nextpnr_args(path, tname, tarmac.get("nextpnr"), tg)
            syn[cfg] = SynConfig(cfg, params, tg, str(t.get("description", "")), pend, pnr)
            if tarmac.get("default"):
                default_cfgs.append(cfg)
        elif tname.startswith(_TEST_PREFIX):
            tests[tname[len(_TEST_PREFIX):]] = params
    if len(default_cfgs) > 1:
        raise TarmacError(f"{path}: more than one default synthesis configuration "
                          f"({', '.join(default_cfgs)})")
    default_cfg = default_cfgs[0] if default_cfgs else next(iter(syn), "default")
    return Core(name=name, vlnv=vlnv, path=path, description=str(doc.get("description", "")),
                top=top, files=tuple(files), depends=tuple(dict.fromkeys(depends)),
                syn_configs=syn, default_config=default_cfg, test_configs=tests,
                parameters=dict(declared))


# ------------------------------------------------------------------------------ discovery

_CACHE: dict[tuple[Path, tuple], dict[str, Core]] = {}


def find_cores(root: Path | None = None) -> dict[str, Core]:
    """Every ``.core`` under ``root`` (default ``rtl/``), by Tarmac name, sorted by name.

    Parsed once per root and set of file modification times.
    """
    root = Path(root if root is not None else RTL_DIR).resolve()
    paths = sorted(root.rglob("*.core"))
    key = (root, tuple((str(p), p.stat().st_mtime_ns) for p in paths))
    if key in _CACHE:
        return _CACHE[key]
    cores: dict[str, Core] = {}
    for p in paths:
        c = parse_core(p)
        if c.name in cores:
            raise TarmacError(f"core {c.name!r} is described twice: {cores[c.name].path} and {p}")
        cores[c.name] = c
    out = dict(sorted(cores.items()))
    _CACHE[key] = out
    return out


def list_cores(root: Path | None = None) -> list[str]:
    """Tarmac names of every described core, sorted."""
    return list(find_cores(root))


def get_core(name: str, root: Path | None = None) -> Core:
    """A core by Tarmac name (``common/sdp_ram``) or VLNV (``tarmac:common:sdp_ram[:v]``)."""
    cores = find_cores(root)
    if name in cores:
        return cores[name]
    if ":" in name:
        try:
            vln = _vln(name)
        except TarmacError:
            vln = None
        for c in cores.values():
            if c.vln == vln:
                return c
    where = root if root is not None else RTL_DIR
    raise TarmacError(f"unknown core {name!r} (described under {where}: "
                      f"{', '.join(cores) or 'none'})")


def resolve(name: str, root: Path | None = None) -> list[Core]:
    """The core and its dependencies, dependencies first (each once)."""
    cores = find_cores(root)
    by_vln = {c.vln: c for c in cores.values()}
    order: list[Core] = []
    state: dict[str, int] = {}  # 1 = on the current path, 2 = done

    def visit(c: Core, path: list[str]) -> None:
        if state.get(c.name) == 2:
            return
        if state.get(c.name) == 1:
            cycle = " -> ".join([*path[path.index(c.name):], c.name])
            raise TarmacError(f"dependency cycle between cores: {cycle}")
        state[c.name] = 1
        for d in c.depends:
            if d not in by_vln:
                raise TarmacError(f"{c.path}: depends on {d}, which no .core under "
                                  f"{root if root is not None else RTL_DIR} provides")
            visit(by_vln[d], [*path, c.name])
        state[c.name] = 2
        order.append(c)

    visit(get_core(name, root), [])
    return order


def core_sources(name: str, root: Path | None = None) -> list[Path]:
    """Source files of a core and its dependencies, dependencies first, each once."""
    return list(dict.fromkeys(f for c in resolve(name, root) for f in c.files))


def core_top(name: str, root: Path | None = None) -> str:
    return get_core(name, root).top


def core_syn_configs(name: str, root: Path | None = None) -> dict[str, SynConfig]:
    return dict(get_core(name, root).syn_configs)


def core_test_configs(name: str, root: Path | None = None) -> dict[str, dict[str, int | str]]:
    return {k: dict(v) for k, v in get_core(name, root).test_configs.items()}


def syn_jobs(root: Path | None = None) -> list[tuple[str, str, tuple[str, ...]]]:
    """(core, configuration, synthesis targets) for every committed report, in order."""
    return [(c.name, cfg.name, cfg.targets) for c in find_cores(root).values()
            for cfg in c.syn_configs.values()]

"""``tarmac prove``: formal proofs of the stream contract (SymbiYosys), as a property table."""

from __future__ import annotations

import dataclasses
import sys

from tarmac.errors import TarmacError


def register(sub):
    p = sub.add_parser(
        "prove",
        help="prove the stream contract of cores with SymbiYosys (k-induction / bounded)",
        description=(
            "Run the formal proofs of the property bindings (*.formal.yaml next to the RTL) "
            "and print a table: property x core, proven / bounded to depth N / failed with "
            "the trace. Work folders go to build/formal/. Exit status 1 when a proof fails."
        ),
    )
    p.add_argument("cores", metavar="CORE", nargs="*",
                   help="binding names (default: all; see --list)")
    p.add_argument("--proof", metavar="NAME", action="append", default=[],
                   help="run only this proof of each core (repeatable)")
    p.add_argument("--slow", action="store_true",
                   help="also run the proofs marked slow (deep bounded checks of the cores)")
    p.add_argument("--depth", metavar="N", type=int,
                   help="override the depth of every proof run")
    p.add_argument("--solver", choices=("z3", "yices", "boolector"),
                   help="SMT solver for yosys-smtbmc (default: each proof's own)")
    p.add_argument("--broken", action="store_true",
                   help="run the deliberately broken variants instead: each must fail")
    p.add_argument("--timeout", metavar="S", type=float, default=1800.0,
                   help="give up on one proof after this long (default: %(default)g s)")
    p.add_argument("--list", action="store_true", help="list the bindings and their proofs")
    p.set_defaults(func=run)


def _select(names):
    from tarmac.formal import bindings  # noqa: PLC0415

    all_b = bindings.bindings()
    if not names:
        return list(all_b.values())
    return [bindings.get(n) for n in names]


def _print_table(results, selected) -> None:
    from tarmac.formal.sby import KINDS  # noqa: PLC0415

    props = {r.core: set(b.properties) for b in selected for r in results if r.core == b.name}
    heads = [f"{r.core}:{r.proof}" for r in results]
    notes: list[str] = []
    rows = []
    for kind in KINDS:
        if not any(kind in props.get(r.core, ()) for r in results):
            continue
        row = [kind]
        for r in results:
            if kind not in props.get(r.core, ()):
                row.append("-")
                continue
            cell = r.cell(kind)
            if cell.startswith("FAILED"):
                notes.append(f"[{len(notes) + 1}] {r.core}:{r.proof} {kind}: "
                             f"{', '.join(x for x in r.failed if x.rsplit('.', 1)[-1].startswith(kind))}"
                             f" at step {r.step}; trace {r.trace}")
                cell = f"FAILED [{len(notes)}]"
            elif cell.startswith("bounded") and r.status == "PASS":
                cell = f"bounded to depth {r.depth}"
            row.append(cell)
        rows.append(row)
    widths = [max(len(x) for x in col) for col in zip(["property", *heads], *rows)]
    line = "  ".join(h.ljust(w) for h, w in zip(["property", *heads], widths))
    print(line)
    print("  ".join("-" * w for w in widths))
    for row in rows:
        print("  ".join(c.ljust(w) for c, w in zip(row, widths)))
    print()
    for r in results:
        reached = f", no failure in steps 0..{r.reached - 1}" if r.reached else ""
        print(f"{r.core}:{r.proof}: {r.status} ({r.mode}, depth {r.depth}{reached}, "
              f"{r.seconds:.1f} s); work folder {r.workdir}")
        if r.status not in ("PASS", "FAIL"):
            print("  " + r.log_tail.replace("\n", "\n  "))
    for n in notes:
        print(n)


def _run_broken(args, selected) -> int:
    import contextlib  # noqa: PLC0415

    from tarmac.formal import sby  # noqa: PLC0415

    names = {b.name for b in selected}
    bad = 0
    with sby.machine_lock() if args.timeout > sby.LOCK_ABOVE_S else contextlib.nullcontext():
        bad = _run_variants(args, selected, names)
    return 1 if bad else 0


def _run_variants(args, selected, names) -> int:
    from tarmac.formal import sby, variants  # noqa: PLC0415

    bad = 0
    for v in variants.VARIANTS:
        if v.core not in names or (v.slow and not args.slow and not args.cores):
            continue
        b = next(b for b in selected if b.name == v.core)
        proof = next(p for p in b.proofs if p.name == v.proof)
        proof = dataclasses.replace(proof, mode="bmc", depth=args.depth or v.depth,
                                    defines=(*proof.defines, "TARMAC_FORMAL_NO_INV"),
                                    solver=args.solver or proof.solver)
        r = sby.run_proof(b, proof, patches=list(v.patches), variant=v.name,
                          timeout_s=args.timeout)
        ok = r.status == "FAIL" and v.kind in r.failed_kinds()
        bad += not ok
        verdict = "rejected" if ok else "NOT REJECTED"
        print(f"{v.core}:{v.name:<12} expects {v.kind:<6} -> {r.status} "
              f"{sorted(r.failed_kinds())} at step {r.step}: {verdict}")
        print(f"    {v.what}; trace {r.trace}")
    return bad


def run(args) -> int:
    selected = _select(args.cores)
    if args.list:
        for b in selected:
            proofs = ", ".join(f"{p.name} ({p.mode} {p.depth}{', slow' if p.slow else ''})"
                               for p in b.proofs)
            print(f"{b.name:<14} {b.module:<22} {proofs}")
        return 0
    if args.broken:
        return _run_broken(args, selected)
    from tarmac.formal import sby  # noqa: PLC0415

    import contextlib  # noqa: PLC0415

    todo = [(b, p) for b in selected for p in b.proofs
            if (not args.proof or p.name in args.proof)
            and (not p.slow or args.slow or args.proof)]
    results = []
    # A batch waits for the machine's lock once (run_proof re-enters it), not between proofs.
    lock = (sby.machine_lock() if todo and args.timeout > sby.LOCK_ABOVE_S
            else contextlib.nullcontext())
    with lock:
        for b, p in todo:
            print(f"proving {b.name}:{p.name} ({p.mode}, depth {args.depth or p.depth}) ...",
                  file=sys.stderr, flush=True)
            results.append(sby.run_proof(b, p, depth=args.depth, solver=args.solver,
                                         timeout_s=args.timeout))
    if not results:
        raise TarmacError("no proof selected (a slow one needs --slow or --proof NAME)")
    _print_table(results, selected)
    return 0 if all(r.status == "PASS" for r in results) else 1

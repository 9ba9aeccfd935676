"""``tarmac table``: (being written in this session)."""


def register(sub):
    p = sub.add_parser("table", help="(not yet available)")
    p.set_defaults(func=lambda args: print("tarmac table: not yet available") or 1)

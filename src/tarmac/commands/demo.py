"""``tarmac demo``: (being written in this session)."""


def register(sub):
    p = sub.add_parser("demo", help="(not yet available)")
    p.set_defaults(func=lambda args: print("tarmac demo: not yet available") or 1)

"""``tarmac show``: (being written in this session)."""


def register(sub):
    p = sub.add_parser("show", help="(not yet available)")
    p.set_defaults(func=lambda args: print("tarmac show: not yet available") or 1)

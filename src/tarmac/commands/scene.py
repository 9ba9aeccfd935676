"""``tarmac scene``: (being written in this session)."""


def register(sub):
    p = sub.add_parser("scene", help="(not yet available)")
    p.set_defaults(func=lambda args: print("tarmac scene: not yet available") or 1)

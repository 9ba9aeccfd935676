"""``tarmac rectify``: (being written in this session)."""


def register(sub):
    p = sub.add_parser("rectify", help="(not yet available)")
    p.set_defaults(func=lambda args: print("tarmac rectify: not yet available") or 1)

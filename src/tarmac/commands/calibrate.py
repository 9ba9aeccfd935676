"""``tarmac calibrate``: (being written in this session)."""


def register(sub):
    p = sub.add_parser("calibrate", help="(not yet available)")
    p.set_defaults(func=lambda args: print("tarmac calibrate: not yet available") or 1)

"""``tarmac undistort``: (being written in this session)."""


def register(sub):
    p = sub.add_parser("undistort", help="(not yet available)")
    p.set_defaults(func=lambda args: print("tarmac undistort: not yet available") or 1)

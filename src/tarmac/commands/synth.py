"""``tarmac synth``: (being written in this session)."""


def register(sub):
    p = sub.add_parser("synth", help="(not yet available)")
    p.set_defaults(func=lambda args: print("tarmac synth: not yet available") or 1)

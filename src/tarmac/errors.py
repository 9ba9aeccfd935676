"""User-facing errors: the command line prints these as one clear line, no traceback."""


class TarmacError(Exception):
    """A problem with the user's input (file, size, option) that the user can fix."""

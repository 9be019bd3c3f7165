"""Errors meant for people: the CLI prints them as one clear line instead of a traceback."""


class BehavenavError(Exception):
    """A user-facing error: what was wrong, where, and what is accepted."""

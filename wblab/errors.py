"""The one exception type whose message is shown to a user as a single line (exit status 2)."""


class WblabError(Exception):
    """Bad input or an unusable file: the message names what, where, and what was expected."""

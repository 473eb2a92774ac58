"""Errors meant for the user: the CLI prints their message on one line and exits non-zero, no traceback."""


class UserError(Exception):
    """Bad input from the user (a missing file, a malformed dataset, an unknown name).

    The message names the file or option and what is wrong with it.
    """

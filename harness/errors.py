"""Errors that are the user's to fix, shared by every stage (the CLI turns them into exit 2)."""


class UsageError(Exception):
    """Bad input from the user (exit 2): a missing file, a bad option, an unusable data file.

    The message names the file (and the key or line) and says what to do."""

"""The command line's error type."""


class CliError(Exception):
    """Bad input: printed as one line ``wpg: error: ...`` with exit status 2."""

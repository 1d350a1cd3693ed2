"""The application layer's errors of bad input (the command line prints them in one line)."""

__all__ = ["JournalError", "UsageError"]


class UsageError(ValueError):
    """Bad arguments or paths given to a command: one line on stderr, exit status 2."""


class JournalError(UsageError):
    """A journal that is not this run's, or that cannot be read, locked or continued."""

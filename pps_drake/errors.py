"""Errors that the command line reports as one line (and a non-zero exit) instead of a traceback."""


class PpsError(Exception):
    """A problem the user can fix: the message names it in one line."""


class ConfigError(PpsError, ValueError):
    """A configuration value is missing, malformed or out of range."""


class ModelError(PpsError):
    """A model file or package:// path cannot be found or parsed."""

"""Errors raised for bad user input; the command line prints them as one line."""


class ConfigError(ValueError):
    """A parameter file, parameter value, option or argument is invalid.

    The message names the field and, where there is one, the allowed range.
    """

"""Errors the user can fix (a bad option, a busy or foreign output folder).

The command line prints them as one line and exits with status 2, before any
point runs; every other exception is a fault of the tool or the cluster.
"""


class UserError(Exception):
    """A mistake in the command or its inputs, told to the user as is."""


class ParameterError(UserError):
    """An override or a swept value the FMU does not accept (unknown name,
    not a parameter, wrong type, out of its [min, max])."""


class ConfigMismatch(UserError):
    """The output folder holds results made with another configuration."""


class SweepLocked(UserError):
    """Another sweep is writing to the same output folder."""

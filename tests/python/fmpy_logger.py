"""Capturing an FMU's log messages in FMPy without leaving a dangling logger.

FMPy formats the FMU's variadic messages in a small C proxy, and that proxy
keeps ONE Python logger for the whole process: ``addLoggerProxy`` replaces
it. A test that installs its own logger and lets it be freed leaves every
later FMU of the process (FMPy's default callbacks go through the same
proxy) calling freed memory when it logs: a segmentation fault in some
unrelated later test. ``captured_callbacks`` installs a logger for a
``with`` block and puts FMPy's default logger back afterwards.
"""

from __future__ import annotations

from contextlib import contextmanager
from ctypes import byref

from fmpy import calloc, free
from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, printLogMessage)
from fmpy.logging import addLoggerProxy


def _callbacks(logger) -> fmi2CallbackFunctions:
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(cb))
    return cb


#: FMPy's own logger, alive for the whole process (the proxy keeps a bare
#: pointer to it)
_FMPY_PRINT = fmi2CallbackLoggerTYPE(printLogMessage)


def _restore_fmpy_logger() -> None:
    # a fresh struct each time: addLoggerProxy skips a struct whose logger is
    # the proxy already, as a reused one would be after the first call
    cb = fmi2CallbackFunctions()
    cb.logger = _FMPY_PRINT
    addLoggerProxy(byref(cb))


@contextmanager
def captured_callbacks(logger):
    """Callbacks for ``instantiate`` whose messages (formatted) go to
    ``logger(env, name, status, category, message)`` inside the block; the
    FMU must be freed inside it."""
    cb = _callbacks(logger)
    try:
        yield cb
    finally:
        _restore_fmpy_logger()

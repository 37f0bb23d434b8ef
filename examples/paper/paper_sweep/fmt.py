"""Number formats of the report: shares, changes, lengths, angles, sigma."""

from __future__ import annotations

import math


def pct(x):
    """A share 0..1 as a whole percentage."""
    return f"{100 * x:.0f} %"


def chg(x):
    """A relative change with its sign, in percent."""
    return f"{100 * x:+.1f} %"


def mm(x):
    """A length in m, in mm."""
    return f"{1e3 * x:.1f} mm"


def deg(x):
    """An angle in rad, in degrees."""
    return f"{math.degrees(x):.2f}°"


def sig(s):
    """sigma (1 = 100 %) in percent."""
    return f"{100 * s:g} %"

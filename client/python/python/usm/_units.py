"""Durations as numbers of seconds or as the CLI writes them ("2s", "500ms")."""

from __future__ import annotations

import math
import numbers
import re

_UNITS = {"ns": 1e-9, "us": 1e-6, "µs": 1e-6, "ms": 1e-3, "s": 1.0, "min": 60.0, "h": 3600.0}
_FORM = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*(ns|us|µs|ms|s|min|h)\s*$")


def seconds(value: float | int | str, name: str = "duration") -> float:
    """`value` in seconds: a number of seconds, or "2s", "500ms", "1min"."""
    if isinstance(value, bool):
        raise TypeError(f"{name} {value!r} is not accepted: expected seconds or a string like '2s'")
    if isinstance(value, numbers.Real):
        number = float(value)
    elif isinstance(value, str):
        match = _FORM.match(value)
        if match is None:
            raise ValueError(
                f"{name} {value!r} is not accepted: expected a number of seconds or "
                "a number with a unit: 500ms, 2s, 1min (ns, us, ms, s, min, h)"
            )
        number = float(match.group(1)) * _UNITS[match.group(2)]
    else:
        raise TypeError(f"{name} {value!r} is not accepted: expected seconds or a string like '2s'")
    if not math.isfinite(number) or number <= 0:
        raise ValueError(f"{name} {value!r} is not accepted: expected a positive, finite duration")
    return number

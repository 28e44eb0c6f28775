"""Printing shared by the command-line tools: JSON-safe values and short human figures."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def jsonable(v: Any) -> Any:
    """``v`` with non-finite floats as None and numpy scalars as Python numbers (for JSON)."""
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: jsonable(c) for k, c in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(c) for c in v]
    return v


def fmt(v: Any) -> str:
    """A figure for people: 4 significant digits, sequences in parentheses, dicts as k=v."""
    if isinstance(v, float):
        return f'{v:.4g}' if abs(v) < 1e4 else f'{v:.1f}'
    if isinstance(v, (list, tuple)):
        return '(' + ', '.join(fmt(c) for c in v) + ')'
    if isinstance(v, dict):
        return ', '.join(f'{k}={fmt(c)}' for k, c in v.items())
    return str(v)

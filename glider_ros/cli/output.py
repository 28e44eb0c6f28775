"""Printing shared by the command-line tools: JSON-safe values and short human figures."""

from __future__ import annotations

import argparse
import contextlib
import functools
import math
import os
import signal
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any, NoReturn

import numpy as np


@contextlib.contextmanager
def stdout_to_stderr() -> Iterator[None]:
    """While the block runs, whatever writes to file descriptor 1 (DDS libraries print their
    transport errors there) goes to stderr, so that stdout carries only the tool's own
    output (one JSON document with ``--json``)."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


class LiveLine:
    """One refreshing status line on stderr when it is a terminal (at most every 0.2 s
    unless forced); else, with ``every`` > 0, the text as a line of its own at most every
    ``every`` s of wall time and when forced (CI logs, ``| tee``, nohup: no carriage
    returns); nothing when ``enabled`` is False or neither holds."""

    def __init__(self, enabled: bool = True, every: float = 0.0) -> None:
        self.tty = sys.stderr.isatty()
        self.enabled = enabled and (self.tty or every > 0.0)
        self.every = every
        self._last = -math.inf

    def show(self, text: str, force: bool = False) -> None:
        """Put ``text`` on the line (or, not on a terminal, on a line when it is due)."""
        now = time.monotonic()
        if not self.enabled or not (force or now - self._last >= (
                0.2 if self.tty else self.every)):
            return
        self._last = now
        sys.stderr.write('\r' + text.ljust(78)[:100] if self.tty else text + '\n')
        sys.stderr.flush()

    def done(self) -> None:
        """End the line (the next output starts on its own)."""
        if self.enabled and self.tty:
            sys.stderr.write('\n')
            sys.stderr.flush()


def finite(text: str) -> float:
    """argparse type: a finite number."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number: {text!r}') from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f'not finite: {text!r}')
    return v


def non_negative(text: str) -> float:
    """argparse type: a finite number >= 0."""
    v = finite(text)
    if not v >= 0.0:
        raise argparse.ArgumentTypeError(f'must be >= 0, got {text!r}')
    return v


def positive(text: str) -> float:
    """argparse type: a finite number > 0."""
    v = finite(text)
    if not v > 0.0:
        raise argparse.ArgumentTypeError(f'must be > 0, got {text!r}')
    return v


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not an integer: {text!r}') from None
    if v < 1:
        raise argparse.ArgumentTypeError(f'must be >= 1, got {v}')
    return v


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


def pipe_safe(main: Callable[..., int]) -> Callable[..., int]:
    """``main`` ending quietly with status 141 (as ``SIGPIPE`` would) when the reader of its
    output goes away early (``glider-headless aligned_3d | head``), not with a traceback."""

    @functools.wraps(main)
    def wrapped(*args: Any, **kwargs: Any) -> int:
        try:
            status = main(*args, **kwargs)
            sys.stdout.flush()
        except BrokenPipeError:
            # Python flushes stdout again at exit: point it at /dev/null so that is silent too
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 128 + signal.SIGPIPE
        return status

    return wrapped


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line on stderr and exit status 2."""

    def error(self, message: str) -> NoReturn:
        """``<prog>: error: <message> (see --help)``, exit status 2."""
        self.exit(2, f'{self.prog}: error: {message} (see --help)\n')


def refuse(prog: str, why: object) -> int:
    """Print ``<prog>: error: <why>`` (one line) on stderr; return exit status 2."""
    text = ' '.join(str(why).split())  # one line, whatever the message
    print(f'{prog}: error: {text}', file=sys.stderr)
    return 2


def waypoint_table(rows: list[dict[str, Any]]) -> str:
    """The per-waypoint figures (glider_ros.model.waypoint_metrics) as a table for people."""
    lines = ['waypoints:',
             '  leg  name        waypoint NED (m)      radius  closest (m)  reached at (s)'
             '  turn (s)  surfacings']
    for r in rows:
        reached = r.get('reached_time_s')
        ok = '' if r.get('within_radius') is None else (' ok' if r['within_radius']
                                                         else ' OUTSIDE')
        wp = r['waypoint_ned']
        lines.append(f"  {r['leg']:>3}  {r.get('name') or '-'!s:<10}  "
                     f"({wp[0]:8.1f}, {wp[1]:8.1f})  {fmt(r.get('arrival_radius_m')):>6}  "
                     f"{r['closest_approach_m']:11.3f}  "
                     f"{'-' if reached is None else f'{reached:.1f}':>14}"
                     f"{fmt(r.get('turn_time_s')):>10}"
                     f"{r.get('surfacings', 0):>12}{ok}")
    return '\n'.join(lines)

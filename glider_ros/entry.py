"""Entry points of the executables (``glider-<name>``, ``ros2 run glider_ros <name>``).

Each imports its command's module only once it runs, with a Ctrl-C held off meanwhile: a
SIGINT during the first second (numpy, rclpy and the message types loading; inside rclpy's C
extension a KeyboardInterrupt read as a failed import) ends the process with one line on
stderr and exit status 130, as a Ctrl-C later does, instead of a traceback. A
KeyboardInterrupt a command does not handle itself ends the same way.
"""

from __future__ import annotations

import importlib
import os
import signal
import sys
from collections.abc import Callable
from typing import NoReturn

#: exit status of an interrupted command (a shell's 128 + SIGINT)
INTERRUPTED = 130

#: entry point name (setup.py ``glider_ros.entry:<name>``) -> module whose ``main()`` it runs
COMMANDS = {
    'simulator': 'glider_ros.nodes.simulator',
    'controller': 'glider_ros.nodes.controller',
    'guidance': 'glider_ros.nodes.guidance',
    'navigator': 'glider_ros.nodes.navigator',
    'recorder': 'glider_ros.nodes.recorder',
    'composed': 'glider_ros.nodes.composed',
    'doctor': 'glider_ros.cli.doctor',
    'trim': 'glider_ros.cli.trim',
    'headless': 'glider_ros.cli.headless',
    'mission': 'glider_ros.cli.mission',
    'replay': 'glider_ros.cli.replay',
    'analyze': 'glider_ros.cli.analyze',
    'recover': 'glider_ros.cli.recover',
    'target': 'glider_ros.cli.target',
    'current_file': 'glider_ros.cli.current_file',
    'sweep': 'glider_ros.cli.sweep',
    'export': 'glider_ros.cli.export',
}


def run(module: str) -> object:
    """Import ``module`` with SIGINT held, then call its ``main()`` and return what it returns
    (the console script's exit status); a Ctrl-C during the import, or one ``main()`` lets
    through as KeyboardInterrupt, exits 130 with one line."""
    held: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, _frame: held.append(signum))
    try:
        main = importlib.import_module(module).main
    finally:
        signal.signal(signal.SIGINT, previous)
    if held:
        _interrupted()
    try:
        return main()
    except KeyboardInterrupt:
        _interrupted()


def _interrupted() -> NoReturn:
    """One line on stderr, exit 130 (no interpreter teardown: the command was stopped)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not cut this short
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    prog = os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else 'glider_ros'
    os.write(2, f'{prog}: interrupted\n'.encode())
    os._exit(INTERRUPTED)


def __getattr__(name: str) -> Callable[[], object]:
    """``glider_ros.entry.<name>``: the entry point of command ``name`` (:data:`COMMANDS`)."""
    if name not in COMMANDS:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}')

    def entry() -> object:
        return run(COMMANDS[name])

    entry.__name__ = entry.__qualname__ = name
    entry.__doc__ = f'Run ``{COMMANDS[name]}.main()`` (:func:`run`).'
    return entry

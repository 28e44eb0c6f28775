"""The end of a glider process: ROS shut down, then the process exits without Python's teardown."""

from __future__ import annotations

import contextlib
import gc
import os
import sys
from collections.abc import Iterable
from typing import NoReturn

from rclpy.node import Node
from rclpy.utilities import get_default_context


def destroy_nodes(nodes: Iterable[Node]) -> None:
    """Destroy ``nodes`` with their waitables (action servers and clients, which
    ``Node.destroy_node`` leaves: each holds the context, so that the DDS participant would
    outlive :func:`exit_process` and stay on the graph for the lease duration)."""
    for node in nodes:
        for waitable in list(node.waitables):
            destroy = getattr(waitable, 'destroy', None)
            if destroy is not None:
                destroy()
        node.destroy_node()


def exit_process(code: int, collect: bool = True) -> NoReturn:
    """End this process with exit status ``code`` once its nodes are destroyed and ROS shut
    down, without the interpreter's teardown of its modules.

    The DDS participant goes first (the default context destroyed: the other participants see
    this process's endpoints leave at once, not after the lease duration), then stdout and
    stderr are flushed. What is skipped, Python's own finalization of numpy, rclpy, the
    message modules and the objects still alive, took 0.25-0.5 s of wall time of every
    stopping node and 0.6 s of glider-mission's (after their ROS shut-down, measured at load
    5-10): on the critical path of a graph's shut-down. No atexit handler runs.
    The nodes must be destroyed with :func:`destroy_nodes`. ``collect=False``: no garbage
    collection first (it took 0.3 s in glider-mission, whose many samples it would walk).
    """
    if collect:
        gc.collect()  # what still holds the context (reference cycles of destroyed entities)
    get_default_context().destroy()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(code)

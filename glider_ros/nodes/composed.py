"""The glider's nodes in one process on one executor, as a ROS 2 component container runs them.

``glider-composed [NODE ...] --ros-args ...`` (default: simulator controller guidance; add
navigator for onboard navigation) builds
the same node classes the separate processes run, with the same parameter files and
remappings (every ``--ros-args`` argument applies to every node; a parameter file keyed
``/**/<node>`` reaches one node only), and spins them on one events executor: in lockstep a
state sample goes from the simulator through guidance and the controller back to the
simulator without a process switch or a DDS wake-up. The topics, services, parameters and
/diagnostics are the nodes' own, so a recorder, RViz or ``ros2 topic`` see the same graph.
Separate processes stay the default (a node that dies takes only itself); ``glider-mission
--composed`` flies a mission this way. A node that must stop (its ``exit_reason``) stops the
process (exit 2, one line), as would the node alone.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

from glider_ros.cli.output import OneLineParser
from glider_ros.model.params import GliderConfigError
from glider_ros.nodes.controller import ControllerNode
from glider_ros.nodes.guidance import GuidanceNode
from glider_ros.nodes.navigator import NavigatorNode
from glider_ros.nodes.simulator import SimulatorNode
from glider_ros.ros.node_params import non_ros_args, run_nodes

#: the node classes by name (the names of their own executables)
NODES: dict[str, Callable[[], object]] = {
    'simulator': SimulatorNode, 'controller': ControllerNode, 'guidance': GuidanceNode,
    'navigator': NavigatorNode}
DEFAULT = ('simulator', 'controller', 'guidance')


def main(args: list[str] | None = None) -> int:
    """Entry point of ``glider-composed`` / ``ros2 run glider_ros composed``: 2 for arguments
    refused, else the process ends in :func:`~glider_ros.ros.node_params.run_nodes`."""
    argv = sys.argv if args is None else args
    parser = OneLineParser(prog='glider-composed', description=__doc__.split('\n')[0])
    # choices checked here: Python 3.11's argparse refuses an empty '*' list with choices
    parser.add_argument('nodes', nargs='*', metavar='NODE',
                        help=f'nodes to run, of {", ".join(sorted(NODES))} (default: '
                        f'{" ".join(DEFAULT)})')
    try:
        own = parser.parse_args(non_ros_args(argv)[1:])
    except GliderConfigError as exc:  # a bad --params-file: one line, as the nodes say it
        print(f'glider-composed: refusing to start: {exc}', file=sys.stderr)
        return 2
    unknown = [n for n in own.nodes if n not in NODES]
    if unknown:
        parser.error(f'unknown node {unknown[0]!r} (choose from {", ".join(sorted(NODES))})')
    names = list(dict.fromkeys(own.nodes or DEFAULT))
    # the simulator last: its look for another /clock (1 s, before it publishes) counts from
    # the process's participant, made with the first node, so the others are built meanwhile
    names.sort(key=lambda n: n == 'simulator')
    run_nodes([NODES[n] for n in names], 'glider-composed', argv)
    return 0  # not reached


if __name__ == '__main__':
    raise SystemExit(main())

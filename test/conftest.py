"""Shared fixtures: a leased ROS domain per test and node processes stopped at teardown.

The DDS transport of this process and of every node a test starts is on the loopback
interface only (glider_ros.isolation.loopback_env), set here before any participant exists.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import pytest

from glider_ros.isolation import DomainLease, loopback_env
from glider_ros.ros.graph import Graph, GraphNode

REPO = Path(__file__).resolve().parent.parent
PYTHON = sys.executable
os.environ.update(loopback_env())

#: a process started by the `node_process` fixture (its output in ``.log``)
NodeProcess = GraphNode


@pytest.fixture
def domain_lease() -> Iterator[DomainLease]:
    """A ROS_DOMAIN_ID held exclusively for this test (see glider_ros.isolation)."""
    with DomainLease() as lease:
        yield lease


@pytest.fixture
def ros_env(domain_lease: DomainLease) -> dict[str, str]:
    """Environment for node subprocesses: leased ROS_DOMAIN_ID, loopback transport."""
    return domain_lease.env


@pytest.fixture
def graph(ros_env: dict[str, str], tmp_path: Path,
          request: pytest.FixtureRequest) -> Iterator[Graph]:
    """A :class:`glider_ros.ros.graph.Graph` on the test's domain, logs in ``tmp_path``,
    stopped at teardown; the logs of all its nodes are shown when the test failed."""
    with Graph(ros_env, tmp_path / 'logs') as g:
        yield g
        g.stop()
        report = getattr(request.node, 'rep_call', None)
        if report is not None and report.failed:
            for node in g.nodes.values():
                sys.stderr.write(f'----- {node.log.name} -----\n{node.output()}\n')


@pytest.fixture
def node_process(graph: Graph) -> Callable[..., GraphNode]:
    """Factory ``start(cmd, name=None, env=None, **popen)`` of processes of the test's graph
    (own process group, stopped at teardown)."""

    def start(cmd: Sequence[str], name: str | None = None, env: dict[str, str] | None = None,
              **popen: object) -> GraphNode:
        base = name or Path(cmd[0]).name
        unique, n = base, 1
        while unique in graph:
            n += 1
            unique = f'{base}_{n}'
        return graph.start(unique, cmd, env=env, **popen)

    return start


#: fixtures that put a test on a ROS domain: such a test is a graph test (`make test-fast`
#: leaves it out), whether or not its module says so
GRAPH_FIXTURES = frozenset({'ros_env', 'node_process', 'graph', 'domain_lease'})


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark every test that uses a leased ROS domain ``graph`` (test tiers, Makefile), and
    run the modules with colcon builds, then those with graph tests, first: on the workers
    of ``make test`` (a module per worker) the long ones start at once, not last."""
    for item in items:
        if GRAPH_FIXTURES & set(getattr(item, 'fixturenames', ())):
            item.add_marker(pytest.mark.graph)
    rank: dict[str, int] = {}
    for item in items:
        kind = 0 if item.get_closest_marker('colcon') else (
            1 if item.get_closest_marker('graph') else 2)
        rank[item.nodeid.split('::')[0]] = min(kind, rank.get(item.nodeid.split('::')[0], 2))
    items.sort(key=lambda item: rank[item.nodeid.split('::')[0]])


@pytest.hookimpl(tryfirst=True, hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo) -> Iterator[None]:
    """Keep each phase's report on the item (``rep_call``) for fixtures' teardown."""
    outcome = yield
    report = outcome.get_result()
    setattr(item, f'rep_{report.when}', report)

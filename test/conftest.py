"""Shared fixtures: a leased ROS domain per test and node processes stopped at teardown."""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import pytest

from glider_ros.isolation import DomainLease, start_process, stop_process

REPO = Path(__file__).resolve().parent.parent
PYTHON = sys.executable


@pytest.fixture
def domain_lease() -> Iterator[DomainLease]:
    """A ROS_DOMAIN_ID held exclusively for this test (see glider_ros.isolation)."""
    with DomainLease() as lease:
        yield lease


@pytest.fixture
def ros_env(domain_lease: DomainLease) -> dict[str, str]:
    """Environment for node subprocesses: leased ROS_DOMAIN_ID, localhost-only discovery."""
    return domain_lease.env


@dataclass
class NodeProcess:
    """A process started by the `node_process` fixture; its stdout+stderr go to `log`."""

    proc: subprocess.Popen
    log: Path

    def output(self) -> str:
        """Everything the process wrote so far."""
        return self.log.read_text(errors='replace')

    def wait_for_output(self, text: str, timeout: float) -> None:
        """Return once `text` appears in the output; fail if the process exits or times out."""
        deadline = time.monotonic() + timeout
        while text not in self.output():
            if self.proc.poll() is not None:
                pytest.fail(f'{self.log.name} exited ({self.proc.returncode}) before '
                            f'printing {text!r}:\n{self.output()}')
            if time.monotonic() > deadline:
                pytest.fail(f'{self.log.name} did not print {text!r} in {timeout} s')
            time.sleep(0.02)

    def wait(self, timeout: float) -> int:
        """Wait for the process to exit by itself; return its exit code."""
        return self.proc.wait(timeout)

    def stop(self) -> int:
        """Stop its process group (SIGINT, SIGTERM, SIGKILL); return the exit code."""
        return stop_process(self.proc)


@pytest.fixture
def node_process(ros_env: dict[str, str], tmp_path: Path,
                 request: pytest.FixtureRequest) -> Iterator[Callable[..., NodeProcess]]:
    """Factory ``start(cmd, name=None, env=None, **popen)`` of processes in their own group.

    Processes get the test's `ros_env` unless `env` is given, and are stopped at teardown;
    the logs of all processes are shown when the test failed.
    """
    started: list[NodeProcess] = []

    def start(cmd: Sequence[str], name: str | None = None, env: dict[str, str] | None = None,
              **popen: object) -> NodeProcess:
        log = tmp_path / f'{name or Path(cmd[0]).name}_{len(started)}.log'
        node = NodeProcess(start_process(cmd, env or ros_env, log=log, **popen), log)
        started.append(node)
        return node

    yield start
    for node in started:
        node.stop()
    report = getattr(request.node, 'rep_call', None)
    if report is not None and report.failed:
        for node in started:
            sys.stderr.write(f'----- {node.log.name} -----\n{node.output()}\n')


@pytest.hookimpl(tryfirst=True, hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo) -> Iterator[None]:
    """Keep each phase's report on the item (``rep_call``) for fixtures' teardown."""
    outcome = yield
    report = outcome.get_result()
    setattr(item, f'rep_{report.when}', report)

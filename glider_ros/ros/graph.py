"""The graph runner: node processes of one glider graph, started, watched and stopped together.

:class:`Graph` is a context manager used by ``glider-mission``, the graph tests and the
benchmarks alike. Each node runs in its own session (process group, stopped as a group) with
stdout+stderr in ``<log_dir>/<name>.log``, and dies with the process that started it: the
child asks the kernel for SIGTERM on its parent's death (``PR_SET_PDEATHSIG``), so a runner
killed with SIGKILL leaves no node behind and the recorder still closes its bag.

Readiness is read from the graph itself (:func:`missing`): who publishes, subscribes and
serves what, by node name and namespace; never from a log line.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from glider_ros.isolation import stop_process
from glider_ros.model.scenario import Scenario

_PR_SET_PDEATHSIG = 1
_LIBC = ctypes.CDLL(None, use_errno=True) if sys.platform.startswith('linux') else None
#: log lines that say why a node stopped (rclpy logger levels, Python tracebacks, refusals)
#: s a node stopped last (the recorder) has after SIGINT to finish before SIGTERM
LAST_GRACE_S = 60.0
_EXPLAINS = re.compile(r'\[(ERROR|FATAL|WARN)\]|Error|refusing|error:')


class NodeExitedError(RuntimeError):
    """A node of the graph exited while it was needed."""

    def __init__(self, node: GraphNode, what: str) -> None:
        self.node = node
        super().__init__(f'{node.name} {node.exit_text()} {what}:\n{node.explain()}')


def _child_hook(parent: int, sig: int) -> Callable[[], None]:
    """preexec_fn of a node process: a SIGINT pending from before it had its own session is
    dropped and SIGINT unblocked (:meth:`Graph.start` forks with it blocked); ``sig`` to the
    child when ``parent`` dies (also if it already did)."""
    prctl = _LIBC.prctl if _LIBC is not None else None

    def hook() -> None:
        handler = signal.signal(signal.SIGINT, signal.SIG_IGN)  # discards a pending one
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
        signal.signal(signal.SIGINT, handler)
        if prctl is not None:
            prctl(_PR_SET_PDEATHSIG, sig)
        if os.getppid() != parent:  # the parent died before the request took effect
            os.kill(os.getpid(), sig)
    return hook


@dataclass
class GraphNode:
    """One node process of a :class:`Graph`."""

    name: str
    proc: subprocess.Popen
    log: Path

    @property
    def pid(self) -> int:
        return self.proc.pid

    def alive(self) -> bool:
        """Whether the process is still running."""
        return self.proc.poll() is None

    def output(self) -> str:
        """Everything the process wrote so far."""
        try:
            return self.log.read_text(errors='replace')
        except OSError:
            return ''

    def exit_text(self) -> str:
        """``exited (code)`` or ``killed by SIGNAL``."""
        code = self.proc.poll()
        if code is not None and code < 0:
            with contextlib.suppress(ValueError):
                return f'killed by {signal.Signals(-code).name}'
        return f'exited ({code})'

    def explain(self, n: int = 15) -> str:
        """The part of the log that explains an exit: the last traceback (to its exception
        line) or else the last lines that report an error, or else the last ``n`` lines."""
        lines = self.output().splitlines()
        if not lines:
            return '(empty log)'
        starts = [i for i, line in enumerate(lines) if line.startswith('Traceback ')]
        if starts:
            block = lines[starts[-1]:]
            end = next((i for i, line in enumerate(block[1:], 1)
                        if line and not line[0].isspace()), len(block) - 1)
            block = block[:end + 1]
            return '\n'.join(block if len(block) <= n else [block[0], '  ...', *block[-n + 2:]])
        errors = [line for line in lines if _EXPLAINS.search(line)]
        return '\n'.join(errors[-n:] if errors else lines[-n:])

    def wait(self, timeout: float) -> int:
        """Wait for the process to exit by itself; return its exit code."""
        return self.proc.wait(timeout)

    def wait_for_output(self, text: str, timeout: float) -> None:
        """Return once ``text`` is in the log (tests' checks of what a node said; readiness
        never reads logs); raise NodeExitedError / TimeoutError."""
        deadline = time.monotonic() + timeout
        while text not in self.output():
            if not self.alive():
                raise NodeExitedError(self, f'before printing {text!r}')
            if time.monotonic() > deadline:
                raise TimeoutError(f'{self.name} did not print {text!r} in {timeout:g} s')
            time.sleep(0.02)

    def cpu_seconds(self) -> float:
        """User + system CPU time of the process so far (s), from /proc (0 once gone)."""
        try:
            fields = Path(f'/proc/{self.pid}/stat').read_text().rsplit(')', 1)[1].split()
        except OSError:
            return 0.0
        return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')

    def stop(self, grace: float = 5.0) -> int:
        """Stop its process group (SIGINT, SIGTERM, SIGKILL); return the exit code."""
        return stop_process(self.proc, grace)


class Graph:
    """The processes of one graph, stopped when the context ends.

    Parameters
    ----------
    env : Mapping[str, str]
        Environment of every node (normally a domain lease's ``env``).
    log_dir : Path
        Directory of the ``<name>.log`` files (created).
    stop_last : Sequence[str]
        Names stopped after all the others (the recorder: it records their last messages).

    Examples
    --------
    >>> with Graph(lease.env, tmp_path) as graph:
    ...     sim = graph.start('simulator', cmd)
    ...     graph.wait_until(lambda: ..., 60.0, 'the simulator', spin=executor.spin_once)
    """

    def __init__(self, env: Mapping[str, str], log_dir: Path,
                 stop_last: Sequence[str] = ('recorder',)) -> None:
        self.env = dict(env)
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.stop_last = tuple(stop_last)
        self.nodes: dict[str, GraphNode] = {}
        self.exit_codes: dict[str, int] = {}

    def __enter__(self) -> Graph:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def __getitem__(self, name: str) -> GraphNode:
        return self.nodes[name]

    def __contains__(self, name: object) -> bool:
        return name in self.nodes

    def start(self, name: str, cmd: Sequence[str], env: Mapping[str, str] | None = None,
              **popen: Any) -> GraphNode:
        """Start ``cmd`` as node ``name``: own session, log file, SIGTERM on our death."""
        if name in self.nodes:
            raise ValueError(f'a node named {name!r} is already in the graph')
        log = self.log_dir / f'{name}.log'
        with open(log, 'wb') as out:
            kwargs: dict[str, Any] = {'stdout': out, 'stderr': subprocess.STDOUT}
            kwargs.update(popen)
            # SIGINT blocked while forking: a Ctrl-C to our process group that reached the
            # child before it had its own session interrupted Python's at-fork hooks there
            # (random's reseed: "Exception ignored ... KeyboardInterrupt" on our stderr);
            # ours is delivered when the mask is lifted, the child's dropped (_child_hook)
            mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
            try:
                proc = subprocess.Popen(
                    list(cmd), env=dict(self.env if env is None else env),
                    start_new_session=True,
                    preexec_fn=_child_hook(os.getpid(), signal.SIGTERM), **kwargs)
            finally:
                signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        node = GraphNode(name, proc, log)
        self.nodes[name] = node
        return node

    def dead(self, names: Iterable[str] | None = None) -> list[GraphNode]:
        """Nodes (of ``names``, default all) whose process has exited."""
        wanted = self.nodes if names is None else names
        return [self.nodes[n] for n in wanted if n in self.nodes and not self.nodes[n].alive()]

    def check(self, what: str, names: Iterable[str] | None = None) -> None:
        """Raise :class:`NodeExitedError` for the first node (of ``names``) that exited."""
        for node in self.dead(names):
            raise NodeExitedError(node, what)

    def wait_until(self, cond: Callable[[], bool], timeout: float, what: str,
                   spin: Callable[[float], Any] | None = None,
                   names: Iterable[str] | None = None) -> None:
        """Return once ``cond()``; raise :class:`NodeExitedError` when a node exits first and
        :class:`TimeoutError` after ``timeout`` s. ``spin(timeout_s)`` is called between
        looks (an executor's spin_once), else the loop sleeps 20 ms."""
        names = None if names is None else tuple(names)
        deadline = time.monotonic() + timeout
        while not cond():
            self.check(f'while waiting for {what}', names)
            if time.monotonic() > deadline:
                raise TimeoutError(f'timed out after {timeout:g} s waiting for {what}')
            if spin is None:
                time.sleep(0.02)
            else:
                spin(0.05)

    def signal(self, sig: int, names: Iterable[str] | None = None) -> None:
        """Send ``sig`` to the process groups of the running nodes (of ``names``)."""
        for name in self.nodes if names is None else names:
            node = self.nodes.get(name)
            if node is not None and node.alive():
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.killpg(node.pid, sig)

    def stop(self, grace: float = 5.0, last_grace: float = LAST_GRACE_S) -> dict[str, int]:
        """Stop every node: SIGINT to all but ``stop_last`` at once (none then reports the
        others' exit), then to ``stop_last``; SIGTERM and SIGKILL after ``grace`` s each
        (``stop_last`` first gets ``last_grace`` s: a recorder still writing a backlog must not
        be killed before its bag is complete). Returns (and keeps in :attr:`exit_codes`) each
        node's exit code."""
        first = [n for n in self.nodes if n not in self.stop_last]
        last = [n for n in self.stop_last if n in self.nodes]
        for group, wait in ((first, 0.0), (last, last_grace)):
            self.signal(signal.SIGINT, group)
            for name in group:
                if name not in self.exit_codes:
                    with contextlib.suppress(subprocess.TimeoutExpired):
                        self.nodes[name].proc.wait(wait)
                    self.exit_codes[name] = self.nodes[name].stop(grace)
        return dict(self.exit_codes)


# ---------------------------------------------------------------------------- commands

def executable(name: str) -> list[str]:
    """Command that starts node ``name``: ``<prefix>/lib/glider_ros/<name>`` (what ``ros2 run``
    uses) or else ``glider-<name>`` beside this interpreter / on PATH."""
    lib = Path(sys.prefix) / 'lib' / 'glider_ros' / name
    if lib.is_file() and os.access(lib, os.X_OK):
        return [str(lib)]
    script = Path(sys.executable).parent / f'glider-{name}'
    if script.is_file():
        return [str(script)]
    found = shutil.which(f'glider-{name}')
    if found:
        return [found]
    return [sys.executable, '-m', f'glider_ros.nodes.{name}']


def node_command(name: str, sc: Scenario, namespace: str, lockstep: bool, rtf: float,
                 extra: Sequence[str] = (), params_files: Sequence[Path] = ()) -> list[str]:
    """Command line of node ``name`` of the graph flying ``sc`` (the parameter files of the
    headless run, then ``params_files``: a later file wins), with the ``-p key:=value``
    arguments ``extra`` (the node's own parameters: a ``-p`` does not override a key a
    parameter file sets)."""
    vehicle, scenario = sc.files
    files = [a for f in (vehicle, scenario, *params_files) for a in ('--params-file', str(f))]
    cmd = [*executable(name), '--ros-args', '-r', f'__ns:={namespace}', *files,
           '-p', f'lockstep:={str(lockstep).lower()}']
    if name == 'simulator':
        cmd += ['-p', f'real_time_factor:={float(rtf)!r}']
    else:
        # real time: timers on sim time; lockstep: the state stamps carry sim time, and a
        # /clock subscription (rclpy's TimeSource) would only add a wake-up of every node
        # per period, on the critical path (as the launch file: use_sim_time = not lockstep)
        cmd += ['-p', f'use_sim_time:={str(not lockstep).lower()}']
    return [*cmd, *[a for p in extra for a in ('-p', p)]]


def composed_command(names: Sequence[str], sc: Scenario, namespace: str, lockstep: bool,
                     rtf: float, params_file: Path, extra: Sequence[str] = (),
                     params_files: Sequence[Path] = ()) -> list[str]:
    """Command line of the nodes ``names`` in one process (``glider-composed``) flying ``sc``
    with the parameters :func:`node_command` gives each; the ones for one node only are
    written to ``params_file`` (keyed ``/**/<node>``); ``params_files`` and ``extra``
    (``key:=value``) reach every node, as :func:`node_command`'s."""
    vehicle, scenario = sc.files
    own: dict[str, dict[str, object]] = {'simulator': {'real_time_factor': float(rtf)}}
    own.update({n: {'use_sim_time': not lockstep} for n in names if n != 'simulator'})
    params_file.write_text(yaml.safe_dump(
        {f'/**/{n}': {'ros__parameters': p} for n, p in own.items() if n in names}))
    files = [a for f in (vehicle, scenario, *params_files, params_file)
             for a in ('--params-file', str(f))]
    return [*executable('composed'), *names, '--ros-args', '-r', f'__ns:={namespace}', *files,
            '-p', f'lockstep:={str(lockstep).lower()}', *[a for p in extra for a in ('-p', p)]]


# ---------------------------------------------------------------------------- readiness

def node_topics(node: Any, topic: str, kind: str) -> set[tuple[str, str]]:
    """(node name, namespace) of the publishers (``kind='pub'``) or subscribers of
    ``topic`` (resolved in ``node``'s namespace), as ``node`` discovered them."""
    name = node.resolve_topic_name(topic)
    infos = (node.get_publishers_info_by_topic(name) if kind == 'pub'
             else node.get_subscriptions_info_by_topic(name))
    return {(i.node_name, i.node_namespace) for i in infos}


def serves(node: Any, who: tuple[str, str], service: str) -> bool:
    """Whether node ``who`` = (name, namespace) offers ``service`` (resolved in ``node``'s
    namespace)."""
    full = node.resolve_service_name(service)
    try:
        services = node.get_service_names_and_types_by_node(*who)
    except Exception:
        return False
    return any(name == full for name, _types in services)


def missing(node: Any, namespace: str, *, recorder: str | None = None,
            recorded: Sequence[str] = (), navigator: bool = False) -> list[str]:
    """What the glider graph in ``namespace`` still lacks, as ``node`` sees it (empty: up).

    Up means: the simulator publishes ``odom``, the controller publishes ``actuator_cmd``
    and subscribes ``odom``, guidance publishes ``setpoint`` and ``guidance_status`` and
    serves ``set_target`` (it offers the service only once it knows the glider's position,
    docs/CONTRACT.md), with ``navigator`` (onboard navigation) the navigator publishes
    ``nav/odom`` and subscribes ``imu``, and the recorder node named ``recorder`` (if
    given) in ``namespace`` subscribes every topic of ``recorded``.
    """
    ns = namespace if namespace.startswith('/') else '/' + namespace
    ns = ns.rstrip('/') or '/'
    want = [
        ('simulator', 'odom', 'pub'), ('controller', 'actuator_cmd', 'pub'),
        ('controller', 'odom', 'sub'), ('guidance', 'setpoint', 'pub'),
        ('guidance', 'guidance_status', 'pub')]
    if navigator:
        want += [('navigator', 'nav/odom', 'pub'), ('navigator', 'imu', 'sub')]
    if recorder is not None:
        want += [(recorder, topic, 'sub') for topic in recorded]
    lacking = [f'{who} {"publishing" if kind == "pub" else "subscribing"} {topic}'
               for who, topic, kind in want if (who, ns) not in node_topics(node, topic, kind)]
    if not serves(node, ('guidance', ns), 'set_target'):
        lacking.append('guidance serving set_target')
    return lacking

"""Isolation of test and bench runs: ROS_DOMAIN_ID leases and node process groups.

A lease holds an exclusive ``fcntl.flock`` on one lock file per candidate domain id under a
directory in the system temp dir. Two holders can never have the same id, whether they are
two pytest runs, two benches or two fixtures of one process (flock locks belong to the open
file, not to the process), and a crashed holder releases its id when the kernel closes its
file. The environment of a lease restricts the DDS transport to the loopback interface
(:func:`loopback_env`: ``config/fastdds_loopback.xml``), so no run hears another, a user's
graph or the network, and none is seen from the network. A process started without a Fast
DDS profile gets ``config/fastdds_shm.xml`` (:func:`default_profile`): both profiles give the
shared-memory transport a health check a stalled process survives.

Node processes are started in their own session (process group) and stopped by signalling
that group: SIGINT, then SIGTERM, then SIGKILL.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import itertools
import os
import signal
import subprocess
import tempfile
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO

DOMAIN_IDS = range(1, 101)
"""Candidate ROS_DOMAIN_IDs of leases (0, the default, and ids above 100 stay free)."""

LOCK_DIR_ENV = 'GLIDER_ROS_LOCK_DIR'
"""Environment variable overriding the directory of the lock files."""

_ENV_DROP = ('ROS_LOCALHOST_ONLY', 'ROS_STATIC_PEERS', 'ROS_DISCOVERY_SERVER',
             'FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')
#: the variable Fast DDS 2.x (ROS 2 Jazzy) reads its default XML profiles from
PROFILES_ENV = 'FASTRTPS_DEFAULT_PROFILES_FILE'
#: discovery range used with the loopback profile: LOCALHOST makes rmw_fastrtps open further
#: UDP sockets on 0.0.0.0 and the host's address; the profile keeps every packet on loopback
LOOPBACK_RANGE = 'SUBNET'

_start_offset = itertools.count()


class DomainLeaseError(RuntimeError):
    """No domain id could be leased within the timeout."""


def lock_dir() -> Path:
    """Return the directory of the lock files (``$GLIDER_ROS_LOCK_DIR`` or a temp dir)."""
    path = Path(os.environ.get(LOCK_DIR_ENV) or Path(tempfile.gettempdir()) /
                'glider_ros_domain_locks')
    path.mkdir(parents=True, exist_ok=True)
    return path


def loopback_profile() -> Path:
    """The Fast DDS profile that keeps the transport on the loopback interface."""
    from glider_ros.model.scenario import config_dir

    return config_dir() / 'fastdds_loopback.xml'


def shm_profile() -> Path:
    """The Fast DDS profile of a process started without one: the built-in transports with
    the shared-memory health check at 30 s (``config/fastdds_shm.xml`` says why)."""
    from glider_ros.model.scenario import config_dir

    return config_dir() / 'fastdds_shm.xml'


def default_profile(env: Mapping[str, str]) -> Path | None:
    """The profile a glider_ros process should load when ``env`` names none: :func:`shm_profile`
    for Fast DDS (``RMW_IMPLEMENTATION`` unset or ``rmw_fastrtps*``); None when ``env`` names
    a profile file (``FASTRTPS_`` or ``FASTDDS_DEFAULT_PROFILES_FILE``), when the working
    directory has ``DEFAULT_FASTRTPS_PROFILES.xml`` (Fast DDS loads that one then), for
    another middleware, or with ``RMW_FASTRTPS_USE_QOS_FROM_XML=1`` (the user's XML rules)."""
    if env.get(PROFILES_ENV) or env.get('FASTDDS_DEFAULT_PROFILES_FILE'):
        return None
    if not env.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp').startswith('rmw_fastrtps'):
        return None
    if env.get('RMW_FASTRTPS_USE_QOS_FROM_XML') == '1':
        return None
    if Path('DEFAULT_FASTRTPS_PROFILES.xml').is_file():
        return None
    return shm_profile()


def default_profile_env(base: Mapping[str, str] | None = None) -> dict[str, str]:
    """Return `base` (default ``os.environ``) with :func:`default_profile` set, if any."""
    env = dict(os.environ if base is None else base)
    profile = default_profile(env)
    if profile is not None:
        env[PROFILES_ENV] = str(profile)
    return env


def loopback_env(base: Mapping[str, str] | None = None) -> dict[str, str]:
    """Return `base` (default ``os.environ``) with the DDS transport on loopback only.

    UDPv4 bound to 127.0.0.1 (discovery multicast on that interface) and shared memory: no
    socket on 0.0.0.0 or another interface (``ss -uanp``). Other Fast DDS profile variables
    and ``ROS_LOCALHOST_ONLY`` are removed.
    """
    env = dict(os.environ if base is None else base)
    for key in ('ROS_LOCALHOST_ONLY', 'FASTDDS_DEFAULT_PROFILES_FILE'):
        env.pop(key, None)
    env[PROFILES_ENV] = str(loopback_profile())
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = LOOPBACK_RANGE
    return env


def isolated_env(domain_id: int, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """Return `base` (default ``os.environ``) set to `domain_id`, transport on loopback only.

    Variables that would widen discovery (``ROS_STATIC_PEERS``, a discovery server, another
    Fast DDS profile file) or conflict with the range (``ROS_LOCALHOST_ONLY``) are removed;
    then :func:`loopback_env`.
    """
    env = dict(os.environ if base is None else base)
    for key in _ENV_DROP:
        env.pop(key, None)
    env['ROS_DOMAIN_ID'] = str(domain_id)
    return loopback_env(env)


class DomainLease:
    """Exclusive use of one ROS_DOMAIN_ID for the lifetime of the context.

    Parameters
    ----------
    timeout : float
        s, how long to wait for a free id when all candidates are held.
    candidates : Sequence[int]
        Domain ids to choose from.

    Examples
    --------
    >>> with DomainLease() as lease:
    ...     subprocess.run(cmd, env=lease.env)
    """

    def __init__(self, timeout: float = 60.0, candidates: Sequence[int] = DOMAIN_IDS) -> None:
        self.timeout = timeout
        self.candidates = tuple(candidates)
        self._file: IO[bytes] | None = None
        self._domain_id: int | None = None

    @property
    def domain_id(self) -> int:
        """The leased ROS_DOMAIN_ID (only while the lease is held)."""
        if self._domain_id is None:
            raise RuntimeError('the domain lease is not held')
        return self._domain_id

    @property
    def env(self) -> dict[str, str]:
        """A copy of ``os.environ`` for subprocesses: the leased id, loopback transport."""
        return isolated_env(self.domain_id)

    def _try(self, domain_id: int) -> bool:
        f = open(lock_dir() / f'domain_{domain_id:03d}.lock', 'ab')  # held for the lease
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            f.close()
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                return False
            raise
        f.truncate(0)
        f.write(f'{os.getpid()}\n'.encode())
        f.flush()
        self._file, self._domain_id = f, domain_id
        return True

    def acquire(self) -> int:
        """Take a free id (waiting up to `timeout`) and return it."""
        if self._file is not None:
            raise RuntimeError('the domain lease is already held')
        n = len(self.candidates)
        # Start at a different candidate per process and per lease so that consecutive
        # leases do not reuse the id just released; exclusivity comes from the lock alone.
        start = (os.getpid() + 7 * next(_start_offset)) % n
        order = self.candidates[start:] + self.candidates[:start]
        deadline = time.monotonic() + self.timeout
        while True:
            if any(self._try(d) for d in order):
                return self.domain_id
            if time.monotonic() > deadline:
                raise DomainLeaseError(f'all {n} ROS domain ids in {lock_dir()} are leased')
            time.sleep(0.2)

    def release(self) -> None:
        """Give the id back (closing the lock file releases the lock)."""
        if self._file is not None:
            self._file.close()
        self._file, self._domain_id = None, None

    def __enter__(self) -> DomainLease:
        self.acquire()
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def start_process(cmd: Sequence[str], env: Mapping[str, str], log: Path | None = None,
                  **popen: object) -> subprocess.Popen:
    """Start `cmd` in its own session (process group) with stdout+stderr to `log`.

    Parameters
    ----------
    cmd : Sequence[str]
        Command line.
    env : Mapping[str, str]
        Environment, normally a lease's ``env``.
    log : Path, optional
        File receiving stdout and stderr; default: inherit them.
    **popen
        Further ``subprocess.Popen`` arguments (e.g. ``stdout=subprocess.PIPE``).
    """
    kwargs: dict[str, object] = {'env': dict(env), 'start_new_session': True}
    if log is not None:
        out = open(log, 'wb')
        kwargs.update(stdout=out, stderr=subprocess.STDOUT)
    kwargs.update(popen)
    try:
        return subprocess.Popen(list(cmd), **kwargs)  # type: ignore[call-overload]
    finally:
        if log is not None:
            out.close()


def stop_process(proc: subprocess.Popen, grace: float = 5.0) -> int:
    """Stop the process group of `proc`: SIGINT, SIGTERM, SIGKILL; return its exit code.

    Each signal gets `grace` s (SIGTERM and SIGKILL half of it) to take effect.
    """
    for sig, wait in ((signal.SIGINT, grace), (signal.SIGTERM, grace / 2),
                      (signal.SIGKILL, grace / 2)):
        if proc.poll() is not None:
            break
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(wait)
        except subprocess.TimeoutExpired:
            continue
    code = proc.wait()
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)  # children left in the group by the leader
    return code

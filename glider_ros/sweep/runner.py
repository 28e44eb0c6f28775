"""Run a sweep on Dask distributed: an embedded local cluster (one single-threaded worker
process per core) or an existing scheduler; rows are journalled as they arrive.

Runs go to the workers in chunks (one task per chunk, ``chunk`` runs each). A worker that
dies takes its task with it; the scheduler gives the task to another worker (Dask's
``allowed-failures``), and the journal keeps one row per run number, so a run finished twice
is counted once. A task that keeps killing workers (``KilledWorker``) becomes failed rows.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import logging
import math
import multiprocessing
import multiprocessing.forkserver
import os
import signal
import threading
import time
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from glider_ros.model.params import GliderConfigError
from glider_ros.model.scenario import Scenario
from glider_ros.sweep.results import (
    Journal,
    atomic_write,
    summarize,
    write_figures,
    write_table,
)
from glider_ros.sweep.run import FAILED, METRIC_COLUMNS, run_chunk
from glider_ros.sweep.spec import Sweep

__all__ = ["Progress", "SchedulerUnreachableError", "SweepOutput", "execute", "fingerprint"]

JOURNAL = "journal.jsonl"
TABLE = "results.parquet"
SUMMARY = "summary.json"
#: the most runs in one Dask task (tens of seconds of a worker at most: a killed worker loses
#: little, and the progress line moves)
MAX_CHUNK = 25
STAMP = "sweep.json"  # which sweep (file digest, seed, samples) the directory holds


class SchedulerUnreachableError(RuntimeError):
    """The scheduler address did not answer within the connect timeout."""


@dataclass(frozen=True)
class Progress:
    """What the progress line shows."""

    done: int  # runs in the journal (this session and earlier ones)
    failed: int
    total: int
    elapsed_s: float  # wall time of this session
    eta_s: float | None


@dataclass(frozen=True)
class SweepOutput:
    """The files a finished sweep wrote and its summary."""

    table: Path
    summary_file: Path
    figures: list[Path]
    summary: dict[str, Any]


def fingerprint(sweep: Sweep) -> str:
    """Digest of what decides the runs: the sweep file's text, its base parameters, the seed."""
    h = hashlib.sha256(sweep.file.read_bytes())
    h.update(json.dumps(sweep.base, sort_keys=True, default=str).encode())
    h.update(f"{sweep.seed}:{sweep.samples}:{sweep.loop}".encode())
    return h.hexdigest()


def _prepare_dir(out: Path, sweep: Sweep, resume: bool) -> None:
    out.mkdir(parents=True, exist_ok=True)
    stamp = out / STAMP
    doc = {"sweep_file": str(sweep.file), "fingerprint": fingerprint(sweep),
           "seed": sweep.seed, "samples": sweep.samples}
    journal = out / JOURNAL
    # finished runs are not to be lost; a sweep stopped before its first run left only the
    # stamp: it starts afresh
    if (journal.is_file() and journal.stat().st_size > 0) or (out / TABLE).exists():
        if not resume:
            raise GliderConfigError(f"{out} already holds a sweep: add --resume to continue "
                                    "it, or give another --out")
        old = json.loads(stamp.read_text()) if stamp.exists() else {}
        if old.get("fingerprint") != doc["fingerprint"]:
            raise GliderConfigError(f"{out} holds another sweep (file, scenario or seed "
                                    "changed): give another --out")
    atomic_write(stamp, (json.dumps(doc, indent=2) + "\n").encode())


def _compile_fast_loop(sc: Scenario) -> None:
    """Fly a few periods of ``sc`` on the fast loop: numba compiles it into its cache."""
    from glider_ros.model.fast import run_fast
    from glider_ros.model.simulate import build_mission

    short = dataclasses.replace(sc, info=dataclasses.replace(
        sc.info, time_limit=20 * sc.timing.control_period))
    try:
        run_fast(build_mission(short))
    except Exception:
        logging.getLogger(__name__).debug("warm-up run failed", exc_info=True)


def _warm_up(sweep: Sweep, values: tuple[tuple[float, ...], ...],
             notice: Callable[[str], None] | None = None) -> None:
    """Compile the fast loop into numba's cache once, before the local workers start (they
    load it then instead of each compiling it); ``notice`` is told so first (it takes a
    minute or more: the user must not think the sweep hangs), with where numba caches it.

    The compile runs in a child process ignoring SIGINT (forked from the quiet forkserver),
    this one waiting for it: Ctrl-C
    reaches this process at once and ends the child (numba's compile, in-process, let a
    KeyboardInterrupt be swallowed by a finalizer and went on). Nothing to do when the cache
    holds the loop already, or when numba has nowhere to keep it (each worker compiles)."""
    with _ctrl_c_deferred():  # a Ctrl-C inside numba's import and this check was lost
        from glider_ros.model.fast.cache import cache_directory, is_compiled

        if is_compiled():
            return
        where = cache_directory()
    if where is None:
        if notice is not None:
            notice("compiling the fast closed loop, a minute or more (numba finds no "
                   "writable cache directory: every sweep compiles it again; set "
                   "NUMBA_CACHE_DIR to one)")
        return
    child = _quiet_forkserver().Process(
        target=_compile_fast_loop, args=(sweep.scenario_for(values),), daemon=True)
    try:
        child.start()
        if notice is not None:
            notice(f"compiling the fast closed loop, a minute or more (once; cached in "
                   f"{where})")
        child.join()
    finally:
        if child.is_alive():
            child.terminate()
            child.join()


def _failed_rows(sweep: Sweep, chunk: list[tuple[int, Any]], err: str) -> list[dict[str, Any]]:
    rows = []
    for run, values in chunk:
        row: dict[str, Any] = {"run": run}
        row.update(zip(sweep.columns, (v for vs in values for v in vs), strict=True))
        row.update(outcome=FAILED, error=err, **dict.fromkeys(METRIC_COLUMNS), loop=None,
                   track_north=[], track_east=[], track_depth=[])
        rows.append(row)
    return rows


def _quiet_forkserver() -> multiprocessing.context.BaseContext:
    """The forkserver context, its server started with SIGINT ignored.

    Every process forked from it inherits that: the compile child, the local cluster's
    workers, a worker its nanny restarts. Ctrl-C reaches the whole process group and this
    process alone answers it (it closes the cluster; a worker killed by it printed a
    traceback before the one-line message). SIGINT is ignored here only for the fork and
    exec of the server (milliseconds, once): ignoring it for the cluster's start-up instead
    lost a Ctrl-C of those seconds, and the sweep ran on to its end."""
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        multiprocessing.forkserver.ensure_running()
    finally:
        if main:
            signal.signal(signal.SIGINT, previous)
    return multiprocessing.get_context("forkserver")


@contextlib.contextmanager
def _ctrl_c_deferred() -> Iterator[None]:
    """A Ctrl-C inside is raised as KeyboardInterrupt at its end: one raised inside the local
    cluster's start-up left a half-built cluster (a traceback at exit), and one in the imports
    of dask, distributed and numba (``_warm_up``'s cache check) was lost 8 times in 10 (the
    sweep ran on to its end and exited 0, a loaded machine)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    interrupted: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, _frame: interrupted.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if interrupted:
        raise KeyboardInterrupt


def _connect(scheduler: str | None, workers: int, timeout: float) -> tuple[Any, Any]:
    """(client, cluster or None)."""
    from distributed import Client, LocalCluster
    from distributed.comm import get_address_host_port

    if scheduler:
        try:  # before a Client: a half-built one prints a traceback at exit
            get_address_host_port(scheduler)
        except ValueError as exc:
            raise SchedulerUnreachableError(
                f"--scheduler {scheduler!r} is not a scheduler address ({exc}): give "
                "tcp://HOST:PORT") from None
        try:
            return Client(scheduler, timeout=timeout, set_as_default=False), None
        except (OSError, TimeoutError, ValueError) as exc:
            msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise SchedulerUnreachableError(
                f"cannot reach the Dask scheduler at {scheduler} within {timeout:g} s "
                f"({msg})") from None
    # the workers' logs stay quiet: a run that raises comes back as its failed row, a lost
    # worker as KilledWorker; what they logged at ERROR was their heartbeat to a scheduler
    # already closed by a Ctrl-C (a traceback on the sweep's stderr, a CI run)
    _quiet_forkserver()
    cluster = None
    try:
        with _ctrl_c_deferred(), warnings.catch_warnings():
            # its HTTP server (health, metrics) takes another port when 8787 is taken (two
            # sweeps at once): distributed warns on stderr, which is the sweep's one line
            warnings.filterwarnings("ignore", message="Port .* is already in use")
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=logging.CRITICAL)
            client = Client(cluster, set_as_default=False)
        return client, cluster
    except BaseException:
        if cluster is not None:
            cluster.close()
        raise


def execute(sweep: Sweep, out: Path, *, scheduler: str | None = None,
            workers: int | None = None, chunk: int | None = None, resume: bool = False,
            connect_timeout: float = 5.0,
            progress: Callable[[Progress], None] | None = None,
            notice: Callable[[str], None] | None = None) -> SweepOutput:
    """Run the pending runs of ``sweep`` into ``out`` and write the results.

    Parameters
    ----------
    scheduler
        Address of a running Dask scheduler (``tcp://host:8786``); None starts a local
        cluster of ``workers`` processes (default: one per core).
    chunk
        Runs per task (default: about 4 tasks per worker, at most ``MAX_CHUNK`` runs each).
    resume
        Continue the sweep already in ``out`` (its finished runs are not redone).

    Raises
    ------
    GliderConfigError
        ``out`` holds another sweep, or a sweep and ``resume`` is not set.
    SchedulerUnreachableError
        ``scheduler`` did not answer within ``connect_timeout`` s.
    """
    with _ctrl_c_deferred():  # a Ctrl-C inside these imports was lost (the sweep ran on)
        import dask
        from distributed import as_completed
        from distributed.scheduler import KilledWorker

    _prepare_dir(out, sweep, resume)
    journal = Journal(out / JOURNAL)
    draws = sweep.draws()
    pending = [(i, draws[i]) for i in range(sweep.samples) if i not in journal.rows]
    n_workers = workers or os.cpu_count() or 1
    t0 = time.perf_counter()
    fresh_sim = fresh_cpu = 0.0
    failed = sum(1 for r in journal.rows.values() if r["outcome"] == FAILED)
    try:
        if pending:
            if sweep.loop == "fast" and scheduler is None:
                _warm_up(sweep, pending[0][1], notice)
            # the local workers fork from the quiet forkserver (a restarted one too)
            forkserver = {"distributed.worker.multiprocessing-method": "forkserver"}
            with dask.config.set(forkserver if scheduler is None else {}):
                client, cluster = _connect(scheduler, n_workers, connect_timeout)
                try:
                    if scheduler is not None:
                        n_workers = max(1, len(client.scheduler_info().get("workers", {})))
                    size = chunk or max(1, min(MAX_CHUNK,
                                               math.ceil(len(pending) / (4 * n_workers))))
                    chunks = [pending[i:i + size] for i in range(0, len(pending), size)]
                    tag = fingerprint(sweep)[:12]
                    remote = client.scatter(sweep, broadcast=True)
                    futures = {client.submit(run_chunk, remote, c, key=f"glider-sweep-{tag}-"
                                             f"{c[0][0]}", pure=False, retries=0): c
                               for c in chunks}
                    done0 = len(journal.rows)
                    for fut in as_completed(list(futures), loop=client.loop):
                        c = futures[fut]
                        try:
                            rows, cpu = fut.result()
                        except KilledWorker as exc:
                            rows, cpu = _failed_rows(sweep, c, f"KilledWorker: {exc}"), 0.0
                        except Exception as exc:
                            err = f"{type(exc).__name__}: {exc}"
                            rows, cpu = _failed_rows(sweep, c, err), 0.0
                        new = journal.add(rows)
                        fresh_sim += sum(r.get("sim_time_s") or 0.0 for r in new)
                        fresh_cpu += cpu
                        failed += sum(1 for r in new if r["outcome"] == FAILED)
                        if progress is not None:
                            n = len(journal.rows)
                            el = time.perf_counter() - t0
                            rate = (n - done0) / el if el > 0 else 0.0
                            eta = (sweep.samples - n) / rate if rate > 0 else None
                            progress(Progress(n, failed, sweep.samples, el, eta))
                finally:
                    client.close()
                    if cluster is not None:
                        cluster.close()
    finally:
        journal.close()
    wall = time.perf_counter() - t0
    rows = [journal.rows[i] for i in sorted(journal.rows)]
    planar = sweep.base.get("scenario", {}).get("model") == "planar"
    write_table(out / TABLE, rows, sweep.columns, sweep.integer_columns)
    head = {
        "sweep_file": str(sweep.file), "scenario": sweep.scenario, "samples": sweep.samples,
        "seed": sweep.seed, "loop": sweep.loop, "workers": n_workers,
        "scheduler": scheduler or "local", "runs_this_session": len(pending),
        "wall_time_s": wall,
        "sim_per_wall_s": fresh_sim / wall if pending and wall > 0 else None,
        "worker_cpu_time_s": fresh_cpu,
        "sim_per_worker_cpu_s": fresh_sim / fresh_cpu if fresh_cpu > 0 else None,
    }
    summary = summarize(rows, sweep.columns, head)
    atomic_write(out / SUMMARY, (json.dumps(summary, indent=2) + "\n").encode())
    figures = write_figures(out / "figures", rows, sweep.columns, planar)
    return SweepOutput(out / TABLE, out / SUMMARY, figures, summary)

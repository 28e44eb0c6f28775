"""Sweeps (issue 16): sweep files checked before any run, reproducible draws, real Dask
clusters (embedded and through a scheduler address), a failed run as a row, a worker killed
mid-sweep, --resume, the same seed giving the identical Parquet table."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from glider_ros.cli.sweep import main as sweep_main
from glider_ros.model.params import GliderConfigError
from glider_ros.sweep.results import wilson_interval
from glider_ros.sweep.runner import JOURNAL, STAMP, TABLE, _prepare_dir, execute
from glider_ros.sweep.spec import load_sweep

BIN = Path(sys.executable).parent

# Short 3D missions (targets 60-120 m from the start): a run takes milliseconds compiled.
SHORT = """
sweep:
  scenario: aligned_3d
  samples: {samples}
  seed: {seed}
  loop: {loop}
parameters:
  target.position_ned: {{ring: {{center: [20.0, 20.0], radius: [60.0, 120.0],
                                 bearing_deg: [-30.0, 60.0]}}}}
  initial.yaw_offset_deg: {{uniform: [-20.0, 20.0]}}
{extra}"""


def sweep_file(tmp_path: Path, samples: int = 8, seed: int = 3, loop: str = "fast",
               extra: str = "", name: str = "short.yaml") -> Path:
    f = tmp_path / name
    f.write_text(SHORT.format(samples=samples, seed=seed, loop=loop, extra=extra))
    return f


# ----------------------------------------------------------------------------- the file


def test_unknown_parameter_path_is_refused_naming_it(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    f = sweep_file(tmp_path, extra="  vehicle.K_X: {uniform: [1.0, 2.0]}\n")
    with pytest.raises(GliderConfigError, match=r"parameters\.vehicle\.K_X: unknown parameter"):
        load_sweep(f)
    f2 = sweep_file(tmp_path, extra="  sonar.range: {value: 3.0}\n", name="b.yaml")
    with pytest.raises(GliderConfigError, match=r"parameters\.sonar\.range: unknown parameter"):
        load_sweep(f2)
    assert sweep_main([str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "vehicle.K_X" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()  # refused before any run


@pytest.mark.parametrize("extra, match", [
    ("  guidance.d_max: {uniform: [-5.0, 50.0]}\n", r"guidance\.d_max: -5\.0 is outside"),
    ("  guidance.cylinder_radius: {choice: [5.0, 0.0]}\n",
     r"guidance\.cylinder_radius: 0\.0 is outside"),
    ("  vehicle.m_bar: {uniform: [-1.0, 1.0], relative: true}\n",
     r"vehicle\.m_bar: -9\.0 is outside"),
    ("  guidance.V_d: {normal: [0.3, 0.05]}\n", r"guidance\.V_d: a normal distribution is "
                                               "unbounded"),
    ("  initial.yaw_offset_deg: {uniform: [10.0, -10.0]}\n", r"low <= high"),
    ("  target.position_ned: {uniform: [1.0, 2.0]}\n", r"target\.position_ned: a vector"),
    ("  sensors.seed: {integers: [9, 2]}\n", r"sensors\.seed\.integers: \[low, high\]"),
    ("  sensors.seed: {uniform: [1.0, 9.0]}\n", r"sensors\.seed: 1\.0 is outside.*integer"),
])
def test_distribution_outside_the_valid_range_is_refused(tmp_path: Path, extra: str,
                                                         match: str) -> None:
    with pytest.raises(GliderConfigError, match=match):
        load_sweep(sweep_file(tmp_path, extra=extra))


def test_same_file_and_seed_give_the_same_draws(tmp_path: Path) -> None:
    a = load_sweep(sweep_file(tmp_path, samples=20))
    b = load_sweep(sweep_file(tmp_path, samples=20, name="copy.yaml"))
    assert a.draws() == b.draws()
    c = load_sweep(sweep_file(tmp_path, samples=20, seed=4, name="seed4.yaml"))
    assert c.draws() != a.draws()
    # a parameter's own stream: adding another parameter leaves its draws unchanged
    d = load_sweep(sweep_file(tmp_path, samples=20, name="more.yaml",
                              extra="  vehicle.K_D: {uniform: [0.9, 1.1], relative: true}\n"))
    assert [v[:2] for v in d.draws()] == a.draws()
    k_d = [v[2][0] for v in d.draws()]
    assert min(k_d) >= 0.9 * 45.0 and max(k_d) <= 1.1 * 45.0 and len(set(k_d)) == 20
    for (n, e, depth), _ in a.draws():
        r = ((n - 20.0) ** 2 + (e - 20.0) ** 2) ** 0.5
        assert 60.0 <= r <= 120.0 and depth == 0.0


def test_scale_on_a_gridded_field_checked_against_the_file(tmp_path: Path) -> None:
    f = tmp_path / "g.yaml"
    text = ("sweep: {scenario: gridded_3d, samples: 4, seed: 1}\n"
            "parameters:\n  current.scale: {uniform: [%s]}\n")
    f.write_text(text % "0.5, 1.5")
    sweep = load_sweep(f)
    scales = [sweep.scenario_for(v).current.scale for v in sweep.draws()]
    assert all(0.5 <= c <= 1.5 for c in scales) and len(set(scales)) == 4
    f.write_text(text % "0.5, 500.0")  # the eddy's peak x 500 is implausible water
    with pytest.raises(GliderConfigError, match=r"current\.scale: 500\.0 is outside the valid "
                                                r"range: .*implausible"):
        load_sweep(f)


def test_noise_seeds_fly_on_the_scalar_loop_and_say_so(tmp_path: Path) -> None:
    from glider_ros.sweep.run import run_one

    f = tmp_path / "nav.yaml"  # navigation on the estimate: the compiled twin has none
    f.write_text("sweep: {scenario: crosscurrent_short_3d, samples: 2, seed: 4, loop: fast}\n"
                 "parameters:\n"
                 "  target.position_ned: {box: {north: [150.0, 150.0]}}\n"
                 "  guidance.d_max: {value: 30.0}\n"
                 "  sensors.seed: {integers: [1, 1000000]}\n")
    sweep = load_sweep(f)
    draws = sweep.draws()
    seeds = [int(v[2][0]) for v in draws]
    assert seeds[0] != seeds[1] and [sweep.scenario_for(v).sensors.seed for v in draws] == seeds
    rows = [run_one(sweep, i, v) for i, v in enumerate(draws)]
    assert [r["loop"] for r in rows] == ["scalar", "scalar"]
    assert [r["outcome"] for r in rows] == ["reached", "reached"], [r["error"] for r in rows]
    assert rows[0]["surfacings_for_fix"] == 0.0  # one dive: no fix before the end
    # the noise moves the flown track, so the miss; the same seed flies it again exactly
    assert rows[0]["closest_approach_m"] != rows[1]["closest_approach_m"]
    assert run_one(sweep, 0, draws[0]) == rows[0]


def test_a_noise_seed_is_an_integer_in_the_rows_and_the_table(tmp_path: Path) -> None:
    """``sensors.seed`` drawn as integers stays an int (it was stored as 734.0)."""
    from glider_ros.sweep.results import read_table, write_table

    sweep = load_sweep(sweep_file(tmp_path, samples=3,
                                  extra="  sensors.seed: {integers: [1, 1000]}\n"))
    assert sweep.integer_columns == ("sensors.seed",)
    seeds = [v[2][0] for v in sweep.draws()]
    assert all(type(seed) is int for seed in seeds), seeds
    rows = [{"run": i, **dict(zip(sweep.columns, (x for vs in v for x in vs), strict=True))}
            for i, v in enumerate(sweep.draws())]
    write_table(tmp_path / "t.parquet", rows, sweep.columns, sweep.integer_columns)
    table = read_table(tmp_path / "t.parquet")
    assert str(table.schema.field("sensors.seed").type) == "int64"
    assert table.column("sensors.seed").to_pylist() == seeds


def test_wilson_interval() -> None:
    lo, hi = wilson_interval(8, 10)
    assert lo == pytest.approx(0.4902, abs=1e-4) and hi == pytest.approx(0.9433, abs=1e-4)
    assert wilson_interval(0, 20)[0] == 0.0 and wilson_interval(20, 20)[1] == 1.0
    for n in range(1, 60):  # the rate itself always inside (rounding: 0 of 3 gave -6e-17)
        for k in (0, n // 3, n):
            lo, hi = wilson_interval(k, n)
            assert 0.0 <= lo <= k / n <= hi <= 1.0, (k, n)


# ----------------------------------------------------------------------------- clusters


def test_unreachable_scheduler_is_one_line_without_hanging(tmp_path: Path) -> None:
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t0 = time.monotonic()
    out = subprocess.run([str(BIN / "glider-sweep"), str(sweep_file(tmp_path)),
                          "--out", str(tmp_path / "o"), "--scheduler",
                          f"tcp://127.0.0.1:{port}", "--connect-timeout", "1"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, out.stderr
    assert out.stderr.count("\n") == 1 and "cannot reach the Dask scheduler" in out.stderr
    assert time.monotonic() - t0 < 45
    # an address without a port: one line (a traceback of distributed's Client followed it)
    out = subprocess.run([str(BIN / "glider-sweep"), str(sweep_file(tmp_path)),
                          "--out", str(tmp_path / "o"), "--scheduler", "nonsense"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and out.stderr.count("\n") == 1, out.stderr
    assert "'nonsense' is not a scheduler address (missing port number" in out.stderr


def test_local_cluster_failed_rows_resume_and_identical_table(tmp_path: Path) -> None:
    # d_min and d_max are each valid against the base, not always together: those runs raise
    extra = ("  guidance.d_min: {uniform: [1.0, 90.0]}\n"
             "  guidance.d_max: {uniform: [10.0, 100.0]}\n")
    f = sweep_file(tmp_path, samples=8, extra=extra)
    sweep = load_sweep(f)
    bad = [i for i, v in enumerate(sweep.draws()) if v[2][0] >= v[3][0]]
    assert 0 < len(bad) < 8  # the seed draws both kinds of run
    a = execute(sweep, tmp_path / "a", workers=2, chunk=1)
    table = pq.read_table(a.table).to_pylist()
    assert [r["run"] for r in table] == list(range(8))
    failed = [r["run"] for r in table if r["outcome"] == "failed"]
    assert failed == bad
    assert all("d_min < d_max" in r["error"] for r in table if r["outcome"] == "failed")
    assert all(r["outcome"] == "reached" and r["closest_approach_m"] <= 10.0
               for r in table if r["outcome"] != "failed")
    assert a.summary["failed"] == len(bad) and a.summary["runs"] == 8
    assert a.summary["success_rate"] == pytest.approx((8 - len(bad)) / 8)
    for r in table:  # the energy model's figures of every finished run
        if r["outcome"] == "failed":
            assert r["energy_total_wh"] is None
            continue
        parts = [r[f"energy_{c}_wh"] for c in ("pump", "shifter", "hotel", "comms")]
        assert min(parts[:3]) > 0.0 <= parts[3]  # no call if the dive never armed it
        assert r["energy_total_wh"] == pytest.approx(sum(parts))
        assert 0.0 < r["wh_per_km"] < 100.0
    assert a.summary["energy"]["energy_total_wh"]["n"] == 8 - len(bad)
    assert a.summary["energy"]["wh_per_km"]["p50"] > 0.0
    assert 0.0 < a.summary["worker_cpu_time_s"] and a.summary["sim_per_worker_cpu_s"] > 0.0
    assert {p.name for p in a.figures} >= {"miss_distance.png", "tracks.png",
                                          "sensitivity.png"}
    reference = a.table.read_bytes()

    # interrupted: three rows and a torn line left in the journal -> --resume runs the rest
    lines = (tmp_path / "a" / JOURNAL).read_text().splitlines()
    (tmp_path / "a" / JOURNAL).write_text("\n".join(lines[:3]) + "\n" + lines[3][:40])
    with pytest.raises(GliderConfigError, match="--resume"):
        execute(sweep, tmp_path / "a", workers=1)
    again = execute(sweep, tmp_path / "a", workers=1, chunk=3, resume=True)
    assert again.summary["runs_this_session"] == 5
    assert again.table.read_bytes() == reference

    # the same file and seed elsewhere, other workers and chunks: the identical table
    b = execute(load_sweep(f), tmp_path / "b", workers=1, chunk=4)
    assert b.table.read_bytes() == reference


def test_journal_keeps_one_row_per_run_across_tasks_and_sessions(tmp_path: Path) -> None:
    from glider_ros.sweep.results import Journal

    j = Journal(tmp_path / JOURNAL)
    assert [r["run"] for r in j.add([{"run": 0, "x": 1}, {"run": 2, "x": 1}])] == [0, 2]
    # a task finished twice (its worker died after sending) and a run repeated in a task
    assert [r["run"] for r in j.add([{"run": 2, "x": 9}, {"run": 1, "x": 1},
                                     {"run": 1, "x": 9}])] == [1]
    assert j.add([{"run": 0, "x": 9}]) == []
    j.close()
    lines = [json.loads(line) for line in (tmp_path / JOURNAL).read_text().splitlines()]
    assert lines == [{"run": 0, "x": 1}, {"run": 2, "x": 1}, {"run": 1, "x": 1}]
    assert Journal(tmp_path / JOURNAL).rows == {0: lines[0], 1: lines[2], 2: lines[1]}


def _wait_rows(journal: Path, n: int, proc: subprocess.Popen, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while not journal.exists() or len(journal.read_text().splitlines()) < n:
        assert proc.poll() is None, "the sweep ended before the kill"
        assert time.monotonic() < deadline, f"fewer than {n} rows in {timeout} s"
        time.sleep(0.1)


def _ctrl_c_sweep(args: list[str], err_file: Path, ready: Callable[[], bool],
                  env: dict[str, str] | None = None, delay: float = 0.0) -> int:
    """Start ``glider-sweep ARGS`` in its own process group as a shell starts it (SIGINT not
    ignored), wait until ``ready()`` and ``delay`` s more, send SIGINT to the whole group
    (the local cluster's processes too, as Ctrl-C does), return the exit status once every
    process of the group is gone."""
    with open(err_file, "w") as err:
        proc = subprocess.Popen(
            [str(BIN / "glider-sweep"), *args], stdout=subprocess.DEVNULL, stderr=err,
            start_new_session=True, env=env,
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        try:
            deadline = time.monotonic() + 240
            while not ready():
                assert proc.poll() is None, err_file.read_text()
                assert time.monotonic() < deadline, "not ready to be interrupted in 240 s"
                time.sleep(0.02)
            time.sleep(delay)
            os.killpg(proc.pid, signal.SIGINT)
            status = proc.wait(timeout=120)
            deadline = time.monotonic() + 30
            while True:  # the cluster's processes (the same group) end with it
                try:
                    os.killpg(proc.pid, 0)
                except ProcessLookupError:
                    return status
                assert time.monotonic() < deadline, "a process of the sweep outlived it"
                time.sleep(0.2)
        finally:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def test_ctrl_c_is_one_line_and_status_130(tmp_path: Path) -> None:
    """Ctrl-C mid-sweep: one line on stderr and 130 (the workers printed a distributed.nanny
    CancelledError traceback each before it), nothing left running, the finished runs in
    the journal."""
    f = sweep_file(tmp_path, samples=200, loop="scalar")  # ~1 s a run: still running
    out = tmp_path / "out"

    def two_rows() -> bool:
        journal = out / JOURNAL
        return journal.exists() and len(journal.read_text().splitlines()) >= 2

    assert _ctrl_c_sweep([str(f), "--out", str(out), "--workers", "2", "--chunk", "1",
                          "--quiet"], tmp_path / "err.txt", two_rows) == 130
    assert (tmp_path / "err.txt").read_text().splitlines() == [
        f"glider-sweep: interrupted; the finished runs are in {out / JOURNAL}: continue with "
        "--resume"]
    assert (out / JOURNAL).read_text().splitlines()


def test_ctrl_c_while_the_local_cluster_starts_stops_the_sweep(tmp_path: Path) -> None:
    """Ctrl-C in the seconds the local cluster's workers take to start (SIGINT 0.3 s after
    the sweep's stamp appears, just before the cluster starts): the sweep stops with its one
    line and 130 once the workers are up, nothing left running (the start-up ignored SIGINT:
    the Ctrl-C was lost and the sweep ran its 200 runs to the end, exit 0)."""
    f = sweep_file(tmp_path, samples=200, loop="scalar")
    out = tmp_path / "out"
    err_file = tmp_path / "err.txt"
    assert _ctrl_c_sweep([str(f), "--out", str(out), "--workers", "2", "--quiet"], err_file,
                         (out / STAMP).exists, delay=0.3) == 130, err_file.read_text()
    assert err_file.read_text().splitlines() == [
        "glider-sweep: interrupted; no run had finished (nothing to resume)"]
    assert not (out / JOURNAL).exists() or not (out / JOURNAL).read_text()


def test_ctrl_c_before_the_first_run_says_no_run_had_finished(tmp_path: Path) -> None:
    """Ctrl-C while the fast loop compiles (an empty numba cache: before any run can
    finish): the compile was said once on stderr before it began, naming the cache (the
    first sweep compiled for minutes without a word); then one line, 130; nothing
    half-written (the stamp alone: no journal, table, summary or figures), and the same
    --out starts afresh without --resume (the stamp refused it)."""
    cache = tmp_path / "numba"
    f = sweep_file(tmp_path, samples=4)
    out = tmp_path / "out"
    err_file = tmp_path / "err.txt"
    assert _ctrl_c_sweep([str(f), "--out", str(out), "--workers", "1", "--quiet"], err_file,
                         lambda: "compiling" in err_file.read_text(),
                         env=dict(os.environ, NUMBA_CACHE_DIR=str(cache))) == 130
    notice, *rest = err_file.read_text().splitlines()
    assert notice.startswith("glider-sweep: compiling the fast closed loop")
    assert f"cached in {cache}" in notice
    assert rest == ["glider-sweep: interrupted; no run had finished (nothing to resume)"]
    assert [p.name for p in out.iterdir()] == [STAMP]
    _prepare_dir(out, load_sweep(f), resume=False)  # not "already holds a sweep"


@pytest.mark.parametrize("after_s", [1.0, 2.0, 3.0, 4.0])
def test_ctrl_c_in_the_first_seconds_is_one_line_and_130(tmp_path: Path,
                                                         after_s: float) -> None:
    """Ctrl-C ``after_s`` s after the start (imports, the cache check, the cluster's start,
    the first runs): one line, 130, nothing left running, and the line says what is kept:
    the finished runs (valid journal rows), no run, or nothing written at all. A Ctrl-C
    inside the imports of dask, distributed and numba was lost about one time in three on a
    loaded machine: the sweep ran to its end and exited 0."""
    f = sweep_file(tmp_path, samples=40, loop="scalar")
    out = tmp_path / "out"
    err_file = tmp_path / "err.txt"
    status = _ctrl_c_sweep([str(f), "--out", str(out), "--workers", "2", "--quiet"],
                           err_file, lambda: True, delay=after_s)
    lines = err_file.read_text().splitlines()
    assert status == 130 and len(lines) == 1, (status, lines)
    journal = out / JOURNAL
    if journal.is_file() and journal.read_text():
        rows = [json.loads(line) for line in journal.read_text().splitlines()]
        assert rows and all(r["outcome"] for r in rows)
        assert lines[0] == (f"glider-sweep: interrupted; the finished runs are in {journal}: "
                            "continue with --resume")
    elif out.exists():
        names = sorted(p.name for p in out.iterdir())
        assert names in ([STAMP], sorted([STAMP, JOURNAL])), names
        assert lines[0] == "glider-sweep: interrupted; no run had finished (nothing to resume)"
    else:  # before the sweep's main, or before its directory
        assert lines[0] in ("glider-sweep: interrupted", "glider-sweep: interrupted; before the "
                            f"sweep began: nothing written ({out} not created)"), lines


def test_worker_killed_mid_sweep_loses_and_doubles_nothing(tmp_path: Path, node_process) -> None:
    env = {k: v for k, v in os.environ.items() if not k.startswith("ROS_")}
    sched_file = tmp_path / "scheduler.json"
    node_process([str(BIN / "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0",
                  "--no-dashboard", "--scheduler-file", str(sched_file)], name="scheduler",
                 env=env)
    deadline = time.monotonic() + 60
    while not sched_file.exists():
        assert time.monotonic() < deadline, "the scheduler wrote no address"
        time.sleep(0.1)
    address = json.loads(sched_file.read_text())["address"]
    workers = [node_process([str(BIN / "dask"), "worker", "--scheduler-file", str(sched_file),
                             "--nthreads", "1", "--nworkers", "1", "--no-dashboard",
                             "--name", f"w{i}"], name=f"worker{i}", env=env)
               for i in range(2)]
    samples = 14
    f = sweep_file(tmp_path, samples=samples, loop="scalar")  # ~1 s a run: time to kill
    out = tmp_path / "out"
    sweep = node_process([str(BIN / "glider-sweep"), str(f), "--out", str(out),
                          "--scheduler", address, "--chunk", "1", "--connect-timeout", "30"],
                         name="glider-sweep", env=env)
    _wait_rows(out / JOURNAL, 3, sweep.proc, timeout=240)
    os.killpg(workers[0].proc.pid, signal.SIGKILL)  # the worker and its nanny
    assert sweep.wait(timeout=300) == 0, sweep.output()
    runs = [json.loads(line)["run"] for line in (out / JOURNAL).read_text().splitlines()]
    assert sorted(runs) == list(range(samples))  # all present, exactly once
    table = pq.read_table(out / TABLE).to_pylist()
    assert [r["run"] for r in table] == list(range(samples))
    assert all(r["outcome"] == "reached" for r in table), [r["error"] for r in table]
    assert f"runs {samples}/{samples} done, 0 failed" in sweep.output()


def test_a_noise_seed_is_not_ranked_in_the_sensitivity() -> None:
    from glider_ros.sweep.results import sensitivity

    rows = [{"run": i, "outcome": "reached", "closest_approach_m": 1.0 + i, "vehicle.K_D": 0.9
             + 0.01 * i, "sensors.seed": 100.0 + i} for i in range(10)]
    assert [d["parameter"] for d in sensitivity(rows, ("sensors.seed", "vehicle.K_D"))] == [
        "vehicle.K_D"]


def test_figures_when_a_bin_is_all_reached_or_none(tmp_path: Path) -> None:
    from glider_ros.sweep.results import write_figures

    rows = [{"run": i, "current.speed": 0.01 * i, "outcome": "reached" if i < 6 else "timeout",
             "error": None,
             "closest_approach_m": 1.0 + 0.1 * i, "surfacing_distance_m": 20.0,
             "track_north": [0.0, 10.0 * i], "track_east": [0.0, 5.0], "track_depth": [0, 0]}
            for i in range(12)]
    paths = write_figures(tmp_path, rows, ("current.speed",), planar=False)
    assert {p.name for p in paths} == {"miss_distance.png", "success_vs_current.png",
                                       "tracks.png", "sensitivity.png"}
    assert all(p.stat().st_size > 1000 for p in paths)

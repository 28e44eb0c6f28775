"""``glider-sweep``: a Monte Carlo sweep of headless missions on Dask (docs/SWEEPS.md).

Usage::

    glider-sweep config/sweeps/aligned_3d_targets.yaml             # local cluster, 1 worker/core
    glider-sweep FILE --out runs/my-sweep --resume                 # continue an interrupted one
    glider-sweep FILE --scheduler tcp://head:8786                  # an existing Dask cluster
    glider-sweep FILE --workers 2 --chunk 5

Writes ``OUT/results.parquet``, ``OUT/summary.json`` and ``OUT/figures/*.png``; rows are
journalled as they arrive (``OUT/journal.jsonl``).
"""

from __future__ import annotations

import logging
import signal
import sys
from pathlib import Path

from glider_ros.cli.output import OneLineParser, fmt, pipe_safe, positive, positive_int
from glider_ros.model.params import GliderConfigError
from glider_ros.sweep.runner import JOURNAL, Progress, SchedulerUnreachableError, execute
from glider_ros.sweep.spec import load_sweep

PROG = "glider-sweep"


class _ProgressLine:
    """``runs done/total, failed, rate, ETA`` on stderr: one rewritten line on a terminal,
    a line every ``every`` s otherwise."""

    def __init__(self, every: float = 5.0) -> None:
        self.tty = sys.stderr.isatty()
        self.every = every
        self.last = -1e9

    def __call__(self, p: Progress) -> None:
        final = p.done == p.total
        if not self.tty and not final and p.elapsed_s - self.last < self.every:
            return
        self.last = p.elapsed_s
        eta = "-" if p.eta_s is None else f"{p.eta_s:.0f} s"
        line = (f"{PROG}: runs {p.done}/{p.total} done, {p.failed} failed, "
                f"{p.elapsed_s:.0f} s, ETA {eta}")
        if self.tty:
            sys.stderr.write("\r" + line.ljust(79) + ("\n" if final else ""))
        else:
            sys.stderr.write(line + "\n")
        sys.stderr.flush()


@pipe_safe
def main(argv: list[str] | None = None) -> int:
    """Entry point of ``glider-sweep``."""
    ap = OneLineParser(prog=PROG, description=__doc__.split("\n")[0].replace("``", ""))
    ap.add_argument("file", help="sweep file (YAML, docs/SWEEPS.md)")
    ap.add_argument("--out", type=Path, help="output directory (default runs/sweep-<file stem>)")
    ap.add_argument("--resume", action="store_true",
                    help="continue the sweep in --out: finished runs are not redone")
    ap.add_argument("--scheduler", metavar="ADDRESS",
                    help="Dask scheduler address (tcp://host:8786); default: a local cluster")
    ap.add_argument("--workers", type=positive_int,
                    help="local worker processes (default: one per core)")
    ap.add_argument("--chunk", type=positive_int, help="runs per Dask task")
    ap.add_argument("--connect-timeout", type=positive, default=5.0, metavar="S",
                    help="seconds to wait for --scheduler (default 5)")
    ap.add_argument("--quiet", action="store_true", help="no progress line")
    args = ap.parse_args(argv)
    logging.getLogger("distributed").setLevel(logging.ERROR)
    out = args.out or Path("runs") / f"sweep-{Path(args.file).stem}"
    try:
        sweep = load_sweep(args.file)
        result = execute(sweep, out, scheduler=args.scheduler, workers=args.workers,
                         chunk=args.chunk, resume=args.resume,
                         connect_timeout=args.connect_timeout,
                         progress=None if args.quiet else _ProgressLine(),
                         notice=lambda text: print(f"{PROG}: {text}", file=sys.stderr,
                                                   flush=True))
    except (GliderConfigError, SchedulerUnreachableError, OSError) as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the process ends with this line
        journal = out / JOURNAL
        done = journal.is_file() and journal.stat().st_size > 0
        if done:
            why = f"the finished runs are in {journal}: continue with --resume"
        elif out.exists():
            why = "no run had finished (nothing to resume)"
        else:
            why = f"before the sweep began: nothing written ({out} not created)"
        print(f"{PROG}: interrupted; {why}", file=sys.stderr)
        return 130
    # every file is written: a Ctrl-C from here on (the report, the interpreter's exit, in
    # which one ended the process by SIGINT without a word) leaves the sweep complete, exit 0
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    s = result.summary
    print(f"sweep {sweep.file.name}: {s['runs']} runs, outcomes {fmt(s['outcomes'])}")
    lo, hi = s["success_rate_ci95"]
    print(f"  success rate      {fmt(s['success_rate'])} (95 % interval {lo:.3f}-{hi:.3f})")
    for key in ("closest_approach_m", "surfacing_distance_m", "mission_time_s"):
        if s[key]:
            print(f"  {key:<17} median {fmt(s[key]['p50'])}, p95 {fmt(s[key]['p95'])}")
    energy = s["energy"]
    if energy["energy_total_wh"]:
        print(f"  energy            median {fmt(energy['energy_total_wh']['p50'])} Wh, "
              f"{fmt((energy['wh_per_km'] or {}).get('p50'))} Wh/km")
    if s["sim_per_wall_s"]:
        print(f"  wall {s['wall_time_s']:.1f} s, {s['sim_per_wall_s']:.0f} simulated s per "
              f"wall s on {s['workers']} workers")
    print(f"results: {result.table}")
    print(f"  {result.summary_file}")
    for f in result.figures:
        print(f"  {f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

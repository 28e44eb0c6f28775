"""Node-graph figures: the lockstep real-time factor of every thesis scenario (whole
``glider-mission`` run with the recorder, start-up included, and the flight alone), one
process per node and composed (``--composed``: one process, one executor), and beside them
the four-node graph of a navigation mission (the navigator too, flying its estimate on the
sensor topics; processes only); in real-time mode
at 1x and 10x the achieved factor, each node's timer jitter (from its /diagnostics in the
run's bag) and CPU use.

Runs ``glider-mission`` (real processes, real DDS) on a leased ROS domain and prints one
block of figures; beside each factor the load-independent figures: messages recorded
and CPU ms of each node per control period in flight, and the whole run's CPU (runner and
nodes, start-up included) per period.  Usage: ``python bench/bench_graph.py [--window S]
[--skip-lockstep] [--scenarios NAME ...] [--modes processes composed] [--skip-extra]
[--skip-real-time] [--profile DIR]``.  Below each lockstep row: the same run at an earlier
main (``bench/graph_reference.json``: its commit, the figures and the load they were measured
at), so that a change is judged against the figures before it.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from glider_ros.bag import reader
from glider_ros.isolation import DomainLease
from glider_ros.model.scenario import load_scenario
from glider_ros.ros.node_params import PROFILE_ENV

SCENARIO = 'aligned_3d'
#: the thesis' scenarios (still water, truth navigation, one dive)
THESIS = ['aligned_3d', 'nonaligned_3d', 'limited_3d', 'switch_2d', 'target_700_100_2d',
          'target_1200_130_2d']
#: onboard navigation: simulator, navigator, controller, guidance (and the recorder)
NAV_SCENARIO = 'crosscurrent_short_3d'
TARGET_RTF = 50.0  # issue 5: at least 50x in lockstep, aim 100x
#: the figures of an earlier main, printed beside each lockstep row ("before")
REFERENCE = Path(__file__).with_name('graph_reference.json')
_TIMER_KEYS = {'n': 'intervals', 'mean': 'mean_s', 'std': 'jitter_std_s', 'min': 'min_s',
               'max': 'max_s'}


def _children_cpu() -> float:
    """User + system CPU s of this process's finished children (and theirs)."""
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def mission(env: dict[str, str], runs: str, *args: str,
            scenario: str = SCENARIO) -> tuple[dict, float]:
    """Run glider-mission --json with ``args``, its run directory and logs under ``runs``;
    return its summary and the whole run's wall time (s: start-up, flight, shut-down); the
    summary gains ``whole_cpu_s``, the CPU s of the whole run (the runner and every node,
    start-up included)."""
    t0, cpu0 = time.monotonic(), _children_cpu()
    out = subprocess.run([sys.executable, '-m', 'glider_ros.cli.mission', scenario, '--json',
                          '--runs', runs, '--logs', str(Path(runs) / 'logs'), *args],
                         env=env, capture_output=True, text=True, timeout=1200)
    if not out.stdout.strip():
        raise SystemExit(f'glider-mission failed ({out.returncode}):\n{out.stderr}')
    doc = json.loads(out.stdout)
    doc['whole_cpu_s'] = _children_cpu() - cpu0
    return doc, time.monotonic() - t0


def cpu_per_period(doc: dict) -> dict[str, float]:
    """CPU ms per control period of each node in flight (load-independent, unlike the factor):
    its CPU fraction of the flight's wall time over the flight's periods."""
    periods = max(doc['samples'], 1)
    return {name: frac * doc['wall_time_s'] / periods * 1e3
            for name, frac in doc['cpu_fraction'].items()}


def messages_per_period(doc: dict) -> float:
    """Messages recorded per control period (every topic of the bag)."""
    counts = reader.topics(doc['bag'])
    return sum(t.message_count for t in counts.values()) / max(doc['samples'], 1)


def timer_stats(bag: Path) -> dict[str, dict[str, float]]:
    """Timer interval statistics from the nodes' last ``<node>: timer`` /diagnostics status."""
    stats = {}
    for _, msg in reader.iter_decoded(bag, ['/diagnostics']):
        for status in msg.status:
            node, _, task = status.name.partition(': ')
            values = {kv.key: kv.value for kv in status.values}
            if task == 'timer' and 'mean_s' in values:
                stats[node] = {k: float(values[v]) for k, v in _TIMER_KEYS.items()}
    return stats


def reference() -> tuple[str, dict[str, dict[str, float]]]:
    """The commit of the earlier figures and its rows ('scenario/mode' -> flight, whole,
    up_down_s, cpu_ms_period, load), none without the file."""
    if not REFERENCE.is_file():
        return '', {}
    doc = json.loads(REFERENCE.read_text())
    return doc['commit'], doc['runs']


def main() -> int:
    """Print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--window', type=float, default=20.0,
                    help='wall seconds of each real-time run (default 20)')
    ap.add_argument('--skip-lockstep', action='store_true')
    ap.add_argument('--skip-real-time', action='store_true')
    ap.add_argument('--scenarios', nargs='+', default=THESIS,
                    help='lockstep scenarios (default: the thesis ones, still water)')
    ap.add_argument('--modes', nargs='+', default=['processes', 'composed'],
                    choices=['processes', 'composed'], help='lockstep modes (default: both)')
    ap.add_argument('--skip-extra', action='store_true',
                    help=f'no {NAV_SCENARIO} (4 nodes) nor the run without the recorder')
    ap.add_argument('--profile', type=Path, metavar='DIR',
                    help='every node process writes a cProfile of its spin loop into DIR '
                    '(<prog>-<pid>.prof, python -m pstats)')
    args = ap.parse_args()
    sc = load_scenario(SCENARIO)
    period = sc.timing.control_period
    nominal = {'simulator': period, 'controller': period,
               'guidance': sc.timing.guidance_period}
    with DomainLease() as lease:
        env = dict(lease.env)
        if args.profile is not None:
            args.profile.mkdir(parents=True, exist_ok=True)
            env[PROFILE_ENV] = str(args.profile.resolve())
        if not args.skip_lockstep:
            print(f'lockstep, with the recorder (target >= {TARGET_RTF:.0f}x, aim 100x), '
                  f'load {os.getloadavg()[0]:.1f}:')
            print(f"  {'scenario':<20} {'mode':<10} {'sim s':>6} {'flight':>8} {'whole run':>10}"
                  f" {'up+down':>7}  samples  msg/period  CPU ms/period in flight (node), "
                  'whole run CPU ms/period')
            commit, before = reference()
            if before:
                print(f'  (below each row: the same run at {commit}, {REFERENCE.name})')
            runs_of = [(name, mode) for name in args.scenarios for mode in args.modes]
            extra = [] if args.skip_extra else [(NAV_SCENARIO, '4 nodes')]
            for name, mode in [*runs_of, *extra]:
                flags = ('--composed',) if mode == 'composed' else ()
                with tempfile.TemporaryDirectory(prefix='bench-graph-') as runs:
                    doc, whole = mission(env, runs, '--no-analyze', *flags, scenario=name)
                    per_period = messages_per_period(doc)
                sim = doc['metrics']['sim_time_s']
                cpu = cpu_per_period(doc)
                start = whole - doc['wall_time_s']
                print(f"  {name:<20} {mode:<10} {sim:>6.0f} {doc['real_time_factor']:>7.0f}x "
                      f"{sim / whole:>9.0f}x {start:>7.1f}  {doc['samples']}/"
                      f"{doc['samples_expected']}  {per_period:>5.1f}  "
                      + ' '.join(f'{k} {v:.3f}' for k, v in cpu.items())
                      + f" sum {sum(cpu.values()):.3f}, "
                      f"{doc['whole_cpu_s'] / max(doc['samples'], 1) * 1e3:.3f}; "
                      f"load {os.getloadavg()[0]:.1f}", flush=True)
                ref = before.get(f'{name}/{mode}')
                if ref is not None:
                    print(f"  {'':<20} {'before':<10} {'':>6} {ref['flight']:>7.0f}x "
                          f"{ref['whole']:>9.0f}x {ref['up_down_s']:>7.1f}  "
                          f"CPU ms/period in flight: sum {ref['cpu_ms_period']:.3f}; "
                          f"load {ref['load']:.1f}", flush=True)
        if not args.skip_lockstep and not args.skip_extra:
            with tempfile.TemporaryDirectory(prefix='bench-graph-') as runs:
                doc, _ = mission(env, runs, '--no-record')
            print(f'lockstep {SCENARIO} without the recorder: {doc["real_time_factor"]:.0f}x; '
                  'CPU ' + ', '.join(f'{k} {v:.0%}' for k, v in doc['cpu_fraction'].items()))
        for rtf in () if args.skip_real_time else (1.0, 10.0):
            with tempfile.TemporaryDirectory(prefix='bench-graph-') as runs:
                doc, _ = mission(env, runs, '--real-time', '--rtf', str(rtf), '--no-analyze',
                                 '--wall-limit', str(args.window))
                timers = timer_stats(Path(doc['bag']))
            got = doc['real_time_factor']
            print(f'real time x{rtf:g}: achieved {got:.3f}x ({(got / rtf - 1) * 100:+.2f} % of '
                  f'the request) over {doc["wall_time_s"]:.1f} s wall')
            for node, st in timers.items():
                want = nominal[node] / rtf
                dev = max(abs(st['max'] - want), abs(st['min'] - want))
                print(f'  {node:<10} timer {want * 1e3:7.2f} ms: mean {st["mean"] * 1e3:7.3f} ms,'
                      f' jitter std {st["std"] * 1e3:6.3f} ms, max |dev| {dev * 1e3:6.2f} ms '
                      f'(n={st["n"]:.0f})')
            print('  CPU: ' + ', '.join(f'{k} {v:.1%}' for k, v in doc['cpu_fraction'].items()))
    return 0


if __name__ == '__main__':
    sys.exit(main())

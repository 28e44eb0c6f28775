"""``glider-headless``: run a scenario headless (no ROS) and print its events and metrics.

Usage::

    glider-headless aligned_3d              # by name (config/scenarios/aligned_3d.yaml)
    glider-headless path/to/scenario.yaml   # by file
    glider-headless target_700_100_2d --json
    glider-headless --list
    glider-headless aligned_3d --integrator dop853   # accuracy reference (slow)
    glider-headless --mission config/missions/square_1km.yaml   # a waypoint mission
    glider-headless --mission goto_l10.ma aligned_3d   # a Slocum goto list over aligned_3d

Metric names are documented in :mod:`glider_ros.model.metrics`. The exit status follows the
mission outcome (:func:`glider_ros.model.outcome.exit_status`: 0 reached, missed or a finished
schedule; 3 unreachable; 4 aborted, e.g. a diverged state; 5 timeout; 2 bad input).
"""

from __future__ import annotations

import json
import sys
import time

from glider_ros.cli.output import OneLineParser, fmt, jsonable, pipe_safe, waypoint_table
from glider_ros.model.mission import apply_mission, load_mission, plan_warnings
from glider_ros.model.outcome import exit_status
from glider_ros.model.params import GliderConfigError
from glider_ros.model.scenario import list_scenarios, load_scenario
from glider_ros.model.simulate import build_mission


@pipe_safe
def main(argv: list[str] | None = None) -> int:
    """Entry point of ``glider-headless``."""
    ap = OneLineParser(
        prog="glider-headless", description=__doc__.split("\n")[0].replace("``", "")
    )
    ap.add_argument("scenario", nargs="?", help="scenario name or YAML file (with --mission: "
                    "the base scenario, default the mission's)")
    ap.add_argument("--mission", metavar="FILE",
                    help="fly a waypoint mission (YAML, or a Slocum goto_l*.ma list)")
    ap.add_argument("--list", action="store_true", help="list the scenarios and exit")
    ap.add_argument("--json", action="store_true", help="print one JSON document")
    ap.add_argument("--integrator", choices=("rk4", "dop853"), default="rk4",
                    help="rk4: fixed step (default); dop853: solve_ivp reference")
    args = ap.parse_args(argv)
    if args.list:
        for name in list_scenarios():
            print(name)
        return 0
    if not args.scenario and not args.mission:
        ap.error("give a scenario name or file (or --list, or --mission FILE)")
    try:
        plan = None if args.mission is None else load_mission(args.mission)
        sc = load_scenario(args.scenario or plan.base)
        if plan is not None:
            sc = apply_mission(sc, plan)
            for warning in plan_warnings(sc, plan):
                print(f"glider-headless: warning: {warning}", file=sys.stderr)
        mission = build_mission(sc, integrator=args.integrator, plan=plan)
    except GliderConfigError as exc:
        print(f"glider-headless: {exc}", file=sys.stderr)
        return 2
    wall = time.perf_counter()
    res = mission.run()
    wall = time.perf_counter() - wall
    sim = res.metrics["sim_time_s"]
    events = [{"t_s": round(e.t, 6), "kind": e.kind, **e.data} for e in res.events]
    status = exit_status(res.outcome)
    if res.halt:
        print(f"glider-headless: {res.halt}: integration stopped, mission aborted",
              file=sys.stderr)
    if args.json:
        doc = {"scenario": sc.name, "model": sc.info.model, "integrator": args.integrator,
               "wall_time_s": wall, "real_time_factor": sim / wall if wall > 0 else None,
               "halt": res.halt or None, "events": events, "metrics": res.metrics}
        print(json.dumps(jsonable(doc), indent=2, default=str))
        return status
    what = f"scenario {sc.name}" if plan is None else f"mission {plan.name} over {sc.name}"
    print(f"{what} ({sc.info.model}): {sc.info.description}")
    print("events:")
    for e in events:
        rest = {k: v for k, v in e.items() if k not in ("t_s", "kind")}
        print(f"  {e['t_s']:9.1f} s  {e['kind']:<16} {fmt(rest)}")
    print("metrics:")
    for k, v in res.metrics.items():
        if k == "waypoints":
            continue
        if k == "switches":
            for s in v:
                print(f"  switch              {fmt(s)}")
            continue
        print(f"  {k:<28} {fmt(v)}")
    if "waypoints" in res.metrics:
        print(waypoint_table(res.metrics["waypoints"]))
    rtf = f"{sim / wall:.0f}x" if wall > 0 else "-"
    print(f"wall {wall:.2f} s, real-time factor {rtf}")
    return status


if __name__ == "__main__":
    sys.exit(main())

"""glider-analyze: figures (PNG), metrics (JSON) and optional CSV of a recorded mission.

Reads only the bag. Depth bounds, surface depth, model and scenario come from the bag's
metadata.yaml ``custom_data`` (``d_min``, ``d_max``, ``surface_depth``, ``model``,
``scenario``, written by the mission runner through the recorder's ``custom_data``
parameter); ``--depth-bounds`` / ``--surface-depth`` supply or override them. The target
is the one the guidance reports in its status.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from glider_ros.bag.analysis import depth_bounds, load_series, mission_metrics, write_csv
from glider_ros.bag.plots import plot_all
from glider_ros.cli.output import pipe_safe


@pipe_safe
def main(argv: list[str] | None = None) -> int:
    """Entry point of ``glider-analyze BAG [--out DIR] [--csv]``."""
    parser = argparse.ArgumentParser(prog='glider-analyze', description=__doc__.split('\n')[0])
    parser.add_argument('bag', help='bag directory')
    parser.add_argument('--out', type=Path, help='output directory (default: BAG/analysis)')
    parser.add_argument('--csv', action='store_true', help='also write one CSV per topic')
    parser.add_argument('--depth-bounds', nargs=2, type=float, metavar=('D_MIN', 'D_MAX'),
                        help='depth bounds (m) if the bag does not carry them')
    parser.add_argument('--surface-depth', type=float, help='surfaced when z <= this (m)')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    out = args.out or Path(args.bag) / 'analysis'
    series = load_series(args.bag)
    bounds = tuple(args.depth_bounds) if args.depth_bounds else depth_bounds(series)
    if bounds is None:
        print('glider-analyze: the bag carries no depth bounds (custom_data d_min/d_max); '
              'pass --depth-bounds to draw them', file=sys.stderr)
    metrics = mission_metrics(series, surface_depth=args.surface_depth, bounds=bounds)
    out.mkdir(parents=True, exist_ok=True)
    files = plot_all(series, out, bounds)
    metrics_path = out / 'metrics.json'
    metrics_path.write_text(json.dumps(metrics, indent=2) + '\n')
    files.append(metrics_path)
    if args.csv:
        files += write_csv(args.bag, out / 'csv')
    for path in files:
        print(path)
    return 0


if __name__ == '__main__':
    sys.exit(main())

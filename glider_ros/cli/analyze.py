"""glider-analyze: figures (PNG), metrics (JSON) and optional CSV of a recorded mission.

Reads only the bag. Depth bounds, surface depth, model and scenario come from the bag's
metadata.yaml ``custom_data`` (``d_min``, ``d_max``, ``surface_depth``, ``model``,
``scenario``, written by the mission runner through the recorder's ``custom_data``
parameter), else from the guidance's last ``mission_info`` message recorded (the same
entries: a bag of a hand-started graph); ``--depth-bounds`` / ``--surface-depth`` supply or
override them. The target
is the one the guidance reports in its status.

Every file is written to a temporary file in the output directory and renamed into place: a
symbolic link planted at a figure's name is replaced, never written through; a linked
``csv/`` (or default ``BAG/analysis``) directory is refused.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

from glider_ros.atomic import atomic_open
from glider_ros.bag.analysis import (
    depth_bounds,
    load_series,
    losses_text,
    mission_metrics,
    write_csv,
)
from glider_ros.bag.plots import plot_all
from glider_ros.bag.reader import check_bag
from glider_ros.cli.output import OneLineParser, jsonable, pipe_safe, refuse

PROG = 'glider-analyze'


def _out_dir(bag: Path, given: Path | None) -> Path:
    """The output directory, created; a default ``BAG/analysis`` that is a link is refused
    (it would write outside the bag)."""
    out = given or bag / 'analysis'
    if given is None and out.is_symlink():
        raise ValueError(f'{out} is a symbolic link: refusing to write through it '
                         '(give --out DIR)')
    if out.exists() and not out.is_dir():
        raise ValueError(f'--out {out} is a file, not a directory')
    out.mkdir(parents=True, exist_ok=True)
    return out


@pipe_safe
def main(argv: list[str] | None = None) -> int:
    """Entry point of ``glider-analyze BAG [--out DIR] [--csv]``."""
    parser = OneLineParser(prog=PROG, description=__doc__.split('\n')[0])
    parser.add_argument('bag', help='bag directory')
    parser.add_argument('--out', type=Path, help='output directory (default: BAG/analysis)')
    parser.add_argument('--csv', action='store_true', help='also write one CSV per topic')
    parser.add_argument('--depth-bounds', nargs=2, type=float, metavar=('D_MIN', 'D_MAX'),
                        help='depth bounds (m) if the bag does not carry them')
    parser.add_argument('--surface-depth', type=float, help='surfaced when z <= this (m)')
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    if args.depth_bounds and not (math.isfinite(args.depth_bounds[0])
                                  and math.isfinite(args.depth_bounds[1])
                                  and 0.0 <= args.depth_bounds[0] < args.depth_bounds[1]):
        parser.error('--depth-bounds: want finite depths 0 <= D_MIN < D_MAX (m), got '
                     f'{args.depth_bounds[0]} {args.depth_bounds[1]}')
    if args.surface_depth is not None and not (math.isfinite(args.surface_depth)
                                               and args.surface_depth >= 0.0):
        parser.error(f'--surface-depth: want a finite depth >= 0 m, got {args.surface_depth}')
    bag = Path(args.bag)
    try:
        check_bag(bag)
        series = load_series(bag)
    except (OSError, ValueError) as err:  # not a complete bag, or not a mission's
        return refuse(PROG, err)
    bounds = tuple(args.depth_bounds) if args.depth_bounds else depth_bounds(series)
    if bounds is None:
        print('glider-analyze: the bag carries no depth bounds (custom_data d_min/d_max, or a '
              'mission_info message of the guidance); pass --depth-bounds to draw them',
              file=sys.stderr)
    try:
        metrics = mission_metrics(series, surface_depth=args.surface_depth, bounds=bounds)
        out = _out_dir(bag, args.out)
        files = plot_all(series, out, bounds, metrics)
        metrics_path = out / 'metrics.json'
        with atomic_open(metrics_path, 'w', encoding='utf-8') as stream:
            stream.write(json.dumps(jsonable(metrics), indent=2) + '\n')
        files.append(metrics_path)
        if args.csv:
            files += write_csv(bag, out / 'csv')
    except (OSError, ValueError) as err:
        return refuse(PROG, err)
    if metrics.get('messages_lost'):
        print(f"glider-analyze: {losses_text(metrics['messages_lost_by_topic'])}: the figures "
              'and metrics have gaps there', file=sys.stderr)
    for path in files:
        print(path)
    return 0


if __name__ == '__main__':
    sys.exit(main())

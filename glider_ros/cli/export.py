"""glider-export: a recorded mission's CTD data in the glider data formats, from the bag alone.

Usage::

    glider-export BAG --format dac --out DIR   # IOOS Glider DAC NetCDF v2, a file a profile
    glider-export BAG --format og1 --out DIR   # OceanGliders OG1.0, one trajectory file
    glider-export BAG --format dac --out DIR --force   # replace a previous export in DIR
    glider-export BAG --format dac --out DIR --sea-name 'Ligurian Sea'   # NCEI sea name

Needs a bag of a mission flown with a ``datum:`` and a ``ctd:`` section that dived; anything
else is refused in one line (exit status 2). DIR must be empty or new unless ``--force``;
the files are written complete before they replace anything (docs/EXPORT.md).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from glider_ros.cli.output import OneLineParser, pipe_safe, refuse
from glider_ros.export.dac import write_dac
from glider_ros.export.og1 import write_og1
from glider_ros.export.profiles import ExportError, load_mission_data
from glider_ros.export.write import OutputDirError, export_into

PROG = 'glider-export'
WRITERS = {'dac': write_dac, 'og1': write_og1}


def _sea_name(text: str) -> str:
    name = text.strip()
    if not name or not name.isprintable():
        raise argparse.ArgumentTypeError('a sea name is printable text, not empty')
    return name


@pipe_safe
def main(argv: list[str] | None = None) -> int:
    """Entry point of ``glider-export BAG --format dac|og1 --out DIR [--force]``."""
    parser = OneLineParser(prog=PROG, description=__doc__.split('\n')[0])
    parser.add_argument('bag', help='bag directory (glider-mission run_dir/bag)')
    parser.add_argument('--format', required=True, choices=sorted(WRITERS),
                        help='dac: IOOS Glider DAC NetCDF v2 (a file per profile); '
                        'og1: OceanGliders OG1.0 (one trajectory file)')
    parser.add_argument('--out', required=True, type=Path, help='output directory')
    parser.add_argument('--force', action='store_true',
                        help='replace the files of a previous export in --out')
    parser.add_argument('--sea-name', type=_sea_name, default='World-Wide Distribution',
                        help="DAC sea_name: the NCEI sea name of the operating area, e.g. "
                        "'Coastal Waters of California' (default: 'World-Wide Distribution', "
                        "NCEI's name for none in particular)")
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        data = dataclasses.replace(load_mission_data(args.bag), sea_name=args.sea_name)
        writer = WRITERS[args.format]
        files, removed = export_into(args.out, args.force, lambda d: writer(data, d))
    except (ExportError, OutputDirError, OSError) as err:
        return refuse(PROG, err)
    for path in files:
        print(path)
    if removed:
        print(f'{PROG}: removed {len(removed)} file(s) of the previous export', file=sys.stderr)
    print(f'{PROG}: {len(data.profiles)} profile(s), {len(data.time)} CTD samples, '
          f'{len(files)} file(s) ({args.format})', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())

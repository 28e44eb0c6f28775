"""glider-export: a recorded mission's CTD data in the glider data formats, from the bag alone.

Usage::

    glider-export BAG --format dac --out DIR   # IOOS Glider DAC NetCDF v2, a file a profile
    glider-export BAG --format og1 --out DIR   # OceanGliders OG1.0, one trajectory file
    glider-export BAG --format dac --out DIR --force   # replace a previous export in DIR
    glider-export BAG --format dac --out DIR --sea-name 'Ligurian Sea'   # NCEI sea name
    glider-export BAG --format dac --out DIR --check   # and run the IOOS checker, offline

Needs a bag of a mission flown with a ``datum:`` and a ``ctd:`` section that dived; anything
else is refused in one line (exit status 2). DIR must be empty or new unless ``--force``;
the files are written complete before they replace anything (docs/EXPORT.md).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
from pathlib import Path

from glider_ros.cli.output import OneLineParser, pipe_safe, refuse
from glider_ros.export.dac import write_dac
from glider_ros.export.og1 import write_og1
from glider_ros.export.profiles import ExportError, load_mission_data
from glider_ros.export.write import OutputDirError, export_into

PROG = 'glider-export'
WRITERS = {'dac': write_dac, 'og1': write_og1}
#: the compliance checker's test of each format (glider_ros.export.compliance)
CHECKERS = {'dac': 'gliderdac', 'og1': 'og'}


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
    parser.add_argument('--check', action='store_true',
                        help='run the IOOS compliance checker (glider DAC or OG1 plugin) on '
                        'each file written, offline: a line per file with its points; exit '
                        'status 1 if one fails a high- or medium-priority check')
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
    return check_files(files, CHECKERS[args.format]) if args.check else 0


def check_files(files: list[Path], test: str) -> int:
    """The compliance checker ``test`` on each file, a line each on stderr; 1 if one fails."""
    try:
        from glider_ros.export.compliance import check
    except ImportError as err:  # the checkers are in requirements-dev.txt
        return refuse(PROG, f'--check needs the IOOS compliance checker and its plugins '
                      f'(pip install -r requirements-dev.txt): {err}')
    from glider_ros.export.compliance import OFFLINE
    skipped = [what for (t, _), what in OFFLINE.items() if t == test]
    failed = 0
    with tempfile.TemporaryDirectory(prefix='glider-export-check-') as reports:
        for path in files:
            r = check(path, test, path.stem, Path(reports))
            scored, possible = r['points']
            low = sorted({name for name, _, _ in r['low_failures']})
            verdict = 'passed' if r['passed'] else 'FAILED: ' + '; '.join(
                [n for n, _, _ in r['failures']] + r['errors'])
            print(f'{PROG}: {test} {path.name}: {scored}/{possible} points, {verdict}'
                  + (f' (low priority not met: {", ".join(low)})' if low else '')
                  + ''.join(f' ({what} check skipped: it needs the network)'
                            for what in skipped),
                  file=sys.stderr)
            failed += not r['passed']
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())

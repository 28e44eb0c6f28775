"""glider-recover: turn the remains of a crashed recording into a complete bag."""

from __future__ import annotations

import argparse
import sys

from glider_ros.bag.recover import recover
from glider_ros.cli.output import pipe_safe


@pipe_safe
def main(argv: list[str] | None = None) -> int:
    """Entry point of ``glider-recover BAG``; prints the recovered message counts."""
    parser = argparse.ArgumentParser(prog='glider-recover', description=__doc__)
    parser.add_argument('bag', help='bag directory with <bag>_0.mcap')
    parser.add_argument('--compression', default='zstd', choices=('zstd', 'lz4', 'none'))
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        report = recover(args.bag, compression=args.compression)
    except FileNotFoundError as err:
        print(f'glider-recover: {err}', file=sys.stderr)
        return 1
    for topic, count in report.counts.items():
        print(f'{topic}: {count}')
    print(f'recovered {report.message_count} messages into {report.bag_dir} '
          f'(reading stopped: {report.stop_reason})')
    return 0


if __name__ == '__main__':
    sys.exit(main())
